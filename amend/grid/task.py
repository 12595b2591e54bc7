"""One grid task, as a Dask worker runs it: a DVC experiment in a clone of its own.

The clone (``git clone --shared``: the project's objects, no copy) sits in the grid's
work folder on the project's file system, at the baseline commit, with the project's
DVC cache as its cache. So every stage the cache or its run-cache holds is restored, not
run, and a finished experiment's outputs land in the project's cache. Its git ref
(``refs/exps/...``) is pushed to the project, where ``amend.export`` exports it.
A retry (after a failure or a killed worker) starts again in a fresh clone. Every
process a task starts runs in a session of its own: the terminal's Ctrl-C is the grid's,
which cancels the task (``amend.grid.run``) rather than have it fail and be retried.
"""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from amend.grid.spec import Task
from amend.grid.supervise import wrapped

LOG_TAIL = 30  # lines of a failed task's log in its error
SHARED_REFS = "refs/amend-grid"  # the shared tasks' commits, while the grid runs


class TaskFailed(RuntimeError):
    """An experiment's command failed; the message names its log and ends with its tail."""


@dataclass(frozen=True)
class Workspace:
    """What a task needs of the project, the same on every worker (a shared file system)."""

    root: Path  # the project
    baseline: str  # the commit every experiment starts from
    cache: Path  # the project's DVC cache
    workdir: Path  # clones and logs
    # what every stage's environment adds: MLFLOW_TRACKING_URI and its credential, sent with
    # each task over TLS, never shown (a worker logs the repr of a task that fails), and
    # the grid's OpenMP setting (amend.grid.services.stage_environment)
    env: dict[str, str] = field(repr=False)


def _git(cwd: Path, *args: str) -> str:
    return subprocess.run(
        ["git", *args], cwd=cwd, check=True, capture_output=True, text=True, start_new_session=True
    ).stdout


def _dvc(*args: str) -> list[str]:
    return [sys.executable, "-m", "dvc", *args]


def _stages(log: str, pattern: str) -> list[str]:
    return sorted(set(re.findall(pattern, log)))


def run_task(task: Task, space: Workspace, base: str | None, shared: bool) -> dict:
    """Run ``task``'s experiment on top of the results of commit ``base`` (a shared task's),
    and push its commit to the project: as its DVC experiment ref, or when ``shared`` as
    ``refs/amend-grid/<name>``. Returns its commit, the stages it ran and those it found
    done (in the cache, the run-cache or ``base``), its host, start and seconds."""
    start, started = time.monotonic(), datetime.now(UTC).isoformat(timespec="seconds")
    log = space.workdir / "logs" / f"{task.name}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    mark = log.stat().st_size if log.exists() else 0
    with log.open("a") as out:
        out.write(f"--- {task.name} on {socket.gethostname()} at {started}\n")
    clone = space.workdir / "clones" / f"{task.name}-{uuid.uuid4().hex[:8]}"
    try:
        _clone(space, clone, base)
        overrides = [arg for value in task.overrides() for arg in ("-S", value)]
        command = _dvc("exp", "run", "-n", task.name, *overrides, *task.targets)
        env = {**os.environ, **space.env}
        env["PATH"] = f"{Path(sys.executable).parent}:{env['PATH']}"  # the stages' python
        _supervised(_dvc("checkout", "--quiet"), clone, log, env)  # what the cache has
        code = _supervised(command, clone, log, env)
        if code != 0:
            tail = log.read_text(errors="replace").splitlines()[-LOG_TAIL:]
            raise TaskFailed(f"`dvc exp run` exited {code}; log {log}:\n" + "\n".join(tail))
        refs = _git(clone, "for-each-ref", "--format=%(objectname) %(refname)", "refs/exps/")
        rev, ref = next(
            line.split() for line in refs.splitlines() if line.rsplit("/", 1)[-1] == task.name
        )
        target = f"{SHARED_REFS}/{task.name}" if shared else ref
        _git(clone, "push", "--quiet", "--force", str(space.root), f"{rev}:{target}")
    finally:
        shutil.rmtree(clone, ignore_errors=True)
    text = log.read_text(errors="replace")[mark:]
    return {
        "name": task.name,
        "host": socket.gethostname(),
        "started": started,
        "seconds": time.monotonic() - start,
        "rev": rev,
        "ran": _stages(text, r"Running stage '([^']+)'"),
        "reused": _stages(text, r"Stage '([^']+)' (?:is cached|didn't change)"),
    }


def _clone(space: Workspace, clone: Path, base: str | None) -> None:
    """A clone at the baseline, with ``base``'s files (if any) as uncommitted changes, that
    uses the project's DVC cache."""
    clone.parent.mkdir(parents=True, exist_ok=True)
    _git(
        space.workdir, "clone", "--quiet", "--shared", "--no-checkout", str(space.root), str(clone)
    )
    _git(clone, "checkout", "--quiet", "--detach", base or space.baseline)
    _git(clone, "reset", "--quiet", "--soft", space.baseline)
    for setting in (
        ["cache", "dir", "--local", str(space.cache)],
        ["config", "--local", "cache.type", "hardlink,symlink,copy"],
    ):
        subprocess.run(
            _dvc(*setting), cwd=clone, check=True, capture_output=True, start_new_session=True
        )


def _supervised(command: list[str], cwd: Path, log: Path, env: dict[str, str]) -> int:
    """``command`` under ``amend.grid.supervise``: it ends when this worker does."""
    return subprocess.run(
        wrapped(command, log), cwd=cwd, env=env, start_new_session=True
    ).returncode
