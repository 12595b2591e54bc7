"""Table IV a: difficulty-aware backbone training, per-sample loss weights from the Kalman
difficulty of the training sample (a quantity of the training split, never of val/test)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import nn

from amend.data.batches import Batch
from amend.models.registry import build_backbone
from amend.train import FitResult, fit, trajectory_validation

if TYPE_CHECKING:
    from amend.config.stage import StageParams


def difficulty_percentile(difficulty: torch.Tensor) -> torch.Tensor:
    """(N,) each sample's rank by difficulty scaled to [0, 1]: 0 the easiest, 1 the hardest
    (ties ranked in sample order, as ``amend.metrics.tail_indices``)."""
    n = len(difficulty)
    ranks = torch.empty(n, dtype=torch.float32)
    ranks[torch.sort(difficulty, stable=True).indices] = torch.arange(n, dtype=torch.float32)
    return ranks / max(n - 1, 1)


def difficulty_weights(difficulty: torch.Tensor, beta: float) -> torch.Tensor:
    """(N,) loss weights 1 + β × percentile: the hardest sample weighs 1 + β, the easiest 1."""
    return 1.0 + beta * difficulty_percentile(difficulty)


def train_weighted(
    train: Batch, val: Batch, params: StageParams, beta: float, **fit_options
) -> tuple[nn.Module, FitResult]:
    """The backbone of ``params`` trained as ``pretrain`` trains it, with the loss weights
    of ``beta``; the model holds the best validation epoch's weights."""
    torch.manual_seed(params.seed)  # the same initial weights for every β
    model = build_backbone(params.backbone, params.backbones[params.backbone.name])
    result = fit(
        model,
        train,
        params.train,
        validate=trajectory_validation(val, params.train.eval_batch_size),
        seed=params.seed,
        n_start=model.n_start,
        augment_deg=params.data.augment_rotation_deg,
        weights=difficulty_weights(train.difficulty, beta),
        **fit_options,
    )
    model.load_state_dict(result.state_dict)
    return model, result
