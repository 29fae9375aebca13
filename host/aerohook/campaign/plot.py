"""The campaign's plots (matplotlib, Agg): DIR/outcomes.png (each run's outcome and
placement error, the running success rate with its Wilson band) and, for a sweep,
DIR/sweep.png (success against each varied quantity: the runs as dots, binned
success rates with their Wilson intervals)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from .records import wilson
from .spec import CampaignSpec

__all__ = ["plot_campaign"]


def plot_campaign(out: Path, spec: CampaignSpec, rows: dict[int, dict[str, Any]]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    runs = sorted(rows)
    ok = np.array([bool(rows[r]["success"]) for r in runs])
    err = np.array([rows[r]["place_error_m"] for r in runs], dtype=float)
    written = []

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    y = np.where(np.isnan(err), 0.0, err * 100.0)
    ax1.scatter(np.array(runs)[ok], y[ok], c="tab:green", s=14, label="success")
    ax1.scatter(np.array(runs)[~ok], y[~ok], c="tab:red", marker="x", s=20, label="failure")
    ax1.set_ylabel("place error [cm]" if spec.scenario == "pick_and_place" else "(no placement)")
    ax1.legend(loc="upper right")
    ax1.set_title(f"{spec.scenario}: {ok.sum()} of {len(runs)} succeeded")
    k = np.cumsum(ok)
    n = np.arange(1, len(runs) + 1)
    band = np.array([wilson(int(a), int(b)) for a, b in zip(k, n)])
    ax2.plot(runs, k / n, c="k", label="success rate")
    ax2.fill_between(runs, band[:, 0], band[:, 1], color="tab:blue", alpha=0.25, label="95 % Wilson")
    ax2.axhline(0.95, c="tab:red", ls="--", lw=1, label="0.95")
    ax2.set_ylim(0, 1.02)
    ax2.set_xlabel("run")
    ax2.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(out / "outcomes.png", dpi=100)
    plt.close(fig)
    written.append(str(out / "outcomes.png"))

    if spec.vary:
        names = sorted(spec.vary)
        fig, axes = plt.subplots(len(names), 1, figsize=(8, 3 * len(names)), squeeze=False)
        for ax, name in zip(axes[:, 0], names):
            x = np.array([rows[r][name] for r in runs], dtype=float)
            ax.scatter(x, ok + np.random.default_rng(0).uniform(-0.03, 0.03, len(x)), s=8, c="grey", alpha=0.6)
            lo, hi = spec.vary[name]
            nbins = max(1, min(10, int(math.sqrt(len(x)))))
            edges = np.linspace(lo, hi, nbins + 1) if hi > lo else np.array([lo - 0.5, hi + 0.5])
            idx = np.clip(np.digitize(x, edges) - 1, 0, len(edges) - 2)
            for b in range(len(edges) - 1):
                sel = idx == b
                if not sel.any():
                    continue
                s, m = int(ok[sel].sum()), int(sel.sum())
                w_lo, w_hi = wilson(s, m)
                c = 0.5 * (edges[b] + edges[b + 1])
                ax.errorbar(c, s / m, yerr=[[s / m - w_lo], [w_hi - s / m]], fmt="o", c="tab:blue", capsize=3)
            ax.set_xlabel(name)
            ax.set_ylabel("success")
            ax.set_ylim(-0.1, 1.1)
        fig.tight_layout()
        fig.savefig(out / "sweep.png", dpi=100)
        plt.close(fig)
        written.append(str(out / "sweep.png"))
    return written
