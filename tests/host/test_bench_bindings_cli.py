"""`aerohook bench bindings` runs and prints every row (benchmarks never gate: no
figure is asserted, only that each row and the batch line are there)."""
from __future__ import annotations

from aerohook import cli


def test_bench_bindings_prints_every_function(capsys):
    assert cli.main(["bench", "bindings", "--reps", "2", "--calls", "16"]) == 0
    out = capsys.readouterr().out
    for row in ("aba ", "rnea ", "crba ", "fk ", "est predict:", "aba_batch over N=1000"):
        assert row in out, out
    assert "pinocchio" in out
