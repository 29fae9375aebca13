"""``aerohook bench campaign --perturb``: a bad perturbation is a one-line error with exit
status 2, before any campaign runs."""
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
