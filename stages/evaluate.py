"""Stage ``evaluate@<fold>``: AMEND on the test split under four expert selections."""

import mlflow
import torch

from amend.config import flatten
from amend.data.batches import load_split
from amend.io import load_arrays, write_csv, write_json
from amend.metrics import min_ade_fde, routing_accuracy, tail_table
from amend.models.registry import load_backbone
from amend.moe.clustering import encode_split
from amend.moe.experts import load_experts
from amend.moe.ranking import best_expert, errors_by_cluster, expert_errors
from amend.moe.router import load_router, route_scores
from amend.moe.routing import cluster_route, random_route, routed_predict
from amend.report import flat_metrics
from amend.tracking import stage_run
from stages.common import parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "pretrained", "clusters", "experts", "router", "metrics", "matrix"
    )
    seed_everything(params.seed)
    n_clusters, size = params.cluster.n_clusters, params.train.eval_batch_size
    logged = {"seed": params.seed, **flatten(params, "cluster", "expert", "route")}
    with stage_run(tracking(params), "evaluate", args.fold, logged):
        test = load_split(args.data / "test.npz")
        backbone = load_backbone(args.pretrained)
        experts = load_experts(args.experts, n_clusters)
        clusters = load_arrays(args.clusters)
        router = load_router(args.router, backbone.encoder)
        latent = encode_split(backbone, test, size)  # the pretrained latent (paper eq. 3)
        selections = {
            "router": route_scores(router, test, size).argmax(1),
            "cluster": cluster_route(latent, clusters["latent_centroids"]),
            "random": random_route(len(test), n_clusters, params.seed),
        }
        metrics: dict = {"n_test": len(test)}
        for name, selected in selections.items():
            pred = routed_predict(experts, test, selected, size)  # only the selected expert runs
            metrics[f"amend_{name}"] = tail_table(*min_ade_fde(pred, test.future), test.difficulty)
        # Every expert on every test sample, for the oracle, Table III and Fig. 2 only.
        ade, fde = expert_errors(experts, test, size)  # (N, C) each
        oracle = best_expert(ade, fde)[:, None]
        best = ade.gather(1, oracle)[:, 0], fde.gather(1, oracle)[:, 0]
        metrics["amend_oracle"] = tail_table(*best, test.difficulty)
        metrics["amend"] = metrics[f"amend_{params.route.method}"]  # the headline row
        metrics["routing_accuracy"] = {
            name: {"ade": routing_accuracy(s, ade), "fde": routing_accuracy(s, fde)}
            for name, s in selections.items()
        }
        write_json(args.metrics, metrics)
        labels = torch.from_numpy(clusters["test_labels"])
        write_csv(args.matrix, errors_by_cluster(ade, fde, labels, n_clusters))
        mlflow.log_metrics(flat_metrics({k: v for k, v in metrics.items() if k != "n_test"}))
