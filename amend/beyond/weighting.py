"""Table IV a: difficulty-aware backbone training, per-sample loss weights from the Kalman
difficulty of the training sample (a quantity of the training split, never of val/test),
or from the model's own current error (the focal form)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import nn

from amend.data.batches import Batch
from amend.models.ewta import EWTA
from amend.models.registry import backbone_settings, build_backbone
from amend.train import FitResult, fit, trajectory_validation

if TYPE_CHECKING:
    from amend.config.backbone import BackboneConfig
    from amend.config.backbones import BackboneSettings
    from amend.config.beyond import WeightedConfig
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


def top_weights(difficulty: torch.Tensor, percent: float, boost: float) -> torch.Tensor:
    """(N,) loss weights 1 + ``boost`` on the hardest ``percent`` % of samples, counted and
    ranked as ``amend.metrics.tail_indices`` does (at least one), 1 elsewhere."""
    n = len(difficulty)
    hardest = max(int(n * percent / 100), 1)
    weights = torch.ones(n)
    weights[torch.sort(difficulty, stable=True).indices[n - hardest :]] += boost
    return weights


class Focal(EWTA):
    """EWTA whose per-sample loss is scaled by (loss / the batch's mean loss)^γ, the factor
    detached: the samples the model now gets most wrong weigh most (γ = 0 is EWTA). Its
    weights are an EWTA's: the checkpoint loads as the backbone."""

    def __init__(self, cfg: BackboneConfig, settings: BackboneSettings, gamma: float):
        super().__init__(cfg, settings)
        self.gamma = gamma

    def loss(self, batch: Batch, n: int) -> torch.Tensor:
        loss = super().loss(batch, n)  # (B,)
        return loss * (loss / loss.mean()).detach() ** self.gamma


def weighted_model(
    params: StageParams, cfg: WeightedConfig, value: float, train: Batch
) -> tuple[nn.Module, torch.Tensor | None]:
    """(model, per-sample training weights or None) of form ``cfg.form`` at grid ``value``."""
    if cfg.form == "focal":
        settings = backbone_settings("ewta", params.backbones["ewta"])
        return Focal(params.backbone, settings, value), None
    model = build_backbone(params.backbone, params.backbones[params.backbone.name])
    return model, loss_weights(train.difficulty, cfg, value)


def loss_weights(difficulty: torch.Tensor, cfg: WeightedConfig, value: float) -> torch.Tensor:
    """(N,) per-sample loss weights of form ``cfg.form`` (percentile or top) at ``value``."""
    if cfg.form == "top":
        return top_weights(difficulty, value, cfg.boost)
    return difficulty_weights(difficulty, value)


def fit_backbone(
    model: nn.Module,
    train: Batch,
    val: Batch,
    params: StageParams,
    seed: int,
    weights: torch.Tensor | None = None,
    **fit_options,
) -> FitResult:
    """``model`` trained from ``seed`` as ``pretrain`` trains the backbone (with per-sample
    loss ``weights`` if given); the model holds the best validation epoch's weights."""
    result = fit(
        model,
        train,
        params.train,
        validate=trajectory_validation(val, params.train.eval_batch_size),
        seed=seed,
        n_start=model.n_start,
        augment_deg=params.data.augment_rotation_deg,
        weights=weights,
        **fit_options,
    )
    model.load_state_dict(result.state_dict)
    return result


def train_weighted(
    train: Batch, val: Batch, params: StageParams, value: float, **fit_options
) -> tuple[nn.Module, FitResult]:
    """The backbone of ``params`` in the weighted form of ``beyond.weighted`` at grid
    ``value``, trained by ``fit_backbone`` from the run's seed."""
    torch.manual_seed(params.seed)  # the same initial weights for every value
    model, weights = weighted_model(params, params.beyond.weighted, value, train)
    return model, fit_backbone(model, train, val, params, params.seed, weights, **fit_options)
