"""One grid task, as a Dask worker runs it: a DVC experiment in a clone of its own.

The clone (``git clone --shared``: the project's objects, no copy) sits in the grid's
work folder on the project's file system, at the baseline commit, with the project's
DVC cache as its cache. So every stage the cache or its run-cache holds is restored, not
run, and a finished experiment's outputs land in the project's cache. Its git ref
(``refs/exps/...``) is pushed to the project, where ``amend.export`` exports it.
A retry (after a failure or a killed worker) starts again in a fresh clone. An
experiment the grid's stop cut short leaves its clone in ``stopped/``, and its next run
resumes from it: the stages that clone finished are not run again. Every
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
STOPPED = "stopped"  # in the work folder: the clone of each experiment a stop cut short
STARTED = "amend-grid-started"  # in a clone's .git: its experiment's stages have begun
CHECKPOINTS = "checkpoints"  # in a clone: the stages' resumable trainings (stages/common.py)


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
    done (in the cache, the run-cache, ``base`` or a stopped run of it), its host, start and
    seconds."""
    start, started = time.monotonic(), datetime.now(UTC).isoformat(timespec="seconds")
    log = space.workdir / "logs" / f"{task.name}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    mark = log.stat().st_size if log.exists() else 0
    with log.open("a") as out:
        out.write(f"--- {task.name} on {socket.gethostname()} at {started}\n")
    clone = space.workdir / "clones" / f"{task.name}-{uuid.uuid4().hex[:8]}"
    try:
        _clone(space, clone, base)
        if not shared:
            _resume(clone, space.workdir / STOPPED / task.name)
        overrides = [arg for value in task.overrides() for arg in ("-S", value)]
        command = _dvc("exp", "run", "-n", task.name, *overrides, *task.targets)
        env = {**os.environ, **space.env}
        env["PATH"] = f"{Path(sys.executable).parent}:{env['PATH']}"  # the stages' python
        _supervised(_dvc("checkout", "--quiet"), clone, log, env)  # what the cache has
        (clone / ".git" / STARTED).touch()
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
        shutil.rmtree(space.workdir / STOPPED / task.name, ignore_errors=True)  # done with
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


def keep_stopped(workdir: Path, names: set[str]) -> None:
    """Move the clone that each experiment of ``names`` left in ``workdir`` (its run cut
    short by the grid's stop) to ``stopped/<name>``, where its next run resumes; a clone
    still being made is not kept."""
    clones = sorted((workdir / "clones").glob("*-*"), key=lambda clone: clone.stat().st_mtime)
    for clone in clones:  # a killed worker's, then its retry's
        name = clone.name.rsplit("-", 1)[0]  # the task's name, then the clone's own suffix
        if name in names and (clone / ".git" / STARTED).exists():
            kept = workdir / STOPPED / name
            shutil.rmtree(kept, ignore_errors=True)
            kept.parent.mkdir(exist_ok=True)
            clone.rename(kept)


def _resume(clone: Path, stopped: Path) -> None:
    """Into ``clone``, what the stopped clone of its experiment (if any) made: every file it
    changed or added that git sees (``dvc.lock``, the outputs git keeps) but ``params.yaml``,
    which the experiment sets again, and its trainings' checkpoints. Its other outputs are
    in the DVC cache; so DVC finds each stage it finished unchanged, unless the stage's
    code, data or params have changed since, and runs that stage again; the training the
    stop cut short goes on after its last epoch (``amend.train``)."""
    if not stopped.is_dir():
        return
    changed = _git(stopped, "diff", "--name-only", "--no-renames", "--diff-filter=d", "-z", "HEAD")
    added = _git(stopped, "ls-files", "--others", "--exclude-standard", "-z")
    for name in filter(None, f"{changed}\0{added}".split("\0")):
        if name != "params.yaml":
            (clone / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(stopped / name, clone / name)
    if (stopped / CHECKPOINTS).is_dir():
        shutil.copytree(stopped / CHECKPOINTS, clone / CHECKPOINTS, dirs_exist_ok=True)


def _supervised(command: list[str], cwd: Path, log: Path, env: dict[str, str]) -> int:
    """``command`` under ``amend.grid.supervise``: it ends when this worker does."""
    return subprocess.run(
        wrapped(command, log), cwd=cwd, env=env, start_new_session=True
    ).returncode
