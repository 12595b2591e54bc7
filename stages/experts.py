"""Stage ``experts@<fold>``: C backbones trained with the paper's eq. 1 weights."""

import mlflow
import pandas as pd
import torch

from amend.config import flatten
from amend.data.batches import load_split
from amend.io import load_arrays, load_checkpoint, save_checkpoint, write_csv, write_json
from amend.moe.experts import expert_path, expert_weights, new_expert
from amend.report import flat_metrics
from amend.tracking import stage_run
from amend.train import fit, trajectory_validation
from stages.common import epoch_logger, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "pretrained", "clusters", "out", "metrics", "plots"
    )
    seed_everything(params.seed)
    train, val = (load_split(args.data / f"{split}.npz") for split in ("train", "val"))
    clusters = load_arrays(args.clusters)
    labels = {s: torch.from_numpy(clusters[f"{s}_labels"]) for s in ("train", "val")}
    pretrained = load_checkpoint(args.pretrained)["state_dict"]
    logged = {"seed": params.seed, "data.augment_rotation_deg": params.data.augment_rotation_deg}
    logged.update(flatten(params, "backbone", "train", "cluster", "expert"))
    context, summary = tracking(params), {}
    for c in range(params.cluster.n_clusters):
        with stage_run(context, "experts", args.fold, logged | {"expert": c}, part=f"expert{c}"):
            weights = {s: expert_weights(labels[s], c, params.expert.alpha) for s in labels}
            torch.manual_seed(params.seed)  # every expert starts as the backbone did
            model = new_expert(params.backbone, params.expert.init, pretrained)
            curve: list[dict[str, float]] = []
            result = fit(
                model,
                train,
                params.train,
                # selection on the expert's own objective: eq. 1 weights on validation
                validate=trajectory_validation(val, params.train.eval_batch_size, weights["val"]),
                seed=params.seed,
                n_start=params.backbone.n_hypotheses,
                augment_deg=params.data.augment_rotation_deg,
                weights=weights["train"],
                on_epoch=epoch_logger(curve),
            )
            config = params.backbone.model_dump()
            save_checkpoint(expert_path(args.out, c), result.state_dict, config)
            write_csv(args.plots / f"expert{c}.csv", pd.DataFrame(curve))
            best = result.history[result.best_epoch - 1].val
            summary[f"expert{c}"] = {"best_epoch": result.best_epoch, **best}
            mlflow.log_metrics(flat_metrics({"best": summary[f"expert{c}"]}))
    write_json(args.metrics, summary)
