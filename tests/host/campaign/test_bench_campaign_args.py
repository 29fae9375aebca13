"""``aerohook bench campaign``: a bad ``--perturb`` is a one-line error with exit status 2,
before any campaign runs; a run that raises is a one-line error with exit status 1, not
a runs-per-second figure."""
from __future__ import annotations

import pytest

from aerohook.campaign import bench


@pytest.mark.parametrize("text, says", [("{not json", "--perturb"), ('{"wind": [1, 2]}', "--wind"),
                                        ('{"camera_hz": -3}', "--camera-hz"), ('{"gusts": 3}', "--perturb")])
def test_a_bad_perturbation_is_one_line_exit_2(text, says, capsys, monkeypatch):
    def no_campaign(*a, **k):
        raise AssertionError("a campaign ran")
    monkeypatch.setattr(bench, "run", no_campaign)
    with pytest.raises(SystemExit) as e:
        bench.main(["--perturb", text, "--runs", "1"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert says in err[-1] and len(err[-1]) < 300


def test_a_run_that_raises_is_an_error_not_a_figure(tmp_path, capsys, monkeypatch):
    # an unloadable firmware library fails every firmware-in-the-loop run in microseconds:
    # timed, that would read as thousands of runs per second
    monkeypatch.setenv("AEROHOOK_FWLIB", str(tmp_path / "absent" / "libah_fw.so"))
    assert bench.main(["--scenario", "pick_and_place", "--sitl", "--runs", "2", "--seed", "3"]) == 1
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and "2 of 2 runs raised on 1 worker" in err[0] and "absent" in err[0]
    assert "runs/s" not in cap.out
