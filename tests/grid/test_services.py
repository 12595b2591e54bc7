"""The grid's services let in the grid alone: its Dask cluster only the grid's certificate,
its MLflow server only the password made for it."""

from __future__ import annotations

import configparser
import os
import urllib.error
import urllib.request
from pathlib import Path
from unittest import mock

import pytest
from distributed import Client
from distributed.security import Security
from pydantic import ValidationError

from amend.grid.services import (
    LOGIN,
    STAGE_THREADS,
    dask_cluster,
    mlflow_server,
    security,
    stage_environment,
)
from amend.grid.spec import Grid, Slurm, Tls
from amend.tracking import experiment_id
from stages.common import THREADS

GRID = Grid(name="g", into=["table2"], local={"workers": 1})


def test_the_mlflow_server_asks_for_the_grids_password(tmp_path: Path) -> None:
    with mlflow_server(
        tmp_path / "mlflow.db", tmp_path / "artifacts", tmp_path, "127.0.0.1"
    ) as env:
        login = tmp_path / LOGIN
        assert login.stat().st_mode & 0o777 == 0o600
        settings = configparser.ConfigParser()
        settings.read(login)
        password = env["MLFLOW_TRACKING_PASSWORD"]
        assert settings["mlflow"]["admin_password"] == password
        uri = env["MLFLOW_TRACKING_URI"]
        search = f"{uri}/api/2.0/mlflow/experiments/search?max_results=1"
        create = urllib.request.Request(
            f"{uri}/api/2.0/mlflow/experiments/create",
            data=b'{"name": "intruder"}',
            headers={"Content-Type": "application/json"},
        )
        for request in (urllib.request.Request(search), create):
            with pytest.raises(urllib.error.HTTPError) as refused:
                urllib.request.urlopen(request, timeout=10)
            assert refused.value.code == 401
        with mock.patch.dict(os.environ, env):
            assert experiment_id(uri, "grid", tmp_path)  # the grid's client gets in
    assert password not in (tmp_path / "mlflow.log").read_text()


def test_a_client_without_the_grids_certificate_is_refused(tmp_path: Path) -> None:
    with dask_cluster("local", GRID, tmp_path) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tls://127.0.0.1:")
        with Client(cluster) as client:  # the grid's own
            assert client.submit(sum, [1, 2]).result() == 3
        with pytest.raises(OSError, match="TLS certificate does not match"):
            Client(address, security=Security.temporary(), timeout=5)  # another certificate
        with pytest.raises(OSError):
            Client(address.replace("tls://", "tcp://"), timeout=5)  # none


def test_a_sites_certificate_serves_every_role(tmp_path: Path) -> None:
    made = Security.temporary()
    cert, key = tmp_path / "grid.pem", tmp_path / "grid.key"
    cert.write_text(made.tls_ca_file)
    key.write_text(made.tls_worker_key)
    key.chmod(0o640)
    with pytest.raises(ValidationError, match="others may read or change it; chmod 600 it"):
        Tls(ca_file=cert, cert=cert, key=key)
    key.chmod(0o600)
    grid = GRID.model_copy(update={"slurm": Slurm(tls=Tls(ca_file=cert, cert=cert, key=key))})
    site = security(grid, "slurm")
    assert site.require_encryption and site.tls_ca_file == site.tls_worker_cert == str(cert)
    assert site.tls_worker_key == site.tls_scheduler_key == site.tls_client_key == str(key)
    assert site.get_listen_args("scheduler")["ssl_context"]  # the files make a TLS context
    assert security(GRID, "slurm").tls_ca_file != security(GRID, "slurm").tls_ca_file  # made


def test_the_credential_block_restores_the_environment(monkeypatch) -> None:
    from amend.grid.run import environment

    monkeypatch.setenv("AMEND_TEST_SET", "before")
    monkeypatch.delenv("AMEND_TEST_NEW", raising=False)
    with environment({"AMEND_TEST_SET": "inside", "AMEND_TEST_NEW": "inside"}):
        assert os.environ["AMEND_TEST_SET"] == os.environ["AMEND_TEST_NEW"] == "inside"
    assert os.environ["AMEND_TEST_SET"] == "before" and "AMEND_TEST_NEW" not in os.environ


def test_stages_that_crowd_the_cores_wait_asleep() -> None:
    assert STAGE_THREADS == THREADS
    cores = len(os.sched_getaffinity(0))
    crowded = Grid(name="g", into=["table2"], local={"workers": cores // THREADS + 1})
    if cores >= THREADS:
        fits = Grid(name="g", into=["table2"], local={"workers": cores // THREADS})
        assert stage_environment("local", fits) == {}
    assert stage_environment("local", crowded) == {"OMP_WAIT_POLICY": "PASSIVE"}
    assert stage_environment("slurm", crowded) == {}  # a job's cores are its worker's
