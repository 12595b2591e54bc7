"""Stage ``fend-classes@<fold>``: FEND's pattern classes (DESIGN §7, step 1): K-means on
the autoencoder codes of the training samples, one labelling per granularity."""

import mlflow
import numpy as np

from amend.data.batches import load_split
from amend.io import load_checkpoint, save_arrays, write_json
from amend.models.fend import TrajectoryAutoencoder
from amend.moe.clustering import cluster_sizes, fit_centroids, nearest
from amend.tracking import stage_run
from amend.train import infer
from stages.common import parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(__doc__, "fold", "data", "autoencoder", "out", "metrics")
    seed_everything(params.seed)
    cfg = params.fend
    with stage_run(tracking(), "fend-classes", args.fold, params.flat()):
        model = TrajectoryAutoencoder()
        model.load_state_dict(load_checkpoint(args.autoencoder)["state_dict"])
        train = load_split(args.data / "train.npz")
        codes = infer(model, model.codes, train, params.train.eval_batch_size).double().numpy()
        labels, metrics = [], {}
        for n_classes in cfg.granularities:
            centroids = fit_centroids(codes, n_classes, cfg.n_init, params.seed)
            labels.append(nearest(codes, centroids))
            sizes, near_empty = cluster_sizes(labels[-1], n_classes)
            metrics[f"classes{n_classes}"] = {
                "min_size": min(sizes),
                "max_size": max(sizes),
                "near_empty": near_empty,
            }
        save_arrays(args.out, {"train_labels": np.stack(labels, axis=1)})
        write_json(args.metrics, metrics)
        mlflow.log_metrics(
            {
                f"{g}.{k}": v
                for g, block in metrics.items()
                for k, v in block.items()
                if k != "near_empty"
            }
        )
