"""Stage ``pretrain@<fold>``: the Traj++ EWTA backbone, its checkpoint and test metrics."""

import mlflow
import pandas as pd

from amend.config import flatten
from amend.data.batches import load_split
from amend.io import save_checkpoint, write_csv, write_json
from amend.metrics import tail_table
from amend.models.registry import build_backbone
from amend.report import flat_metrics
from amend.tracking import stage_run
from amend.train import evaluate, fit, trajectory_validation
from stages.common import epoch_logger, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(__doc__, "fold", "data", "model", "metrics", "plots")
    seed_everything(params.seed)
    train, val, test = (
        load_split(args.data / f"{split}.npz") for split in ("train", "val", "test")
    )
    logged = {"seed": params.seed, "data.augment_rotation_deg": params.data.augment_rotation_deg}
    logged.update(flatten(params, "backbone", "train"))
    with stage_run(tracking(params), "pretrain", args.fold, logged):
        curve: list[dict[str, float]] = []
        model = build_backbone(params.backbone)
        result = fit(
            model,
            train,
            params.train,
            validate=trajectory_validation(val, params.train.eval_batch_size),
            seed=params.seed,
            n_start=params.backbone.n_hypotheses,
            augment_deg=params.data.augment_rotation_deg,
            on_epoch=epoch_logger(curve),
        )
        model.load_state_dict(result.state_dict)
        save_checkpoint(args.model, model.state_dict(), params.backbone.model_dump())
        ade, fde = evaluate(model, test, params.train.eval_batch_size)
        metrics = {"n_test": len(test), "ewta": tail_table(ade, fde, test.difficulty)}
        write_json(args.metrics, metrics)
        write_csv(args.plots, pd.DataFrame(curve))
        mlflow.log_metrics({"best_epoch": result.best_epoch, **flat_metrics(metrics)})
