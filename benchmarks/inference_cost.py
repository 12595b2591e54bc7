"""Test-set samples/s of AMEND inference against the backbone and the all-experts ensemble.

    python benchmarks/inference_cost.py --data data/folds/univ [--experts 3 10]
                                        [--out metrics/inference_cost.json]

Needs ``dvc repro fold-split@<fold>`` first. Weights are freshly initialised: the cost of
a forward pass does not depend on them. AMEND = router + the selected expert per sample
(samples grouped by expert); the ensemble runs all C experts on every sample, and Table
IV's ensemble then reduces their C × 20 hypotheses to 20 (K-means on the endpoints).
``--out`` writes Table IV's samples/s at the first C: the weighted and distilled
backbones are EWTA networks (its figure), the soft-target router routes as AMEND does, and
the seed ensemble is C EWTA networks reduced as the experts' are (give C = its members).
"""

from __future__ import annotations

from amend.kernels import setting  # first: pins torch's CPU kernels (amend/kernels.py)

# isort: split
import argparse
import time
from collections.abc import Callable
from pathlib import Path

import torch

from amend.beyond.ensemble import ensemble_predict
from amend.config.backbone import BackboneConfig
from amend.config.beyond import EnsembleConfig
from amend.data.batches import load_split
from amend.io import write_json
from amend.models.registry import build_backbone
from amend.moe.router import Router, route_scores
from amend.moe.routing import routed_predict
from amend.train import predict

BATCH = 4096  # train.eval_batch_size


def samples_per_second(run: Callable[[], object], n_samples: int) -> float:
    run()  # warm-up
    start = time.perf_counter()
    run()
    return n_samples / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, default=Path("data/folds/univ"))
    parser.add_argument("--experts", type=int, nargs="+", default=[3, 10])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", type=Path, help="Table IV's samples/s as JSON")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    test = load_split(args.data / "test.npz")
    backbone = build_backbone(BackboneConfig())
    print(
        f"data: {args.data} test, {len(test)} samples, {args.threads} threads, B={BATCH}, "
        f"{setting()} kernels"
    )
    print("model | samples/s")
    plain = samples_per_second(lambda: predict(backbone, test, BATCH), len(test))
    print(f"Traj++ EWTA backbone | {plain:.0f}")
    costs = {}
    for n_experts in args.experts:
        experts = [build_backbone(BackboneConfig()) for _ in range(n_experts)]
        router = Router(backbone.encoder, n_experts)

        def amend(experts=experts, router=router) -> torch.Tensor:
            selected = route_scores(router, test, BATCH).argmax(1)
            return routed_predict(experts, test, selected, BATCH)

        def ensemble(experts=experts) -> list[torch.Tensor]:
            return [predict(expert, test, BATCH) for expert in experts]

        def reduced(experts=experts) -> torch.Tensor:
            return ensemble_predict(experts, test, BATCH, 20, EnsembleConfig().iterations)

        figures = {
            f"AMEND, C={n_experts} (router + selected expert)": samples_per_second(
                amend, len(test)
            ),
            f"all C={n_experts} experts (ensemble)": samples_per_second(ensemble, len(test)),
            f"all C={n_experts} experts, reduced to 20": samples_per_second(reduced, len(test)),
        }
        for name, value in figures.items():
            print(f"{name} | {value:.0f}")
        if not costs:
            amend_speed, _, reduced_speed = figures.values()
            students = ("distilled_ensemble", "distilled_seed_ensemble", "distilled_weighted")
            costs = {"ewta": plain, "weighted": plain} | dict.fromkeys(students, plain)
            costs |= {"amend": amend_speed, "soft_router": amend_speed, "ensemble": reduced_speed}
            costs["seed_ensemble"] = reduced_speed  # C EWTA networks, reduced alike
    if args.out is not None:
        write_json(args.out, {"data": str(args.data), "threads": args.threads, **costs})


if __name__ == "__main__":
    main()
