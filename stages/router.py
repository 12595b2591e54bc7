"""Stage ``router@<fold>``: the router, trained on c_best, selected on validation accuracy."""

import dataclasses

import mlflow
import pandas as pd
import torch

from amend.data.batches import load_split
from amend.io import load_arrays, save_checkpoint, write_csv, write_json
from amend.models.registry import load_backbone
from amend.moe.router import Router, accuracy_validation
from amend.tracking import epoch_logger, flat_metrics, stage_run
from amend.train import fit
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "pretrained", "ranking", "out", "metrics", "plots"
    )
    seed_everything(params.seed)
    ranking = load_arrays(args.ranking)
    train, val = (
        dataclasses.replace(
            load_split(args.data / f"{split}.npz"),
            label=torch.from_numpy(ranking[f"{split}_c_best"]).long(),
        )
        for split in ("train", "val")
    )
    with stage_run(tracking(), "router", args.fold, params.flat()):
        router = Router(load_backbone(args.pretrained).encoder, params.cluster.n_clusters)
        curve: list[dict[str, float]] = []
        result = fit(
            router,
            train,
            params.train,
            validate=accuracy_validation(val, params.train.eval_batch_size),
            seed=params.seed,
            n_start=1,  # no hypotheses: only the stopping rule of the schedule applies
            on_epoch=epoch_logger(curve),
            checkpoints=CHECKPOINTS,
        )
        save_checkpoint(args.out, result.state_dict, {"n_experts": params.cluster.n_clusters})
        write_csv(args.plots, pd.DataFrame(curve))
        best = result.history[result.best_epoch - 1].val
        metrics = {"best_epoch": result.best_epoch, **best}
        write_json(args.metrics, metrics)
        mlflow.log_metrics(flat_metrics({"best": metrics}))
