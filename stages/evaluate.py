"""Stage ``evaluate@<fold>``: AMEND on the test (and validation) split, four selections."""

import mlflow
import torch

from amend.data.batches import load_split
from amend.io import load_arrays, save_errors, write_csv, write_json
from amend.metrics import tail_table
from amend.models.registry import load_backbone
from amend.moe.evaluation import evaluate_amend, selections
from amend.moe.experts import load_experts
from amend.moe.ranking import errors_by_cluster
from amend.moe.router import load_router
from amend.tracking import flat_metrics, stage_run
from amend.train import evaluate
from stages.common import parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "pretrained", "clusters", "experts", "router", "metrics",
        "val_metrics", "errors", "matrix",
    )  # fmt: skip
    seed_everything(params.seed)
    n_clusters, size = params.cluster.n_clusters, params.train.eval_batch_size
    with stage_run(tracking(), "evaluate", args.fold, params.flat()):
        backbone = load_backbone(args.pretrained)
        experts = load_experts(args.experts, n_clusters)
        clusters = load_arrays(args.clusters)
        router = load_router(args.router, backbone.encoder)
        for split, path in (("test", args.metrics), ("val", args.val_metrics)):
            data = load_split(args.data / f"{split}.npz")
            chosen = selections(
                backbone, router, clusters["latent_centroids"], data, params.seed, size
            )
            metrics, errors, ade, fde = evaluate_amend(experts, chosen, data, size)
            metrics = {f"n_{split}": len(data), **metrics}
            headline = f"amend_{params.route.method}"
            metrics["amend"], errors["amend"] = metrics[headline], errors[headline]
            if split == "val":  # the backbone beside it, for choosing α on validation
                metrics["ewta"] = tail_table(*evaluate(backbone, data, size), data.difficulty)
            else:  # paper Fig. 2 (every expert on every cluster split), per-sample errors
                labels = torch.from_numpy(clusters["test_labels"])
                write_csv(args.matrix, errors_by_cluster(ade, fde, labels, n_clusters))
                save_errors(args.errors, data.difficulty, errors)
            write_json(path, metrics)
            mlflow.log_metrics(flat_metrics(metrics, f"{split}."))
