"""Stage ``soft-router@<fold>``: Table IV d, the router on soft targets from the experts'
errors, τ chosen on validation, then AMEND routed by it on the test split."""

import mlflow
import pandas as pd
import torch

from amend.beyond.routing import routed, train_soft_router
from amend.beyond.select import best, tail_score
from amend.data.batches import load_split
from amend.io import load_arrays, save_checkpoint, save_errors, write_csv, write_json
from amend.metrics import tail_table
from amend.models.registry import load_backbone
from amend.moe.experts import load_experts
from amend.moe.ranking import expert_errors
from amend.moe.router import route_scores
from amend.tracking import epoch_logger, flat_metrics, stage_run
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "pretrained", "experts", "ranking", "out", "metrics", "errors",
        "choice", "plots",
    )  # fmt: skip
    seed_everything(params.seed)
    train, val, test = (load_split(args.data / f"{s}.npz") for s in ("train", "val", "test"))
    ranking = {key: torch.from_numpy(value) for key, value in load_arrays(args.ranking).items()}
    encoder = load_backbone(args.pretrained).encoder
    context, size, logged = tracking(), params.train.eval_batch_size, params.flat()
    routers, scores = {}, {}
    for tau in params.beyond.soft_router.temperatures_m:
        with stage_run(context, "soft-router", args.fold, logged | {"tau_m": tau}, f"tau{tau}"):
            curve: list[dict[str, float]] = []
            router, result = train_soft_router(
                encoder, train, val, ranking, params, tau,
                on_epoch=epoch_logger(curve), checkpoints=CHECKPOINTS,
            )  # fmt: skip
            write_csv(args.plots / f"tau{tau}.csv", pd.DataFrame(curve))
            chosen = route_scores(router, val, size).argmax(1)
            errors = (routed(ranking[f"val_{m}"], chosen) for m in ("ade", "fde"))
            routers[tau], scores[tau] = router, tail_score(*errors, val.difficulty)
            mlflow.log_metrics({"best_epoch": result.best_epoch, "val_top5_score": scores[tau]})
    tau = best(scores)
    with stage_run(context, "soft-router", args.fold, logged | {"chosen_tau_m": tau}):
        router = routers[tau]
        save_checkpoint(args.out, router.state_dict(), {"n_experts": params.cluster.n_clusters})
        ade, fde = expert_errors(load_experts(args.experts, params.cluster.n_clusters), test, size)
        chosen = route_scores(router, test, size).argmax(1)  # the test split, once
        errors = routed(ade, chosen), routed(fde, chosen)
        metrics = {"n_test": len(test), "soft_router": tail_table(*errors, test.difficulty)}
        save_errors(args.errors, test.difficulty, {"soft_router": errors})
        write_json(args.metrics, metrics)
        write_json(
            args.choice,
            {"chosen_tau_m": tau, "val_top5_score": {str(t): s for t, s in scores.items()}},
        )
        mlflow.log_metrics({"chosen_tau_m": tau, **flat_metrics(metrics)})
