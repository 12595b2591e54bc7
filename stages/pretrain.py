"""Stage ``pretrain@<fold>``: the Traj++ EWTA backbone, its checkpoint and test metrics."""

from __future__ import annotations

import argparse

import mlflow
import pandas as pd
from torch import nn

from amend.config import BackboneConfig, Params, TrainConfig
from amend.data.batches import Batch, load_fold
from amend.io import save_checkpoint, save_errors, write_csv, write_json
from amend.metrics import tail_table
from amend.models.registry import build_backbone
from amend.report import flat_metrics
from amend.tracking import stage_run
from amend.train import evaluate, fit, trajectory_validation
from stages.common import CHECKPOINTS, epoch_logger, parse_args, seed_everything, tracking


def train_and_test(
    args: argparse.Namespace,
    params: Params,
    model: nn.Module,
    backbone: BackboneConfig,
    train_cfg: TrainConfig,
    splits: tuple[Batch, Batch, Batch],
    stage: str,
    method: str,
    part: str | None = None,
    logged: dict[str, object] | None = None,
    **fit_options,
) -> None:
    """Train ``model`` (built from ``backbone``) on the fold with the shared loop under
    ``train_cfg`` (and ``fit_options``), save the checkpoint, and write the test split's
    metrics as block ``method``, their per-sample errors and the learning curve. logged:
    extra MLflow params."""
    train, val, test = splits
    logged = {
        "seed": params.seed,
        "data.augment_rotation_deg": params.data.augment_rotation_deg,
        **(logged or {}),
    }
    for section, config in (("backbone", backbone), ("train", train_cfg)):
        logged.update({f"{section}.{k}": v for k, v in config.model_dump().items()})
    with stage_run(tracking(params), stage, args.fold, logged, part):
        curve: list[dict[str, float]] = []
        result = fit(
            model,
            train,
            train_cfg,
            validate=trajectory_validation(val, train_cfg.eval_batch_size),
            seed=params.seed,
            n_start=model.n_start,
            augment_deg=params.data.augment_rotation_deg,
            on_epoch=epoch_logger(curve),
            **fit_options,
        )
        model.load_state_dict(result.state_dict)
        save_checkpoint(args.model, model.state_dict(), backbone.model_dump())
        ade, fde = evaluate(model, test, train_cfg.eval_batch_size)
        metrics = {"n_test": len(test), method: tail_table(ade, fde, test.difficulty)}
        save_errors(args.errors, test.difficulty, {method: (ade, fde)})
        write_json(args.metrics, metrics)
        write_csv(args.plots, pd.DataFrame(curve))
        mlflow.log_metrics({"best_epoch": result.best_epoch, **flat_metrics(metrics)})


if __name__ == "__main__":
    args, params = parse_args(__doc__, "fold", "data", "model", "metrics", "errors", "plots")
    seed_everything(params.seed)
    model = build_backbone(params.backbone)
    splits = load_fold(args.data)
    train_and_test(
        args,
        params,
        model,
        params.backbone,
        params.train,
        splits,
        "pretrain",
        "ewta",
        checkpoints=CHECKPOINTS,
    )
