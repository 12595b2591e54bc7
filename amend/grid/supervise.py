"""Run a command in a process group of its own that ends when this process's parent does.

    python -m amend.grid.supervise PARENT_PID LOG -- COMMAND ...

A Dask worker that is killed (``kill -9``, the out-of-memory killer, a lost node) cannot
stop the ``dvc exp run`` it started, nor the stage that ``dvc`` runs: they would go on
and race the retry of the same experiment. The kernel tells this process of its parent's
death (``PR_SET_PDEATHSIG``), and this process then ends the command's whole group;
SIGTERM and Ctrl-C do the same. The command's output goes to LOG (appended).
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
GRACE_S = 10  # SIGTERM lets a stage end its MLflow run as KILLED; then SIGKILL


def _die_with(parent: int) -> None:
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    if os.getppid() != parent:  # the parent died before prctl took effect
        sys.exit(128 + signal.SIGTERM)


def _signal_group(group: int, signum: int) -> bool:
    """Send ``signum`` to process group ``group``; False when the group has ended."""
    try:
        os.killpg(group, signum)
    except ProcessLookupError:
        return False
    return True


def supervise(command: list[str], log: Path) -> int:
    """Run ``command`` (its own session) until it ends or this process is signalled."""
    with log.open("ab") as out:
        child = subprocess.Popen(
            command,
            stdout=out,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )

    stopped: list[int] = []

    def stop(signum: int, frame: object) -> None:
        stopped.append(signum)
        _signal_group(child.pid, signal.SIGTERM)
        last = threading.Timer(GRACE_S, _signal_group, (child.pid, signal.SIGKILL))
        last.daemon = True
        last.start()

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    code = child.wait()
    if stopped:  # the stage dvc was running may still be ending its MLflow run
        deadline = time.monotonic() + GRACE_S
        while _signal_group(child.pid, 0) and time.monotonic() < deadline:
            time.sleep(0.1)
        _signal_group(child.pid, signal.SIGKILL)
        return 128 + stopped[0]
    return code


def wrapped(command: list[str], log: Path) -> list[str]:
    """``command`` under this module, ended when the calling thread ends, its output to ``log``."""
    return [
        sys.executable,
        "-m",
        "amend.grid.supervise",
        str(os.getpid()),
        str(log),
        "--",
        *command,
    ]


def main() -> None:
    parent, log, separator, *command = sys.argv[1:]
    if separator != "--" or not command:
        sys.exit("usage: python -m amend.grid.supervise PARENT_PID LOG -- COMMAND ...")
    _die_with(int(parent))
    sys.exit(supervise(command, Path(log)))


if __name__ == "__main__":
    main()
