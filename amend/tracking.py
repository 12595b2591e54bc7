"""MLflow bookkeeping: one parent run per pipeline execution, one child per stage.

DVC metrics files are the source of truth; MLflow mirrors them for browsing and for
comparing sweeps. Stages (and ``amend.pipeline``, which they share) and a grid's runs
(``amend.grid``) call this module.
"""

from __future__ import annotations

import fcntl
import os
import signal
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from amend.train import Epoch

PIPELINE_TAG = "amend.pipeline"  # on the parent and on every child
ROLE_TAG = "amend.role"  # "pipeline" on the parent, "stage" on children


@dataclass(frozen=True)
class Tracking:
    """Where and under which names a stage logs."""

    uri: str  # MLflow tracking URI
    root: Path  # project root: artifacts go to root/mlruns, the lock file beside them
    experiment: str
    pipeline: str  # parent run name: DVC experiment name, or git revision + params hash
    tags: dict[str, str] = field(default_factory=dict)


def default_uri(root: Path) -> str:
    return f"sqlite:///{root / 'mlflow.db'}"


@contextmanager
def _locked(root: Path) -> Iterator[None]:
    """Serialise store creation and parent lookup across stages started at once."""
    with (root / ".mlflow.lock").open("a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _client(uri: str):
    os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
    from mlflow.tracking import MlflowClient

    return MlflowClient(tracking_uri=uri)


def experiment_id(uri: str, name: str, root: Path) -> str:
    """The id of MLflow experiment ``name`` at ``uri``, created if absent with its artifacts
    in ``root/mlruns``."""
    client = _client(uri)
    experiment = client.get_experiment_by_name(name)
    if experiment is not None:
        return experiment.experiment_id
    return client.create_experiment(name, (root / "mlruns").resolve().as_uri())


def parent_run_id(tracking: Tracking) -> str:
    """Create the database, experiment and parent run once; return the parent's id."""
    with _locked(tracking.root):
        client = _client(tracking.uri)  # creates / migrates the store on first use
        experiment = experiment_id(tracking.uri, tracking.experiment, tracking.root)
        found = client.search_runs(
            [experiment],
            f"tags.`{ROLE_TAG}` = 'pipeline' and tags.`{PIPELINE_TAG}` = '{tracking.pipeline}'",
            max_results=1,
        )
        if found:
            return found[0].info.run_id
        run = client.create_run(
            experiment,
            run_name=tracking.pipeline,
            tags={ROLE_TAG: "pipeline", PIPELINE_TAG: tracking.pipeline, **tracking.tags},
        )
        client.set_terminated(run.info.run_id)
        return run.info.run_id


def _terminate(signum: int, frame: object) -> None:
    """SIGTERM (``kill``, a job scheduler) as an exception, so the stage's run is ended."""
    raise SystemExit(128 + signum)


@contextmanager
def stage_run(
    tracking: Tracking,
    stage: str,
    fold: str | None,
    params: dict[str, object],
    part: str | None = None,
) -> Iterator[object]:
    """A child run of the pipeline's parent, active for ``mlflow.log_*`` in the block.

    part: one of several runs of a stage (an expert), named ``<stage>@<fold>/<part>``.
    The run ends FAILED on an exception and KILLED when interrupted (Ctrl-C, SIGTERM), so
    a stopped stage does not stay RUNNING in the MLflow UI.
    """
    import mlflow

    parent = parent_run_id(tracking)
    client = _client(tracking.uri)
    experiment_id = client.get_run(parent).info.experiment_id
    name = stage if fold is None else f"{stage}@{fold}"
    name = name if part is None else f"{name}/{part}"
    tags = {
        "mlflow.parentRunId": parent,
        "amend.stage": stage,
        "amend.fold": fold or "",
        "amend.part": part or "",
        ROLE_TAG: "stage",
        PIPELINE_TAG: tracking.pipeline,
        **tracking.tags,
    }
    child = client.create_run(experiment_id, run_name=name, tags=tags)
    mlflow.set_tracking_uri(tracking.uri)
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        with mlflow.start_run(run_id=child.info.run_id) as run:
            if params:
                mlflow.log_params(params)
            try:
                yield run
            except (KeyboardInterrupt, SystemExit):
                mlflow.end_run("KILLED")
                raise
    finally:
        signal.signal(signal.SIGTERM, previous)


def log_epoch(epoch: Epoch) -> dict[str, float]:
    """One epoch to the active MLflow run (step = epoch); its row of the learning curve."""
    import mlflow

    row = epoch.row()
    mlflow.log_metrics({k: v for k, v in row.items() if k != "epoch"}, step=epoch.epoch)
    return row


def epoch_logger(curve: list[dict[str, float]]) -> Callable[[Epoch], None]:
    """``fit``'s callback: each epoch logged as it ends (``log_epoch``) and added to ``curve``."""
    return lambda epoch: curve.append(log_epoch(epoch))


def log_to_parent(tracking: Tracking, params: dict[str, object], metrics: dict[str, float]) -> None:
    """Every parameter and the summary metrics on the parent run, for comparing sweeps."""
    from mlflow.entities import Metric, Param

    client = _client(tracking.uri)
    run_id = parent_run_id(tracking)
    logged = client.get_run(run_id).data.params
    new = [Param(k, str(v)) for k, v in params.items() if k not in logged]
    now = int(time.time() * 1000)
    client.log_batch(run_id, metrics=[Metric(k, v, now, 0) for k, v in metrics.items()], params=new)


def flat_metrics(payload: dict, prefix: str = "") -> dict[str, float]:
    """Nested metrics ``{"ewta": {"all": {"ade": x}}}`` as ``{"ewta.all.ade": x}``."""
    flat: dict[str, float] = {}
    for key, value in payload.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flat_metrics(value, f"{name}."))
        else:
            flat[name] = float(value)
    return flat
