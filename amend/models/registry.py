"""``backbone.name`` -> backbone class; AMEND only sees the Backbone interface."""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import torch
from torch import nn

from amend.config import BackboneConfig
from amend.data.batches import Batch
from amend.io import load_checkpoint
from amend.models.contrastive import Contrastive
from amend.models.ewta import EWTA
from amend.models.fend import FEND
from amend.models.trajectron import TrajectronCVAE


class Backbone(Protocol):
    encoder: nn.Module

    def encode(self, batch: Batch) -> torch.Tensor: ...  # (B, 64) latent
    def feature(self, batch: Batch) -> torch.Tensor: ...  # (B, 232)
    def predict(self, batch: Batch) -> torch.Tensor: ...  # (B, K, T_pred, 2) world, m
    def loss(self, batch: Batch, n: int) -> torch.Tensor: ...  # (B,) per-sample loss


BACKBONES: dict[str, type[nn.Module]] = {
    "ewta": EWTA,
    "trajectron_cvae": TrajectronCVAE,
    "contrastive": Contrastive,
    "fend": FEND,
}


def build_backbone(cfg: BackboneConfig) -> nn.Module:
    return BACKBONES[cfg.name](cfg)


def load_backbone(path: Path) -> nn.Module:
    """A backbone rebuilt from its checkpoint's config and weights."""
    checkpoint = load_checkpoint(path)
    model = build_backbone(BackboneConfig(**checkpoint["config"]))
    model.load_state_dict(checkpoint["state_dict"])
    return model
