"""The real MAVProxy scripted through its console (stdin / stdout), with its default
parameter download (MAVFTP first), for the ground-station tests."""
from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

MAVPROXY = Path(sys.executable).parent / "mavproxy.py"


class Console:
    """MAVProxy on stdin / stdout, its master ``udpout:127.0.0.1:PORT``. ``sim`` has that
    ``port`` and a ``wait(fn, seconds, step=...)``: the flying SITL's counts its
    simulated seconds (flying_sitl.py)."""

    def __init__(self, sim, state: Path, port: int | None = None):
        self.sim = sim
        self.p = subprocess.Popen([sys.executable, str(MAVPROXY), f"--master=udpout:127.0.0.1:{port or sim.port}", "--nowait",
                                   "--default-modules=param,wp,mode,arm,cmdlong,ftp", f"--state-basedir={state}"],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                  bufsize=1, cwd=state)
        self.lines: list[str] = []
        self.times: list[tuple[str, float]] = []
        threading.Thread(target=lambda: [self.lines.append(x) for x in self.p.stdout], daemon=True).start()

    def text(self, since: int = 0) -> str:
        return "".join(self.lines[since:])

    def until(self, what: str | tuple[str, ...], sim_s: float, since: int = 0) -> bool:
        wanted = (what,) if isinstance(what, str) else what
        return bool(self.sim.wait(lambda: any(w in self.text(since) for w in wanted), sim_s, step=0.1))

    def send(self, cmd: str, expect: str, timeout: float = 10.0, retries: int = 1) -> None:
        """cmd, then ``expect`` within ``timeout`` simulated s, ``retries`` times at most."""
        t0 = time.time()
        mark = len(self.lines)  # an answer to any of the tries counts
        for _ in range(retries):
            self.p.stdin.write(cmd + "\n")
            self.p.stdin.flush()
            if self.until(expect, timeout, mark):
                self.times.append((cmd, round(time.time() - t0, 2)))
                return
        raise AssertionError(f"{cmd!r}: no {expect!r} in\n{self.text()[-4000:]}")

    def set_param(self, name: str, value: str, shown: str) -> None:
        """`param set`, then `param show` until the vehicle's echo came back; the set again
        if MAVProxy gave up on it (its retries are wall-clock: a stalled MAVProxy misses
        the echo and says "Failed to set"), as a user would."""
        for attempt in range(3):
            self.send(f"param set {name} {value}", "")
            try:
                self.send(f"param show {name}", shown, timeout=1.5, retries=6)
                return
            except AssertionError:
                if attempt == 2:
                    raise

    def close(self) -> None:
        self.p.kill()
        self.p.wait(timeout=10)
