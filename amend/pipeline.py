"""The backbone stages' one train-and-test: ``pretrain``, ``baseline`` and ``fend``.

Each trains a backbone on a fold with the shared loop, keeps its best checkpoint and
writes the same test outputs, so Table I's rows differ only in the model and schedule.
The stage passes everything in (typed params, its MLflow context, its output paths);
nothing here reads params.yaml, arguments or the environment.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from torch import nn

from amend.config.train import TrainConfig
from amend.data.batches import Batch
from amend.io import save_checkpoint, save_errors, write_csv, write_json
from amend.metrics import tail_table
from amend.models.registry import backbone_config
from amend.tracking import Tracking, epoch_logger, flat_metrics, stage_run
from amend.train import evaluate, fit, trajectory_validation


@dataclass(frozen=True)
class BackboneOutputs:
    """The files of a trained and tested backbone (the stage's declared outputs)."""

    model: Path  # the best checkpoint
    metrics: Path  # JSON: n_test and the test split's tail table under the method's name
    errors: Path  # per-sample minADE / minFDE of the test split
    plots: Path  # CSV: the learning curve, one row per epoch


def train_and_test(
    model: nn.Module,
    train_cfg: TrainConfig,
    splits: tuple[Batch, Batch, Batch],
    outputs: BackboneOutputs,
    *,
    seed: int,
    augment_deg: int,
    context: Tracking,
    stage: str,
    fold: str,
    method: str,
    part: str | None = None,
    logged: dict[str, object] | None = None,
    **fit_options,
) -> None:
    """Train the backbone ``model`` on the fold with the shared loop under ``train_cfg``
    (and ``fit_options``), from ``seed`` with rotations by multiples of ``augment_deg``;
    save the checkpoint, and write the test split's metrics as block ``method``, their
    per-sample errors and the learning curve, in the MLflow run ``<stage>@<fold>[/<part>]``
    of ``context``. logged: the stage's MLflow params, to which the backbone's and the
    schedule's values as trained are added."""
    import mlflow

    train, val, test = splits
    logged = dict(logged or {})
    for section, config in (("backbone", model.config), ("train", train_cfg)):
        logged.update({f"{section}.{k}": v for k, v in config.model_dump().items()})
    with stage_run(context, stage, fold, logged, part):
        curve: list[dict[str, float]] = []
        result = fit(
            model,
            train,
            train_cfg,
            validate=trajectory_validation(val, train_cfg.eval_batch_size),
            seed=seed,
            n_start=model.n_start,
            augment_deg=augment_deg,
            on_epoch=epoch_logger(curve),
            **fit_options,
        )
        model.load_state_dict(result.state_dict)
        save_checkpoint(
            outputs.model, model.state_dict(), backbone_config(model.config, model.settings)
        )
        ade, fde = evaluate(model, test, train_cfg.eval_batch_size)
        metrics = {"n_test": len(test), method: tail_table(ade, fde, test.difficulty)}
        save_errors(outputs.errors, test.difficulty, {method: (ade, fde)})
        write_json(outputs.metrics, metrics)
        write_csv(outputs.plots, pd.DataFrame(curve))
        mlflow.log_metrics({"best_epoch": result.best_epoch, **flat_metrics(metrics)})
