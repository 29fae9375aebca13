"""The ground station's optional live plot: rolling attitude, position and joint
traces from a Telemetry, in a window (`--plot`) or rewritten to a PNG (`--plot-png`,
for headless machines and for the tests)."""
from __future__ import annotations

import os
from collections import deque
from pathlib import Path

import numpy as np

from .telemetry import Telemetry

__all__ = ["LivePlot"]


class LivePlot:
    """Samples a Telemetry and redraws; window=True needs a display."""

    def __init__(self, window: bool, png: Path | None = None, span_s: float = 30.0):
        import matplotlib

        if window:
            if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
                raise RuntimeError("--plot needs a display (DISPLAY is not set); use --plot-png FILE on a "
                                   "headless machine")
        else:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        self.plt, self.window, self.png, self.span = plt, window, png, span_s
        self.buf: deque[tuple] = deque()
        self.fig, self.ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
        self.fig.suptitle("aerohook live telemetry")
        self.lines = [[a.plot([], [], label=l)[0] for l in labels] for a, labels in zip(
            self.ax, (("roll", "pitch", "yaw"), ("x", "y", "z"), ("theta_1", "theta_2")))]
        for a, ylab in zip(self.ax, ("attitude [deg]", "position ENU [m]", "joints [deg]")):
            a.set_ylabel(ylab)
            a.grid(True, alpha=0.3)
            a.legend(loc="upper left", fontsize=8)
        self.ax[-1].set_xlabel("time [s]")
        if window:
            plt.ion()
            plt.show(block=False)

    def sample(self, t: Telemetry, now: float) -> None:
        self.buf.append((now, *np.degrees(t.attitude_rpy), *t.position_W, *np.degrees(t.joints)))
        while self.buf and now - self.buf[0][0] > self.span:
            self.buf.popleft()

    def draw(self) -> None:
        if not self.buf:
            return
        a = np.array(self.buf, dtype=float)
        tt = a[:, 0] - a[0, 0]
        cols = [(1, 2, 3), (4, 5, 6), (7, 8)]
        for ax, lines, idx in zip(self.ax, self.lines, cols):
            for line, i in zip(lines, idx):
                line.set_data(tt, a[:, i])
            ax.relim()
            ax.autoscale_view()
        if self.window:
            self.fig.canvas.draw_idle()
            self.plt.pause(0.001)
        if self.png is not None:
            tmp = self.png.with_suffix(".tmp.png")
            self.fig.savefig(tmp, dpi=90)
            os.replace(tmp, self.png)   # a viewer never sees half a file

    def close(self) -> None:
        self.plt.close(self.fig)
