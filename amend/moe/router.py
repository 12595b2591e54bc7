"""The router (DESIGN §5.5): the backbone's encoder, then Linear -> 232 -> ReLU -> C."""

from __future__ import annotations

import copy
from pathlib import Path

import torch
import torch.nn.functional as F
from torch import nn

from amend.data.batches import Batch
from amend.io import load_checkpoint
from amend.train import Validate, infer

HIDDEN = 232  # the paper's router head width


class Router(nn.Module):
    """Scores C experts from a sample's history; trained with cross-entropy on c_best."""

    def __init__(self, encoder: nn.Module, n_experts: int):
        super().__init__()
        self.encoder = copy.deepcopy(encoder)  # initialised from the pretrained encoder
        self.head = nn.Sequential(
            nn.Linear(encoder.latent_dim, HIDDEN), nn.ReLU(), nn.Linear(HIDDEN, n_experts)
        )

    def forward(self, batch: Batch) -> torch.Tensor:
        return self.head(self.encoder(batch))  # (B, C) logits, softmax temperature 1

    def loss(self, batch: Batch, n: int) -> torch.Tensor:
        """Per-sample cross-entropy against batch.label (c_best); EWTA's n does not apply."""
        return F.cross_entropy(self(batch), batch.label, reduction="none")  # (B,)


def route_scores(router: nn.Module, data: Batch, batch_size: int) -> torch.Tensor:
    """(N, C) router logits of a whole split, eval mode."""
    return infer(router, router, data, batch_size)


def accuracy_validation(val: Batch, batch_size: int) -> Validate:
    """Accuracy against val.label (c_best); val_score = 1 − accuracy."""

    def validate(router: nn.Module) -> dict[str, float]:
        hits = route_scores(router, val, batch_size).argmax(1) == val.label
        accuracy = hits.float().mean().item()
        return {"val_accuracy": accuracy, "val_score": 1.0 - accuracy}

    return validate


def load_router(path: Path, encoder: nn.Module) -> Router:
    """A router rebuilt around a copy of ``encoder`` (its architecture) and its weights."""
    checkpoint = load_checkpoint(path)
    router = Router(encoder, checkpoint["config"]["n_experts"])
    router.load_state_dict(checkpoint["state_dict"])
    return router
