"""Stage ``rank@<fold>``: every expert on every train/val sample; c_best per sample."""

import mlflow
import numpy as np

from amend.data.batches import load_split
from amend.io import load_arrays, save_arrays, write_json
from amend.moe.experts import load_experts
from amend.moe.ranking import best_expert, expert_errors
from amend.tracking import flat_metrics, stage_run
from stages.common import parse_args, seed_everything, tracking

SPLITS = ("train", "val")

if __name__ == "__main__":
    args, params = parse_args(__doc__, "fold", "data", "experts", "clusters", "out", "metrics")
    seed_everything(params.seed)
    n_clusters = params.cluster.n_clusters
    with stage_run(tracking(), "rank", args.fold, params.flat()):
        experts = load_experts(args.experts, n_clusters)
        clusters = load_arrays(args.clusters)
        arrays, metrics = {}, {}
        for split in SPLITS:
            data = load_split(args.data / f"{split}.npz")
            ade, fde = expert_errors(experts, data, params.train.eval_batch_size)
            c_best = best_expert(ade, fde).numpy()
            arrays.update({f"{split}_ade": ade.numpy(), f"{split}_fde": fde.numpy()})
            arrays[f"{split}_c_best"] = c_best
            share = np.bincount(c_best, minlength=n_clusters) / len(c_best)
            metrics[split] = {
                "c_best_share": {f"expert{c}": value for c, value in enumerate(share)},
                "c_best_is_own_cluster": float((c_best == clusters[f"{split}_labels"]).mean()),
            }
        save_arrays(args.out, arrays)
        write_json(args.metrics, metrics)
        mlflow.log_metrics(flat_metrics(metrics))
