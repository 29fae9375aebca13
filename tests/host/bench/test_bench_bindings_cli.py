"""`aerohook bench bindings` runs and prints every row (benchmarks never gate: no
figure is asserted, only that each row and the batch line are there)."""
from __future__ import annotations

from aerohook import cli


def test_bench_bindings_prints_every_function(capsys):
    assert cli.main(["bench", "bindings", "--reps", "2", "--calls", "16"]) == 0
    out = capsys.readouterr().out
    for row in ("aba ", "rnea ", "crba ", "fk ", "fk out= ", "fk+read ", "est predict ", "same model:",
                "load average", "aba_batch      1000", "rnea_batch", "crba_batch", "fk_batch", "est rows",
                "aba_batch     10000"):
        assert row in out, out
    assert "pinocchio" in out
    header = next(line for line in out.splitlines() if "1-core ns" in line)
    assert "out= ns" in header                                 # the batch into a preallocated array, its own column
