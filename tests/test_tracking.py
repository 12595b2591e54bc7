"""amend.tracking on a real MLflow store (sqlite in a temporary folder)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from amend.tracking import PIPELINE_TAG, ROLE_TAG, Tracking, epoch_logger, stage_run
from amend.train import Epoch

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")

import mlflow  # noqa: E402
from mlflow.tracking import MlflowClient  # noqa: E402


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One sqlite store for the module: creating its tables takes a few seconds."""
    return tmp_path_factory.mktemp("mlflow")


def _tracking(root: Path, experiment: str, pipeline: str) -> Tracking:
    uri = f"sqlite:///{root / 'mlflow.db'}"
    return Tracking(uri, root, experiment, pipeline, tags={"mlflow.source.git.commit": "abc"})


def _runs(tracking: Tracking) -> list:
    client = MlflowClient(tracking_uri=tracking.uri)
    experiment = client.get_experiment_by_name(tracking.experiment)
    return client.search_runs([experiment.experiment_id]) if experiment else []


def test_two_stages_share_one_parent(store: Path) -> None:
    tracking = _tracking(store, "shared-parent", "rev1-params1")
    with stage_run(tracking, "fetch", None, {}):
        mlflow.log_metric("n_files", 24)
    with stage_run(tracking, "fold-split", "hotel", {"data.radius_m": 3.0}) as run:
        mlflow.log_metric("test.n_samples", 7)
        child_id = run.info.run_id

    runs = _runs(tracking)
    parents = [r for r in runs if r.data.tags.get(ROLE_TAG) == "pipeline"]
    assert len(parents) == 1
    parent = parents[0]
    assert parent.info.run_name == "rev1-params1"
    assert parent.data.tags[PIPELINE_TAG] == "rev1-params1"
    assert parent.data.tags["mlflow.source.git.commit"] == "abc"

    children = {r.info.run_name: r for r in runs if r.data.tags.get(ROLE_TAG) == "stage"}
    assert set(children) == {"fetch", "fold-split@hotel"}
    for child in children.values():
        assert child.data.tags["mlflow.parentRunId"] == parent.info.run_id
        assert child.data.tags[PIPELINE_TAG] == "rev1-params1"
        assert child.info.status == "FINISHED"
    fetch, split = children["fetch"], children["fold-split@hotel"]
    assert fetch.data.tags["amend.stage"] == "fetch"
    assert fetch.data.tags.get("amend.fold", "") == ""
    assert fetch.data.metrics == {"n_files": 24.0}
    assert split.info.run_id == child_id
    assert split.data.tags["amend.stage"] == "fold-split"
    assert split.data.tags["amend.fold"] == "hotel"
    assert split.data.params == {"data.radius_m": "3.0"}  # MLflow stores params as text
    assert split.data.metrics == {"test.n_samples": 7.0}


def test_each_epoch_is_logged_at_its_step_and_kept_as_a_curve_row(store: Path) -> None:
    tracking = _tracking(store, "epochs", "rev1-params1")
    curve: list[dict[str, float]] = []
    on_epoch = epoch_logger(curve)
    with stage_run(tracking, "pretrain", "eth", {}) as run:
        for epoch, fde in ((1, 2.0), (2, 1.5)):
            on_epoch(Epoch(epoch, loss=fde / 2, n=20, lr=1e-3, seconds=0.5, val={"val_fde": fde}))
    assert curve == [
        {"epoch": 1, "loss": 1.0, "n": 20, "lr": 1e-3, "seconds": 0.5, "val_fde": 2.0},
        {"epoch": 2, "loss": 0.75, "n": 20, "lr": 1e-3, "seconds": 0.5, "val_fde": 1.5},
    ]
    client = MlflowClient(tracking_uri=tracking.uri)
    history = client.get_metric_history(run.info.run_id, "val_fde")
    assert [(m.step, m.value) for m in history] == [(1, 2.0), (2, 1.5)]
    assert set(client.get_run(run.info.run_id).data.metrics) == {
        "loss",
        "n",
        "lr",
        "seconds",
        "val_fde",
    }


def test_another_pipeline_name_makes_a_second_parent(store: Path) -> None:
    first = _tracking(store, "two-parents", "rev1-params1")
    second = _tracking(store, "two-parents", "rev1-params2")
    with stage_run(first, "fetch", None, {}):
        pass
    with stage_run(second, "fetch", None, {}):
        pass
    with stage_run(first, "fold-split", "eth", {}):
        pass

    runs = _runs(first)
    parents = {r.info.run_name: r for r in runs if r.data.tags.get(ROLE_TAG) == "pipeline"}
    assert set(parents) == {"rev1-params1", "rev1-params2"}
    children = [r for r in runs if r.data.tags.get(ROLE_TAG) == "stage"]
    assert len(children) == 3
    by_parent: dict[str, list[str]] = {}
    for child in children:
        by_parent.setdefault(child.data.tags["mlflow.parentRunId"], []).append(child.info.run_name)
    assert sorted(by_parent[parents["rev1-params1"].info.run_id]) == ["fetch", "fold-split@eth"]
    assert by_parent[parents["rev1-params2"].info.run_id] == ["fetch"]


def test_a_failing_stage_is_marked_failed(store: Path) -> None:
    tracking = _tracking(store, "failing", "rev1-params1")
    with pytest.raises(RuntimeError, match="boom"), stage_run(tracking, "train", "zara1", {}):
        raise RuntimeError("boom")
    (child,) = [r for r in _runs(tracking) if r.data.tags.get(ROLE_TAG) == "stage"]
    assert child.info.run_name == "train@zara1"
    assert child.info.status == "FAILED"
    assert mlflow.active_run() is None


INTERRUPTED_SCRIPT = """
import signal, sys, time
from pathlib import Path
from amend.tracking import Tracking, stage_run
# Ctrl-C as in a terminal, also when pytest runs in a background job that ignores SIGINT
signal.signal(signal.SIGINT, signal.default_int_handler)
root = Path(sys.argv[1])
tracking = Tracking(f"sqlite:///{root / 'mlflow.db'}", root, "interrupted", "rev-params")
with stage_run(tracking, "pretrain", "eth", {}):
    print("ready", flush=True)
    time.sleep(120)
"""


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_an_interrupted_stage_is_marked_killed(tmp_path: Path, signum: int) -> None:
    """``kill`` (SIGTERM) or Ctrl-C (SIGINT) mid-stage: the run ends KILLED, not RUNNING."""
    env = {**os.environ, "MLFLOW_DISABLE_TELEMETRY": "true"}
    command = [sys.executable, "-c", INTERRUPTED_SCRIPT, str(tmp_path)]
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline() == "ready\n"
    process.send_signal(signum)
    assert process.wait(timeout=60) != 0
    (child,) = [
        r for r in _runs(_tracking(tmp_path, "interrupted", "")) if r.data.tags[ROLE_TAG] == "stage"
    ]
    assert child.info.status == "KILLED"


def test_experiment_artifacts_live_under_the_root(store: Path) -> None:
    tracking = _tracking(store, "artifacts", "rev1-params1")
    with stage_run(tracking, "fetch", None, {}):
        pass
    experiment = MlflowClient(tracking_uri=tracking.uri).get_experiment_by_name("artifacts")
    assert experiment.artifact_location == (store / "mlruns").resolve().as_uri()


STAGE_SCRIPT = """
import sys
from pathlib import Path
import mlflow
from amend.tracking import Tracking, stage_run
root = Path(sys.argv[1])
tracking = Tracking(f"sqlite:///{root / 'mlflow.db'}", root, "concurrent", "rev-params")
with stage_run(tracking, "pretrain", sys.argv[2], {"seed": 0}):
    mlflow.log_metric("done", 1)
"""


def test_stages_started_at_once_share_a_new_store(tmp_path: Path) -> None:
    """Three stage processes race to create the database and the parent run."""
    env = {**os.environ, "MLFLOW_DISABLE_TELEMETRY": "true"}
    processes = [
        subprocess.Popen([sys.executable, "-c", STAGE_SCRIPT, str(tmp_path), fold], env=env)
        for fold in ("eth", "hotel", "univ")
    ]
    assert [p.wait(timeout=120) for p in processes] == [0, 0, 0]
    runs = _runs(_tracking(tmp_path, "concurrent", "rev-params"))
    parents = [r for r in runs if r.data.tags.get(ROLE_TAG) == "pipeline"]
    assert len(parents) == 1
    children = [r for r in runs if r.data.tags.get(ROLE_TAG) == "stage"]
    assert sorted(r.data.tags["amend.fold"] for r in children) == ["eth", "hotel", "univ"]
    assert {r.data.tags["mlflow.parentRunId"] for r in children} == {parents[0].info.run_id}
