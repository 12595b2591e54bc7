"""amend.grid.supervise: a command's whole process group ends with the supervisor's parent."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

SUPERVISE = [sys.executable, "-m", "amend.grid.supervise"]


def _gone(group: int, within_s: float) -> bool:
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        try:
            os.killpg(group, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


def test_the_exit_code_and_output_come_through(tmp_path: Path) -> None:
    log = tmp_path / "task.log"
    log.write_text("before\n")
    command = [*SUPERVISE, str(os.getpid()), str(log), "--", "sh", "-c", "echo out; exit 3"]
    assert subprocess.run(command).returncode == 3
    assert log.read_text() == "before\nout\n"  # appended


def test_a_killed_parent_takes_the_command_and_its_children_along(tmp_path: Path) -> None:
    # the parent plays a Dask worker, `sh` plays dvc, its `sleep`s the stage it runs
    pid_file = tmp_path / "group"
    worker = tmp_path / "worker.py"
    worker.write_text(
        "import os, subprocess, sys\n"
        f"subprocess.run({SUPERVISE!r} + [str(os.getpid()), {str(tmp_path / 'log')!r}, '--',"
        f" 'sh', '-c', 'echo $$ > {pid_file}; sleep 600 & sleep 600'])\n"
    )
    parent = subprocess.Popen([sys.executable, str(worker)])
    deadline = time.monotonic() + 30
    while not (pid_file.exists() and pid_file.read_text().strip()):
        assert time.monotonic() < deadline, "the supervised command never started"
        time.sleep(0.1)
    group = int(pid_file.read_text())
    os.killpg(group, 0)  # running
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    assert _gone(group, within_s=20), "the command's processes outlived the killed worker"
