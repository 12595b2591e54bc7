"""The grid's services: the Dask cluster its tasks run on, the MLflow server they log to."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from amend.grid.spec import Grid, GridError

RESOURCE = {"experiment": 1}  # each worker runs one experiment at a time, whatever its cores
SERVER_START_S = 120


@contextmanager
def dask_cluster(kind: str, grid: Grid, logs: Path) -> Iterator[object]:
    """A ``distributed.LocalCluster`` (on loopback) or a ``dask_jobqueue.SLURMCluster``."""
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
        )
    elif kind == "slurm":
        from dask_jobqueue import SLURMCluster

        slurm = grid.slurm
        cluster = SLURMCluster(
            queue=slurm.partition,
            cores=slurm.cores,
            processes=1,
            memory=slurm.memory,
            walltime=slurm.walltime,
            job_extra_directives=slurm.extra,
            python=sys.executable,
            log_directory=str(logs),
            worker_extra_args=["--resources", resources],
            scheduler_options={"host": slurm.host} if slurm.host else {},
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


@contextmanager
def mlflow_server(store: Path, artifacts: Path, log: Path, host: str) -> Iterator[str]:
    """``mlflow server`` on ``store`` (sqlite) until the block ends; yields its URI."""
    port = _free_port(host)
    uri = f"http://{host}:{port}"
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
    ]
    log.parent.mkdir(parents=True, exist_ok=True)
    # without its job runner: a dozen consumer processes that take the CPUs for a minute
    env = {**os.environ, "MLFLOW_SERVER_ENABLE_JOB_EXECUTION": "false"}
    with log.open("ab") as out:
        server = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT, env=env)
    try:
        deadline = time.monotonic() + SERVER_START_S
        while not _healthy(uri):
            if server.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"mlflow server did not start on {uri}; its log: {log}")
            time.sleep(0.5)
        yield uri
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
