"""Trajectron++ EWTA (CFTP's multi-hypothesis backbone, DESIGN §4)."""

from __future__ import annotations

import torch
from torch import nn

from amend.config.backbone import BackboneConfig
from amend.config.backbones import BackboneSettings
from amend.data import DT_S, T_PRED
from amend.data.batches import Batch, to_world
from amend.losses import ewta_loss
from amend.models.encoder import STATE_DIM, Encoder


class EWTADecoder(nn.Module):
    """GRU decoder emitting K velocity hypotheses per step, fed back as its next input."""

    hidden_dim = 128

    def __init__(self, latent_dim: int, n_hypotheses: int):
        super().__init__()
        self.k = n_hypotheses
        self.action0 = nn.Linear(STATE_DIM, 2)
        self.init_hidden = nn.Linear(latent_dim, self.hidden_dim)
        self.cell = nn.GRUCell(latent_dim + 2 * n_hypotheses, self.hidden_dim)
        self.velocity = nn.Linear(self.hidden_dim, 2 * n_hypotheses)

    def start(self, latent: torch.Tensor, current: torch.Tensor):
        """input0 = [x, a0 repeated K times] (B, 104) and h0 (B, 128)."""
        a0 = self.action0(current).repeat(1, self.k)  # (B, 2K)
        return torch.cat([latent, a0], dim=-1), self.init_hidden(latent)

    def forward(self, latent: torch.Tensor, current: torch.Tensor) -> torch.Tensor:
        step_input, h = self.start(latent, current)
        velocities = []
        for _ in range(T_PRED):
            h = self.cell(step_input, h)
            v = self.velocity(h)  # (B, 2K) m/s, agent frame
            velocities.append(v)
            step_input = torch.cat([latent, v], dim=-1)
        v = torch.stack(velocities, dim=1).view(len(latent), T_PRED, self.k, 2)
        return v.transpose(1, 2)  # (B, K, T_pred, 2)


class Settings(BackboneSettings):
    """backbones.ewta: the shared sizes (section backbone) are all it has."""


class EWTA(nn.Module):
    """The backbone interface: encode, feature, predict (world frame), per-sample loss."""

    def __init__(self, cfg: BackboneConfig, settings: BackboneSettings):
        super().__init__()
        self.config, self.settings = cfg, settings
        self.encoder = Encoder(cfg.dropout)
        self.decoder = EWTADecoder(Encoder.latent_dim, cfg.n_hypotheses)
        self.n_start = cfg.n_hypotheses  # EWTA's n starts at K (amend.train.fit)

    def encode(self, batch: Batch) -> torch.Tensor:
        return self.encoder(batch)  # (B, 64)

    def feature(self, batch: Batch) -> torch.Tensor:
        """[input0, h0], the 232 numbers CFTP's contrastive head and FEND use."""
        return self.feature_of(self.encode(batch), batch)

    def feature_of(self, latent: torch.Tensor, batch: Batch) -> torch.Tensor:
        return torch.cat(self.decoder.start(latent, batch.x_hist[:, -1]), dim=-1)

    def trajectories(self, batch: Batch) -> torch.Tensor:
        """Positions relative to the current one, agent frame, metres: (B, K, T_pred, 2)."""
        return self.decode(self.encode(batch), batch)

    def decode(self, latent: torch.Tensor, batch: Batch) -> torch.Tensor:
        """``trajectories`` from an encoded latent (B, 64)."""
        velocity = self.decoder(latent, batch.x_hist[:, -1])
        return torch.cumsum(velocity, dim=2) * DT_S  # single integrator from 0

    def predict(self, batch: Batch) -> torch.Tensor:
        return to_world(self.trajectories(batch), batch.rot, batch.origin)  # (B, K, T_pred, 2)

    def loss(self, batch: Batch, n: int) -> torch.Tensor:
        return ewta_loss(self.trajectories(batch), batch.y, n)  # (B,)


MODEL = EWTA  # what amend.models.registry builds for backbone.name ewta
