"""The SITL process (build/sitl/aerohook_sitl) on the master of a fresh pty pair, the
HIL bridge's real serial path: ``path`` is the slave for pyserial."""
from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path


class SitlOnPty:
    """The SITL process on the master of a fresh pty pair; ``path`` is the slave."""

    def __init__(self, binary: Path, *args: str):
        master, self.slave = os.openpty()
        self.path = os.ttyname(self.slave)
        self.proc = subprocess.Popen([str(binary), "--serial", f"fd:{master}", *args], pass_fds=[master],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        os.close(master)  # only the SITL holds it: when it dies, the slave side sees the hang-up

    def stop(self) -> str:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            out, err = self.proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
        os.close(self.slave)
        return out + err
