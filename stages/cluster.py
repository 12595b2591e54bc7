"""Stage ``cluster@<fold>``: K-means on the pretrained latent or the future endpoints."""

import mlflow
import numpy as np

from amend.data.batches import load_split
from amend.figures import latent_projection, mean_futures, save_figure
from amend.io import save_arrays, write_json
from amend.models.registry import load_backbone
from amend.moe.clustering import (
    basis_features,
    cluster_sizes,
    encode_split,
    fit_centroids,
    latent_centroids,
    nearest,
)
from amend.tracking import flat_metrics, stage_run
from stages.common import parse_args, seed_everything, tracking

SPLITS = ("train", "val", "test")

if __name__ == "__main__":
    args, params = parse_args(__doc__, "fold", "data", "pretrained", "out", "metrics", "plots")
    seed_everything(params.seed)
    cfg = params.cluster
    with stage_run(tracking(), "cluster", args.fold, params.flat()):
        model = load_backbone(args.pretrained)
        data = {split: load_split(args.data / f"{split}.npz") for split in SPLITS}
        latent = {s: encode_split(model, d, params.train.eval_batch_size) for s, d in data.items()}
        features = {s: basis_features(cfg.basis, latent[s], data[s]) for s in SPLITS}
        centroids = fit_centroids(features["train"], cfg.n_clusters, cfg.n_init, params.seed)
        labels = {s: nearest(features[s], centroids) for s in SPLITS}
        sizes, near_empty = cluster_sizes(labels["train"], cfg.n_clusters)
        routing = latent_centroids(latent["train"], labels["train"], cfg.n_clusters)
        arrays = {f"{s}_labels": labels[s] for s in SPLITS}
        # (C, D) in the basis space; (C, 64) latent centres for cluster-based routing
        save_arrays(args.out, {"centroids": centroids, "latent_centroids": routing, **arrays})
        val_sizes = np.bincount(labels["val"], minlength=cfg.n_clusters)
        metrics = {
            "train_size": {f"cluster{c}": size for c, size in enumerate(sizes)},
            "val_size": {f"cluster{c}": int(size) for c, size in enumerate(val_sizes)},
            "near_empty": near_empty,
        }
        write_json(args.metrics, metrics)
        figures = {
            "latent_projection.png": latent_projection(
                latent["train"].numpy(), labels["train"], params.seed
            ),
            "mean_future.png": mean_futures(data["train"].y.numpy(), labels["train"]),
        }
        for name, figure in figures.items():
            save_figure(figure, args.plots / name)
        mlflow.log_metrics(flat_metrics({k: metrics[k] for k in ("train_size", "val_size")}))
        mlflow.set_tag("amend.near_empty_clusters", str(near_empty))
        mlflow.log_artifacts(str(args.plots), "plots")
