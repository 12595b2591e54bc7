"""CFTP's contrastive baseline (DESIGN §7): EWTA plus a contrastive term on difficulty."""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from amend.config import BackboneConfig
from amend.data.batches import Batch
from amend.losses import difficulty_contrastive_loss, ewta_loss
from amend.models.ewta import EWTA

FEATURE_DIM = 232  # EWTA.feature: [input0 (104), h0 (128)]
WEIGHT = 100.0  # total loss = EWTA + WEIGHT × mean contrastive loss


class Contrastive(EWTA):
    """The EWTA backbone with a projection head (Linear 232 → 232, L2-normalised) whose
    features are pulled together for samples of similar Kalman difficulty in a batch.

    Prediction is the EWTA backbone's; the head only shapes training.
    """

    def __init__(self, cfg: BackboneConfig):
        super().__init__(cfg)
        self.projection = nn.Linear(FEATURE_DIM, FEATURE_DIM)

    def loss(self, batch: Batch, n: int) -> torch.Tensor:
        """Per sample: EWTA + WEIGHT × the sample's contrastive term as anchor (B,).

        Its batch mean is EWTA's mean + WEIGHT × the mean over anchors, an anchor without
        positives counting with 0.
        """
        latent = self.encode(batch)
        features = F.normalize(self.projection(self.feature_of(latent, batch)), dim=-1)
        contrastive = difficulty_contrastive_loss(features, batch.difficulty)
        return ewta_loss(self.decode(latent, batch), batch.y, n) + WEIGHT * contrastive
