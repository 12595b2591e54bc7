"""CFTP's contrastive baseline (DESIGN §7): EWTA plus a contrastive term on difficulty."""

from __future__ import annotations

import torch
from pydantic import Field
from torch import nn
from torch.nn import functional as F

from amend.config.backbone import BackboneConfig
from amend.config.backbones import BackboneSettings
from amend.data.batches import Batch
from amend.losses import difficulty_contrastive_loss, ewta_loss
from amend.models.ewta import EWTA

FEATURE_DIM = 232  # EWTA.feature: [input0 (104), h0 (128)]


class Settings(BackboneSettings):
    """backbones.contrastive."""

    weight: float = Field(100.0, ge=0)  # total loss = EWTA + weight × mean contrastive loss


class Contrastive(EWTA):
    """The EWTA backbone with a projection head (Linear 232 → 232, L2-normalised) whose
    features are pulled together for samples of similar Kalman difficulty in a batch.

    Prediction is the EWTA backbone's; the head only shapes training.
    """

    def __init__(self, cfg: BackboneConfig, settings: Settings):
        super().__init__(cfg, settings)
        self.projection = nn.Linear(FEATURE_DIM, FEATURE_DIM)

    def loss(self, batch: Batch, n: int) -> torch.Tensor:
        """Per sample: EWTA + weight × the sample's contrastive term as anchor (B,).

        Its batch mean is EWTA's mean + weight × the mean over anchors, an anchor without
        positives counting with 0.
        """
        latent = self.encode(batch)
        features = F.normalize(self.projection(self.feature_of(latent, batch)), dim=-1)
        contrastive = difficulty_contrastive_loss(features, batch.difficulty)
        return (
            ewta_loss(self.decode(latent, batch), batch.y, n) + self.settings.weight * contrastive
        )


MODEL = Contrastive
