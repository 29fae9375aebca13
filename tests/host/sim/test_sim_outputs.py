"""Outputs that cannot lie: `aerohook sim` refuses an output folder another run is
using (its lock file names the owner's PID), writes summary.json whole or not at all,
and a write error (a file-size limit standing for a full disk, /dev/full, a folder
that cannot be written) is one line naming the path and the errno, with a cut tlog
left as flight.tlog.truncated and no summary."""
from __future__ import annotations

import errno
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from aerohook.cli_errors import UserError
from aerohook.outputs import LOCK_NAME, OutputLock, write_atomic
from aerohook.mavlink.tlog import TlogWriter

SIM = [sys.executable, "-c", "import sys; from aerohook.cli import main; sys.exit(main(sys.argv[1:]))", "sim",
       "--no-progress"]


@pytest.fixture(scope="module")
def fwlib(make_target):
    make_target("fwlib")


def records(path: Path) -> int:
    """Records of a tlog counted from its own framing: 8-byte stamp + MAVLink 2 frame."""
    data, n, k = path.read_bytes(), 0, 0
    while k < len(data):
        assert data[k + 8] == 0xFD, f"record {n} does not hold a MAVLink 2 frame"
        length = data[k + 9]
        signed = data[k + 10] & 1
        k += 8 + 12 + length + (13 if signed else 0)
        n += 1
    assert k == len(data)
    return n


def test_a_folder_in_use_is_refused_and_the_first_run_keeps_its_log(fwlib, tmp_path):
    first = subprocess.Popen(SIM + ["--duration", "6", "--out", str(tmp_path)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    lock = tmp_path / LOCK_NAME
    end = time.time() + 60
    while not lock.exists() and time.time() < end:
        time.sleep(0.02)
    assert lock.read_text().split("\n")[0] == str(first.pid)
    second = subprocess.run(SIM + ["--duration", "1", "--out", str(tmp_path)], capture_output=True, text=True,
                            timeout=120)
    assert second.returncode == 2
    assert second.stderr.strip().splitlines()[-1] == (
        f"aerohook: output folder {tmp_path} is in use by process {first.pid} (lock file {lock}); "
        "wait for it or choose another --out")
    out, err = first.communicate(timeout=180)
    assert first.returncode == 0, err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["duration_s"] == 6 and summary["tlog_records"] == records(tmp_path / "flight.tlog") > 1000
    assert not lock.exists() and not list(tmp_path.glob("*.partial")) and not list(tmp_path.glob(".*.tmp"))


def test_a_stale_lock_of_a_dead_process_is_taken_over(fwlib, tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (tmp_path / LOCK_NAME).write_text(dead.stdout)
    r = subprocess.run(SIM + ["--duration", "0.5", "--out", str(tmp_path)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "summary.json").exists() and not (tmp_path / LOCK_NAME).exists()


def test_stdout_holds_the_report_and_the_firmware_console_goes_to_stderr(fwlib, tmp_path):
    r = subprocess.run(SIM + ["--duration", "0.5", "--out", str(tmp_path)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("aerohook sim: 0.5 s simulated"), r.stdout
    assert "flight application" not in r.stdout and "aerohook: flight application ready" in r.stderr


def _file_size_limit(limit: int):
    def apply() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def test_a_full_disk_cuts_the_tlog_which_says_so_and_no_summary_is_written(fwlib, tmp_path):
    r = subprocess.run(SIM + ["--duration", "3", "--out", str(tmp_path)], capture_output=True, text=True,
                       timeout=120, preexec_fn=_file_size_limit(30000))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith(f"aerohook: cannot write {tmp_path / 'flight.tlog'}: [Errno {errno.EFBIG}] File too large")
    cut = tmp_path / "flight.tlog.truncated"
    assert str(cut) in line and cut.stat().st_size <= 30000
    assert not (tmp_path / "summary.json").exists() and not (tmp_path / "flight.tlog").exists()
    assert not (tmp_path / LOCK_NAME).exists()


def test_write_errors_name_the_path_and_the_errno(tmp_path):
    with pytest.raises(OSError) as e:  # /dev/full: every write fails with ENOSPC
        with TlogWriter("/dev/full") as t:
            t.write(b"\xfd" + bytes(20), 1)
    assert e.value.errno == errno.ENOSPC
    with pytest.raises(UserError, match=r"cannot write /sys/aerohook-summary.json: \[Errno 13\] Permission denied"):
        write_atomic("/sys/aerohook-summary.json", "{}")  # sysfs refuses new files, even to root
    with pytest.raises(UserError, match=r"cannot create output folder /dev/full: \[Errno 17\] File exists"):
        OutputLock("/dev/full").acquire()
    # a replaced summary is whole: the old one stays until the new one is complete
    p = tmp_path / "summary.json"
    write_atomic(p, '{"a": 1}')
    write_atomic(p, '{"a": 2}')
    assert json.loads(p.read_text()) == {"a": 2} and os.listdir(tmp_path) == ["summary.json"]


def test_the_cli_says_why_it_cannot_create_the_folder(fwlib):
    r = subprocess.run(SIM + ["--duration", "0.5", "--out", "/dev/full"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1] == ("aerohook: cannot create output folder /dev/full: "
                                                 "[Errno 17] File exists (EEXIST)")
