"""Specialised experts: paper eq. 1 weights and the experts' initialisation (DESIGN §5.3)."""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn

from amend.config import BackboneConfig
from amend.models.registry import build_backbone, load_backbone


def expert_weights(labels: torch.Tensor, expert: int, alpha: float) -> torch.Tensor:
    """(N,) loss weights of expert c (paper eq. 1): 1 + α on cluster c, 1 − α elsewhere.

    α = 0 trains every expert alike; α = 1 trains expert c on its cluster only.
    """
    return torch.where(labels == expert, 1.0 + alpha, 1.0 - alpha).float()


def new_expert(cfg: BackboneConfig, init: str, pretrained: dict[str, torch.Tensor]) -> nn.Module:
    """A backbone to train as an expert: from scratch (paper) or the pretrained weights."""
    model = build_backbone(cfg)
    if init == "pretrained":
        model.load_state_dict(pretrained)
    return model


def expert_path(directory: Path, expert: int) -> Path:
    return directory / f"expert{expert}.pt"


def load_experts(directory: Path, n_experts: int) -> list[nn.Module]:
    """The C trained experts of a fold, from the ``experts`` stage's checkpoints."""
    return [load_backbone(expert_path(directory, c)) for c in range(n_experts)]
