"""Run a grid's experiments as tasks on a Dask cluster; each comes back as a record.

First the grid's shared stages (``shared_phases``), then every experiment, each in its
own clone against the project's DVC cache (``amend.grid.task``), every stage logging to
one MLflow tracking server. A finished experiment is exported (``amend.export``) as
soon as it ends, in this process alone, so a record is written once and whole. Ctrl-C
(or SIGTERM) cancels the rest and stops the cluster, whose workers take the stages they
run along (``amend.grid.supervise``); once those have ended, the runs they left RUNNING
are ended KILLED and the MLflow server stops. The experiments cut short keep their clones,
from which their next run resumes.
"""

from __future__ import annotations

import copy
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from fnmatch import fnmatch
from pathlib import Path

import yaml
from tqdm import tqdm

from amend.config.params import parse_params
from amend.errors import InputError
from amend.export import EXPERIMENTS, export
from amend.grid.services import (
    LOGIN,
    RESOURCE,
    LeaveCtrlCToTheGrid,
    dask_cluster,
    mlflow_server,
    stage_environment,
)
from amend.grid.spec import Grid, GridError, Task, expand, groups, shared_phases
from amend.grid.supervise import GRACE_S
from amend.grid.task import SHARED_REFS, STOPPED, Workspace, keep_stopped, run_task
from amend.records import add_to_index

POLL_S = 1.0
STOPS = (signal.SIGINT, signal.SIGTERM)  # Ctrl-C; ``kill PID``, for a grid in the background
STOP_WAIT_S = 2 * GRACE_S + 5  # a supervisor's SIGTERM, then its SIGKILL
EXPERIMENT_TAG = "amend.dvc_exp"  # the DVC experiment of a stage's run (stages/common.py)


def baseline(root: Path) -> str:
    """The commit every experiment starts from; refused while tracked files have changes,
    which a clone of it would not have (but for the records, which the grid writes)."""
    git = ["git", "-C", str(root)]
    dirty = subprocess.run(
        [*git, "status", "--porcelain", "--untracked-files=no", "--", ".", ":!experiments"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    if dirty:
        raise GridError(
            f"{root}: commit these changes first, the grid runs clones of HEAD:\n" + dirty
        )
    return subprocess.run(
        [*git, "rev-parse", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()


@contextmanager
def uninterrupted() -> Iterator[None]:
    """A stop signal that arrives in the block takes effect when it ends (a record and its
    index entry land together or not at all). Main thread only; an ignored signal stays so."""
    pending: list[int] = []
    previous = {
        stop: signal.signal(stop, lambda signum, frame: pending.append(signum))
        for stop in STOPS
        if signal.getsignal(stop) is not signal.SIG_IGN
    }
    try:
        yield
    finally:
        for stop, handler in previous.items():
            signal.signal(stop, handler)
        if pending:
            signal.raise_signal(pending[0])


@contextmanager
def environment(values: dict[str, str]) -> Iterator[None]:
    """``values`` in ``os.environ`` for the block; afterwards the environment as it was."""
    before = {key: os.environ.get(key) for key in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in before.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def check_params(root: Path, tasks: list[Task], source: str) -> None:
    """Every task's params.yaml with its ``-S`` values is valid, before anything runs."""
    raw = yaml.safe_load((root / "params.yaml").read_text())
    for task in tasks:
        params = copy.deepcopy(raw)
        for key, value in task.set.items():
            *parents, last = key.split(".")
            section = params
            for part in parents:
                section = section.get(part) if isinstance(section, dict) else None
            if not isinstance(section, dict) or last not in section:
                raise GridError(f"{source}: {task.name}: no param {key} in params.yaml")
            section[last] = value
        parse_params(params, f"{source}: {task.name}")


def _executing(dask_worker) -> list[str]:
    """The keys a worker is running now (``Client.run`` calls it on every worker)."""
    return [task.key for task in dask_worker.state.executing]


def run_tasks(
    client, tasks: list[Task], submit: Callable, desc: str, on_done: Callable[[Task, dict], None]
) -> list[tuple[Task, str]]:
    """Run ``tasks`` (``submit(task)`` -> a future) on ``client``'s cluster with a progress
    bar; ``on_done`` takes each finished one. Returns the failed ones with their errors."""
    futures = {submit(task): task for task in tasks}
    failures: list[tuple[Task, str]] = []
    pending = set(futures)
    shown = None
    with tqdm(total=len(tasks), desc=desc, unit="exp") as bar:
        try:
            while pending:
                done = {future for future in pending if future.done()}
                for future in done:
                    if future.status == "finished":
                        try:
                            on_done(futures[future], future.result())
                        except (InputError, RuntimeError) as error:  # its record, say
                            failures.append((futures[future], f"not recorded: {error}"))
                    else:
                        failures.append((futures[future], str(future.exception())))
                pending -= done
                keys = {future.key for future in pending}
                running = client.run(_executing, on_error="ignore")
                state = (sum(len(keys.intersection(k)) for k in running.values()), len(failures))
                if done:
                    bar.update(len(done))
                if state != shown:
                    bar.set_postfix(running=state[0], failed=state[1])
                    shown = state
                if pending:
                    time.sleep(POLL_S)
        except BaseException:
            client.cancel(list(pending))
            raise
    return failures


def run_grid(
    root: Path,
    grid: Grid,
    cluster: str,
    source: str,
    tracking_uri: str | None,
    only: list[str] | None = None,
) -> tuple[list[dict], list[tuple[Task, str]]]:
    """Run ``grid`` (its experiments matching a pattern of ``only``, if given) on
    ``cluster`` (local | slurm); returns the results (shared stages first) and the failures.
    Without ``tracking_uri``, an ``mlflow server`` on the project's ``mlflow.db`` runs as
    long as the grid."""
    from distributed import Client

    from amend.config.params import load_params
    from amend.tracking import experiment_id

    tasks = [t for t in expand(grid, source) if not only or any(fnmatch(t.name, p) for p in only)]
    if not tasks:
        raise GridError(f"{source}: --only {' '.join(only or [])} matches no experiment")
    check_params(root, tasks, source)
    workdir = root / ".dvc" / "tmp" / "grid" / grid.name
    fresh = [task for task in tasks if not (workdir / STOPPED / task.name).is_dir()]
    phases, bases = shared_phases(grid, fresh, root / "dvc.yaml")  # a stopped clone has them
    commit = baseline(root)
    cache = subprocess.run(
        [sys.executable, "-m", "dvc", "cache", "dir"],
        cwd=root,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    workdir.mkdir(parents=True, exist_ok=True)
    workdir.chmod(0o700)  # its logs, the credential and the key: its owner's alone
    host = grid.slurm.host if cluster == "slurm" and grid.slurm.host else "127.0.0.1"
    server = (
        nullcontext({"MLFLOW_TRACKING_URI": tracking_uri})
        if tracking_uri
        else mlflow_server(root / "mlflow.db", root / "mlartifacts", workdir, host)
    )
    results: list[dict] = []
    revs: dict[str, str] = {}  # shared task -> its commit

    def shared_done(task: Task, result: dict) -> None:
        revs[task.name] = result["rev"]
        results.append(result)

    def record(task: Task, result: dict) -> None:
        with uninterrupted():
            folder = export(root, task.name, task.targets, result["started"])
            add_to_index(root / EXPERIMENTS, folder, groups(grid, task), grid.key)
        results.append(result)
        tqdm.write(
            f"recorded {task.name} in {folder.relative_to(root)}: "
            f"{len(result['ran'])} stages run, {len(result['reused'])} reused, "
            f"{result['seconds']:.0f} s"
        )

    with server as tracking:
        uri = tracking["MLFLOW_TRACKING_URI"]
        if not tracking_uri:  # at once, where the output goes to a file too
            print(f"MLflow on {uri}: its user and password in {workdir / LOGIN}", flush=True)
        # MLflow's client reads the credential from os.environ: there for this call alone,
        # before the cluster starts, so that no SLURM job inherits it
        with environment(tracking):
            experiment = experiment_id(
                uri, load_params(root / "params.yaml").tracking.experiment, root
            )
        env = tracking | stage_environment(cluster, grid)
        space = Workspace(root, commit, Path(cache), workdir, env)
        failures = []
        try:
            with dask_cluster(cluster, grid, workdir) as dask, Client(dask) as client:
                client.register_plugin(LeaveCtrlCToTheGrid())

                def submit(shared: bool) -> Callable:
                    return lambda task: client.submit(
                        run_task,
                        task,
                        space,
                        revs.get(bases.get(task.name)),
                        shared,
                        key=task.name,
                        pure=False,
                        retries=grid.retries,
                        resources=RESOURCE,
                    )

                for stage, phase in zip(grid.shared, phases, strict=True):
                    failures += run_tasks(
                        client, phase, submit(True), f"shared {stage}", shared_done
                    )
                failures += run_tasks(client, tasks, submit(False), grid.name, record)
        finally:  # the workers are gone; their cancelled tasks' stages end, then the server
            _wait_until_left(workdir / "clones", STOP_WAIT_S)
            shared = [task for phase in phases for task in phase]
            with environment(tracking):
                end_left_runs(uri, experiment, {task.name for task in [*shared, *tasks]})
            done = {result["name"] for result in results}
            keep_stopped(workdir, {task.name for task in tasks} - done)
            shutil.rmtree(workdir / "clones", ignore_errors=True)
            for task in shared:
                subprocess.run(["git", "update-ref", "-d", f"{SHARED_REFS}/{task.name}"], cwd=root)
    return results, failures


def end_left_runs(uri: str, experiment: str, names: set[str]) -> list[str]:
    """End KILLED the runs of experiments ``names`` still RUNNING at ``uri``; returns their
    ids. A stage stopped before its SIGTERM handler was in place (while it created its run)
    or killed after the grace leaves its run RUNNING; the grid's stop ends it here."""
    from mlflow.tracking import MlflowClient

    client = MlflowClient(uri)
    left = [
        run.info.run_id
        for run in client.search_runs([experiment], "attributes.status = 'RUNNING'")
        if run.data.tags.get(EXPERIMENT_TAG) in names
    ]
    for run_id in left:
        client.set_terminated(run_id, "KILLED")
    return left


def _wait_until_left(folder: Path, timeout_s: float) -> None:
    """Until no process of this machine works in ``folder``: the ``dvc`` and stages of tasks
    cancelled with their worker, which their supervisors end (ending their MLflow runs as
    KILLED while the server is still up); ``timeout_s`` at most."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and any(_working_in(folder)):
        time.sleep(0.2)


def _working_in(folder: Path) -> Iterator[int]:
    """The processes whose working directory lies in ``folder``."""
    for proc in Path("/proc").iterdir():
        try:
            cwd = Path(os.readlink(proc / "cwd"))
        except OSError:  # not a process, gone, or another user's
            continue
        if proc.name.isdigit() and cwd.is_relative_to(folder):
            yield int(proc.name)
