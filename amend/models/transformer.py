"""A Transformer backbone (another family than the recurrent Trajectron++ ones), to test
the paper's claim that AMEND is model-agnostic: self-attention over the observed steps,
each step's token the agent's state and its neighbours' summed state, then one MLP that
emits K velocity sequences at once, trained with EWTA's loss and schedule."""

from __future__ import annotations

import torch
from pydantic import Field
from torch import nn

from amend.config.backbone import BackboneConfig
from amend.config.backbones import BackboneSettings
from amend.data import DT_S, T_HIST, T_PRED
from amend.data.batches import Batch, to_world
from amend.losses import ewta_loss
from amend.models.encoder import STATE_DIM


class Settings(BackboneSettings):
    """backbones.transformer."""

    latent_dim: int = Field(64, ge=1)  # the token width, and the latent AMEND clusters
    heads: int = Field(4, ge=1)
    layers: int = Field(2, ge=1)
    feedforward: int = Field(128, ge=1)
    decoder_hidden: int = Field(256, ge=1)


class TransformerEncoder(nn.Module):
    """(B, latent_dim): the current step's output of self-attention over the observed steps
    (steps before a sample's first observation masked), tokens Linear([agent, neighbours])
    plus a learned embedding of the step."""

    def __init__(self, settings: Settings, dropout: float):
        super().__init__()
        self.latent_dim = settings.latent_dim
        self.token = nn.Linear(2 * STATE_DIM, settings.latent_dim)
        self.step = nn.Parameter(torch.zeros(T_HIST, settings.latent_dim))
        layer = nn.TransformerEncoderLayer(
            settings.latent_dim, settings.heads, settings.feedforward, dropout, batch_first=True
        )
        self.attention = nn.TransformerEncoder(layer, settings.layers, enable_nested_tensor=False)

    def forward(self, batch: Batch) -> torch.Tensor:
        tokens = self.token(torch.cat([batch.x_hist, batch.x_nbr], dim=-1)) + self.step
        unseen = torch.arange(T_HIST, device=tokens.device) < batch.first[:, None]  # (B, T)
        return self.attention(tokens, src_key_padding_mask=unseen)[:, -1]  # (B, latent_dim)


class Transformer(nn.Module):
    """The backbone interface: encode, predict (world frame), per-sample EWTA loss."""

    def __init__(self, cfg: BackboneConfig, settings: Settings):
        super().__init__()
        self.config, self.settings = cfg, settings
        self.k = cfg.n_hypotheses
        self.n_start = cfg.n_hypotheses  # EWTA's n starts at K (amend.train.fit)
        self.encoder = TransformerEncoder(settings, cfg.dropout)
        self.decoder = nn.Sequential(
            nn.Linear(settings.latent_dim + STATE_DIM, settings.decoder_hidden),
            nn.ReLU(),
            nn.Linear(settings.decoder_hidden, self.k * T_PRED * 2),
        )

    def encode(self, batch: Batch) -> torch.Tensor:
        return self.encoder(batch)  # (B, latent_dim)

    def trajectories(self, batch: Batch) -> torch.Tensor:
        """Positions relative to the current one, agent frame, metres: (B, K, T_pred, 2)."""
        head = torch.cat([self.encode(batch), batch.x_hist[:, -1]], dim=-1)
        velocity = self.decoder(head).view(len(batch), self.k, T_PRED, 2)  # m/s
        return torch.cumsum(velocity, dim=2) * DT_S

    def predict(self, batch: Batch) -> torch.Tensor:
        return to_world(self.trajectories(batch), batch.rot, batch.origin)  # (B, K, T_pred, 2)

    def loss(self, batch: Batch, n: int) -> torch.Tensor:
        return ewta_loss(self.trajectories(batch), batch.y, n)  # (B,)


MODEL = Transformer
