"""Test-set samples/s of AMEND inference against the backbone and the all-experts ensemble.

    python benchmarks/inference_cost.py --data data/folds/univ [--experts 3 10]

Needs ``dvc repro fold-split@<fold>`` first. Weights are freshly initialised: the cost of
a forward pass does not depend on them. AMEND = router + the selected expert per sample
(samples grouped by expert); the ensemble runs all C experts on every sample.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

import torch

from amend.config import BackboneConfig
from amend.data.batches import load_split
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
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    test = load_split(args.data / "test.npz")
    backbone = build_backbone(BackboneConfig())
    print(f"data: {args.data} test, {len(test)} samples, {args.threads} threads, B={BATCH}")
    print("model | samples/s")
    plain = samples_per_second(lambda: predict(backbone, test, BATCH), len(test))
    print(f"Traj++ EWTA backbone | {plain:.0f}")
    for n_experts in args.experts:
        experts = [build_backbone(BackboneConfig()) for _ in range(n_experts)]
        router = Router(backbone.encoder, n_experts)

        def amend(experts=experts, router=router) -> torch.Tensor:
            selected = route_scores(router, test, BATCH).argmax(1)
            return routed_predict(experts, test, selected, BATCH)

        def ensemble(experts=experts) -> list[torch.Tensor]:
            return [predict(expert, test, BATCH) for expert in experts]

        print(
            f"AMEND, C={n_experts} (router + selected expert) | "
            f"{samples_per_second(amend, len(test)):.0f}"
        )
        print(
            f"all C={n_experts} experts (ensemble) | {samples_per_second(ensemble, len(test)):.0f}"
        )


if __name__ == "__main__":
    main()
