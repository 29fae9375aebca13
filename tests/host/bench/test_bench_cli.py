"""`aerohook bench dynamics` runs and prints every row (figures are not asserted:
benchmarks never gate); pinocchio is optional there and reported when missing."""
from __future__ import annotations

from aerohook import cli


def test_bench_dynamics_prints_the_table(capsys):
    assert cli.main(["bench", "dynamics", "--reps", "3", "--calls", "64"]) == 0
    out = capsys.readouterr().out
    for row in ("C ah_aba ", "C ah_rnea ", "C ah_plant_step (RK4)", "Python aerohook.dynamics.aba",
                "Python pinocchio.aba"):
        assert row in out
    assert "x C ABA" in out
