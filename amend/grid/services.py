"""The grid's services: the Dask cluster its tasks run on, the MLflow server they log to.

Neither lets in anyone but the grid: the scheduler and its workers speak TLS and accept only
the grid's certificate (mutual authentication), and the MLflow server asks every request
for the password made for this grid (MLflow's basic-auth app).
"""

from __future__ import annotations

import os
import secrets
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from distributed.diagnostics.plugin import WorkerPlugin

from amend.grid.spec import Grid, GridError
from amend.grid.supervise import wrapped

if TYPE_CHECKING:
    from distributed.security import Security

RESOURCE = {"experiment": 1}  # each worker runs one experiment at a time, whatever its cores
SERVER_START_S = 120
MLFLOW_USER = "amend-grid"
LOGIN = "mlflow-auth.ini"  # in the grid's work folder: the server's settings, with the password
AUTH = """\
[mlflow]
default_permission = NO_PERMISSIONS
database_uri = sqlite:///{database}
admin_username = {user}
admin_password = {password}
# one server process: a cached login is never stale, and spares a PBKDF2 hash per request
auth_cache_ttl_seconds = 86400
"""


def security(grid: Grid, kind: str) -> Security:
    """TLS for every connection of the cluster, both ends showing a certificate the other
    checks: the site's files (``slurm.tls``), else one made now for this grid alone
    (``Security.temporary``: a self-signed certificate, the only one it trusts)."""
    from distributed.security import Security

    tls = grid.slurm.tls if kind == "slurm" else None
    if tls is None:
        return Security.temporary()
    files = {
        f"tls_{role}_{part}": str(getattr(tls, part).resolve())
        for role in ("client", "scheduler", "worker")
        for part in ("cert", "key")
    }
    return Security(require_encryption=True, tls_ca_file=str(tls.ca_file.resolve()), **files)


class LeaveCtrlCToTheGrid(WorkerPlugin):
    """On every worker, restarted ones too: SIGINT ignored. A LocalCluster's workers are in
    the terminal's process group, and Ctrl-C is the grid's: it cancels their tasks and stops
    them in turn, where a worker that Ctrl-C ended would see its task rescheduled."""

    def setup(self, worker: object) -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a worker's event loop: its main thread


STAGE_THREADS = 2  # torch's threads in every stage (stages/common.py's THREADS)


def stage_environment(kind: str, grid: Grid) -> dict[str, str]:
    """What the grid adds to every stage's environment: where a local cluster's stages
    together run more threads than the machine has cores, OpenMP's threads wait at a
    barrier asleep rather than spinning (docs/speed.md: two spinning 2-thread trainings on
    2 cores run at under 1/50 of the samples/s of one)."""
    cores = len(os.sched_getaffinity(0))
    crowded = kind == "local" and grid.local.workers * STAGE_THREADS > cores
    return {"OMP_WAIT_POLICY": "PASSIVE"} if crowded else {}


@contextmanager
def dask_cluster(kind: str, grid: Grid, workdir: Path) -> Iterator[object]:
    """A ``distributed.LocalCluster`` (on loopback) or a ``dask_jobqueue.SLURMCluster``
    (job logs in ``workdir/slurm``), over TLS (``security``). The worker's copy of a
    certificate made for the grid is written to ``workdir``, readable by its owner alone."""
    resources = ",".join(f"{k}={v}" for k, v in RESOURCE.items())
    if kind == "local":
        from distributed import LocalCluster

        cluster = LocalCluster(
            n_workers=grid.local.workers,
            threads_per_worker=1,
            processes=True,
            memory_limit=grid.local.memory,
            host="127.0.0.1",
            dashboard_address=None,
            resources=RESOURCE,
            security=security(grid, kind),
        )
    elif kind == "slurm":
        from dask_jobqueue import SLURMCluster

        slurm = grid.slurm
        options = {"dashboard_address": "127.0.0.1:0"}  # its status pages: plain HTTP, no login
        if slurm.host:
            options["host"] = slurm.host
        cluster = SLURMCluster(
            queue=slurm.partition,
            cores=slurm.cores,
            processes=1,
            memory=slurm.memory,
            walltime=slurm.walltime,
            job_extra_directives=slurm.extra,
            python=sys.executable,
            log_directory=str(workdir / "slurm"),
            worker_extra_args=["--resources", resources],
            scheduler_options=options,
            security=security(grid, kind),
            shared_temp_directory=str(workdir),
        )
        cluster.scale(jobs=slurm.jobs)
    else:
        raise GridError(f"--cluster {kind}: expected local or slurm")
    try:
        yield cluster
    finally:
        cluster.close()


def _free_port(host: str) -> int:
    with socket.socket() as probe:
        probe.bind((host, 0))
        return probe.getsockname()[1]


def _owner_only(path: Path, text: str) -> None:
    """``text`` in a new file ``path`` that only its owner can read or write."""
    path.unlink(missing_ok=True)
    with os.fdopen(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600), "w") as out:
        out.write(text)


@contextmanager
def mlflow_server(store: Path, artifacts: Path, workdir: Path, host: str) -> Iterator[dict]:
    """``mlflow server`` on ``store`` (sqlite) until the block ends, with MLflow's basic-auth
    app and one user, whose password is made now and kept in ``workdir``'s
    ``mlflow-auth.ini`` (owner-only). Yields the environment of its clients:
    MLFLOW_TRACKING_URI and the user's MLFLOW_TRACKING_USERNAME / MLFLOW_TRACKING_PASSWORD."""
    port = _free_port(host)
    uri = f"http://{host}:{port}"
    password = secrets.token_urlsafe(32)
    config, database = workdir / LOGIN, workdir / "mlflow-auth.db"
    log = workdir / "mlflow.log"
    database.unlink(missing_ok=True)  # the admin is made on a new database only
    _owner_only(config, AUTH.format(database=database, user=MLFLOW_USER, password=password))
    command = [
        sys.executable,
        "-m",
        "mlflow",
        "server",
        "--host",
        host,
        "--port",
        str(port),
        "--backend-store-uri",
        f"sqlite:///{store}",
        "--artifacts-destination",
        str(artifacts),
        "--workers",
        "1",
        "--app-name",
        "basic-auth",
    ]
    # the file's user, not one that MLFLOW_AUTH_ADMIN_* of the caller's environment would name
    env = {k: v for k, v in os.environ.items() if not k.startswith("MLFLOW_AUTH_")}
    env |= {
        "MLFLOW_AUTH_CONFIG_PATH": str(config),
        "MLFLOW_FLASK_SERVER_SECRET_KEY": secrets.token_urlsafe(32),  # for its forms' CSRF
        # without its job runner: a dozen consumer processes that take the CPUs for a minute
        "MLFLOW_SERVER_ENABLE_JOB_EXECUTION": "false",
    }
    # under amend.grid.supervise, in a session of its own: the terminal's Ctrl-C leaves it
    # up for the stages that end their runs as the grid stops, and it ends with the grid
    server = subprocess.Popen(wrapped(command, log), env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + SERVER_START_S
        while not _healthy(uri):
            if server.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"mlflow server did not start on {uri}; its log: {log}")
            time.sleep(0.5)
        yield {
            "MLFLOW_TRACKING_URI": uri,
            "MLFLOW_TRACKING_USERNAME": MLFLOW_USER,
            "MLFLOW_TRACKING_PASSWORD": password,
        }
    finally:
        server.terminate()
        try:
            server.wait(30)
        except subprocess.TimeoutExpired:
            server.kill()


def _healthy(uri: str) -> bool:
    try:
        with urllib.request.urlopen(f"{uri}/health", timeout=2) as response:
            return response.status == 200
    except OSError:
        return False
