"""Stage ``experts@<fold>``: C backbones trained with the paper's eq. 1 weights."""

import os

import mlflow
import pandas as pd
import torch

from amend.data.batches import load_split
from amend.io import load_arrays, load_checkpoint, save_checkpoint, write_csv, write_json
from amend.models.registry import backbone_config, backbone_settings
from amend.moe.experts import expert_path, train_experts
from amend.tracking import flat_metrics, log_epoch, stage_run
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "pretrained", "clusters", "out", "metrics", "plots"
    )
    seed_everything(params.seed)
    train, val = (load_split(args.data / f"{split}.npz") for split in ("train", "val"))
    clusters = load_arrays(args.clusters)
    labels = {s: torch.from_numpy(clusters[f"{s}_labels"]) for s in ("train", "val")}
    pretrained = load_checkpoint(args.pretrained)["state_dict"]
    n_experts = params.cluster.n_clusters
    processes = min(n_experts, 2 * (os.cpu_count() or 1))  # single-thread workers
    results = train_experts(train, val, labels, pretrained, params, processes, CHECKPOINTS)
    name = params.backbone.name
    config = backbone_config(params.backbone, backbone_settings(name, params.backbones[name]))
    context, summary, logged = tracking(), {}, params.flat()
    for c, result in enumerate(results):
        with stage_run(context, "experts", args.fold, logged | {"expert": c}, part=f"expert{c}"):
            curve = [log_epoch(epoch) for epoch in result.history]  # logged once trained
            save_checkpoint(expert_path(args.out, c), result.state_dict, config)
            write_csv(args.plots / f"expert{c}.csv", pd.DataFrame(curve))
            best = result.history[result.best_epoch - 1].val
            summary[f"expert{c}"] = {"best_epoch": result.best_epoch, **best}
            mlflow.log_metrics(flat_metrics({"best": summary[f"expert{c}"]}))
    write_json(args.metrics, summary)
