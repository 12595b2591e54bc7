"""Specialised experts: paper eq. 1 weights and the experts' initialisation (DESIGN §5.3)."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import torch
from torch import nn

from amend.data.batches import Batch
from amend.models.registry import build_backbone, load_backbone
from amend.train import FitResult, fit, trajectory_validation

if TYPE_CHECKING:
    from amend.config.stage import StageParams


def expert_weights(labels: torch.Tensor, expert: int, alpha: float) -> torch.Tensor:
    """(N,) loss weights of expert c (paper eq. 1): 1 + α on cluster c, 1 − α elsewhere.

    α = 0 trains every expert alike; α = 1 trains expert c on its cluster only.
    """
    return torch.where(labels == expert, 1.0 + alpha, 1.0 - alpha).float()


def new_expert(params: StageParams, pretrained: dict[str, torch.Tensor]) -> nn.Module:
    """The backbone of ``params`` to train as an expert: from scratch (paper, expert.init
    scratch) or from the pretrained weights."""
    model = build_backbone(params.backbone, params.backbones[params.backbone.name])
    if params.expert.init == "pretrained":
        model.load_state_dict(pretrained)
    return model


def train_expert(
    expert: int,
    train: Batch,
    val: Batch,
    labels: dict[str, torch.Tensor],
    pretrained: dict[str, torch.Tensor],
    params: StageParams,
    checkpoints: Path | None = None,
) -> FitResult:
    """Train expert c with eq. 1 weights, selected on eq. 1-weighted validation, on one thread.

    labels: the cluster of every ``train`` and ``val`` sample. The result depends on nothing
    but these arguments, whether it runs here or in a worker of ``train_experts``.
    checkpoints: ``fit``'s directory of resumable training states.
    """
    torch.set_num_threads(1)
    weights = {s: expert_weights(labels[s], expert, params.expert.alpha) for s in labels}
    torch.manual_seed(params.seed)  # every expert starts as the backbone did
    model = new_expert(params, pretrained)
    return fit(
        model,
        train,
        params.train,
        validate=trajectory_validation(val, params.train.eval_batch_size, weights["val"]),
        seed=params.seed,
        n_start=model.n_start,
        augment_deg=params.data.augment_rotation_deg,
        weights=weights["train"],
        checkpoints=checkpoints,
    )


def train_experts(
    train: Batch,
    val: Batch,
    labels: dict[str, torch.Tensor],
    pretrained: dict[str, torch.Tensor],
    params: StageParams,
    processes: int,
    checkpoints: Path | None = None,
) -> list[FitResult]:
    """The C experts of a fold, trained side by side in ``processes`` single-thread workers.

    On 2 cores two single-thread trainings run at 1.7-2x the samples/s of one two-thread
    training (``benchmarks/train_speed.py --parallel``), so the experts train in parallel.
    """
    job = partial(
        train_expert,
        train=train,
        val=val,
        labels=labels,
        pretrained=pretrained,
        params=params,
        checkpoints=checkpoints,
    )
    context = multiprocessing.get_context("spawn")  # no forked copy of the parent's threads
    with ProcessPoolExecutor(processes, mp_context=context) as pool:
        return list(pool.map(job, range(params.cluster.n_clusters)))


def expert_path(directory: Path, expert: int) -> Path:
    return directory / f"expert{expert}.pt"


def load_experts(directory: Path, n_experts: int) -> list[nn.Module]:
    """The C trained experts of a fold, from the ``experts`` stage's checkpoints."""
    return [load_backbone(expert_path(directory, c)) for c in range(n_experts)]
