"""Stage ``diagnose@<fold>``: how learnable and how decisive the router's ``c_best``
labels are; the labels themselves for the report's agreement across seeds."""

import mlflow

from amend.beyond.diagnostics import gap_summary, learnability, past_features
from amend.data.batches import load_split
from amend.io import load_arrays, save_arrays, write_json
from amend.models.registry import load_backbone
from amend.moe.clustering import encode_split
from amend.tracking import flat_metrics, stage_run
from stages.common import parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "pretrained", "clusters", "ranking", "metrics", "labels"
    )
    seed_everything(params.seed)
    with stage_run(tracking(), "diagnose", args.fold, params.flat()):
        backbone = load_backbone(args.pretrained)
        ranking, clusters = load_arrays(args.ranking), load_arrays(args.clusters)
        data = {s: load_split(args.data / f"{s}.npz") for s in ("train", "val")}
        features = {
            "latent": {
                s: encode_split(backbone, d, params.train.eval_batch_size).double().numpy()
                for s, d in data.items()
            },
            "past": {s: past_features(d) for s, d in data.items()},
        }
        labels = {s: ranking[f"{s}_c_best"] for s in data}
        metrics = {
            "n_experts": params.cluster.n_clusters,
            "learnability": {
                name: learnability(
                    f["train"], labels["train"], f["val"], labels["val"], params.seed
                )
                for name, f in features.items()
            },
            "train_gap_m": gap_summary(ranking["train_fde"]),
        }
        write_json(args.metrics, metrics)
        save_arrays(
            args.labels, {"val_c_best": labels["val"], "val_clusters": clusters["val_labels"]}
        )
        mlflow.log_metrics(flat_metrics(metrics))
