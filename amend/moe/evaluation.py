"""AMEND on a split under every expert selection (DESIGN §5.6, §3)."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from amend.data.batches import Batch
from amend.io import Errors
from amend.metrics import min_ade_fde, routing_accuracy, tail_table
from amend.moe.clustering import encode_split
from amend.moe.ranking import best_expert, expert_errors
from amend.moe.router import route_scores
from amend.moe.routing import cluster_route, random_route, routed_predict

SELECTIONS = ("router", "cluster", "random")


def selections(
    backbone: nn.Module,
    router: nn.Module,
    centroids: np.ndarray,
    data: Batch,
    seed: int,
    batch_size: int,
) -> dict[str, torch.Tensor]:
    """(N,) expert per sample: router argmax, nearest latent centroid (eq. 3), random."""
    latent = encode_split(backbone, data, batch_size)  # the pretrained latent
    return {
        "router": route_scores(router, data, batch_size).argmax(1),
        "cluster": cluster_route(latent, centroids),
        "random": random_route(len(data), len(centroids), seed),
    }


def evaluate_amend(
    experts: list[nn.Module],
    selected: dict[str, torch.Tensor],
    data: Batch,
    batch_size: int,
) -> tuple[dict, Errors, torch.Tensor, torch.Tensor]:
    """Metric blocks ``amend_<selection>`` and ``amend_oracle`` with ``routing_accuracy``,
    the per-sample errors of each block, and every expert's (N, C) minADE and minFDE.

    For each selection only the selected expert runs on a sample; the errors of every
    expert are computed separately, for the oracle and the accuracies only.
    """
    errors: Errors = {
        f"amend_{name}": min_ade_fde(routed_predict(experts, data, chosen, batch_size), data.future)
        for name, chosen in selected.items()
    }
    ade, fde = expert_errors(experts, data, batch_size)  # (N, C) each
    oracle = best_expert(ade, fde)[:, None]
    errors["amend_oracle"] = ade.gather(1, oracle)[:, 0], fde.gather(1, oracle)[:, 0]
    metrics: dict = {name: tail_table(*e, data.difficulty) for name, e in errors.items()}
    metrics["routing_accuracy"] = {
        name: {"ade": routing_accuracy(chosen, ade), "fde": routing_accuracy(chosen, fde)}
        for name, chosen in selected.items()
    }
    return metrics, errors, ade, fde
