"""FEND (CVPR 2023) re-implemented on ETH-UCY after its public code's design (DESIGN §7).

The offline pattern classes come from ``TrajectoryAutoencoder`` codes clustered at several
granularities; ``FEND`` is the EWTA backbone with a hyper LSTM decoder and, from epoch
``contrastive_from`` (backbones.fend), prototypical and instance contrastive terms on those classes.
"""

from __future__ import annotations

import torch
from pydantic import Field
from torch import nn
from torch.nn import functional as F
from torch.nn.utils.rnn import pack_padded_sequence

from amend.config.backbone import BackboneConfig
from amend.config.backbones import BackboneSettings
from amend.data import T_HIST, T_PRED
from amend.data.batches import Batch, batches
from amend.losses import (
    class_contrastive_loss,
    concentrations,
    ewta_loss,
    prototypical_loss,
)
from amend.models.contrastive import FEATURE_DIM
from amend.models.encoder import STATE_DIM
from amend.models.ewta import EWTA

CODE_DIM = 232  # per encoder; the code is [past, future] (464)
POSITION_SCALE = 3.0  # the position part of amend.data.folds.STATE_SCALE


class Settings(BackboneSettings):
    """backbones.fend."""

    contrastive_from: int = Field(16, ge=1)  # first epoch (from 1) with the contrastive terms
    momentum: float = Field(0.9, ge=0, le=1)  # of the momentum copy, updated once per epoch


def _mlp(d_in: int, d_out: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Linear(d_in, 1024), nn.ReLU(), nn.Linear(1024, 512), nn.ReLU(),
        nn.Linear(512, 1024), nn.ReLU(), nn.Linear(1024, d_out),
    )  # fmt: skip


class TrajectoryAutoencoder(nn.Module):
    """Past and future encoders (3-layer bidirectional LSTMs over normalised positions:
    relative to the current one, / 3 m, heading-rotated), each code the last layer's final
    backward state, L2-normalised; MLP decoders reconstruct both from [past, future]."""

    n_start = 1  # no hypotheses: only the stopping rule of amend.train.fit applies

    def __init__(self):
        super().__init__()
        self.past = nn.LSTM(2, CODE_DIM, num_layers=3, bidirectional=True, batch_first=True)
        self.future = nn.LSTM(2, CODE_DIM, num_layers=3, bidirectional=True, batch_first=True)
        self.decode_past = _mlp(2 * CODE_DIM, 2 * T_HIST)
        self.decode_future = _mlp(2 * CODE_DIM, 2 * T_PRED)

    @staticmethod
    def _targets(batch: Batch) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Past (B, T_HIST, 2) left-aligned from the first observed step, its valid mask,
        and the future (B, T_PRED, 2), in normalised units."""
        steps = torch.arange(T_HIST)
        index = (batch.first[:, None] + steps).clamp(max=T_HIST - 1)
        past = batch.x_hist[..., :2].gather(1, index[..., None].expand(-1, -1, 2))
        valid = steps[None] < (T_HIST - batch.first)[:, None]
        return past * valid[..., None], valid, batch.y / POSITION_SCALE

    def codes(self, batch: Batch) -> torch.Tensor:
        """(B, 464) [past code, future code]."""
        past, valid, future = self._targets(batch)
        packed = pack_padded_sequence(past, valid.sum(1), batch_first=True, enforce_sorted=False)
        _, (h_past, _) = self.past(packed)
        _, (h_future, _) = self.future(future)
        return torch.cat([F.normalize(h_past[-1], dim=-1), F.normalize(h_future[-1], dim=-1)], -1)

    def loss(self, batch: Batch, n: int) -> torch.Tensor:
        """Mean squared reconstruction error of the observed past and the future (B,)."""
        past, valid, future = self._targets(batch)
        code = self.codes(batch)
        past_error = (self.decode_past(code).view_as(past) - past).pow(2).sum(-1) * valid
        future_error = (self.decode_future(code).view_as(future) - future).pow(2).sum(-1)
        return (past_error.sum(1) + future_error.sum(1)) / (2 * (valid.sum(1) + T_PRED))


class HyperLSTMDecoder(nn.Module):
    """EWTA's decoder with FEND's hyper LSTM cell (hidden 128, initial cell state = h0):
    the input, recurrent and bias contributions to the gates are scaled element-wise by
    vectors generated from the 232-number feature (hyper state 64, then 128 → 512 each),
    with LayerNorm on each gate. Emits K velocity hypotheses per step, fed back."""

    hidden_dim = 128

    def __init__(self, latent_dim: int, n_hypotheses: int):
        super().__init__()
        self.k = n_hypotheses
        gates = 4 * self.hidden_dim
        self.action0 = nn.Linear(STATE_DIM, 2)
        self.init_hidden = nn.Linear(latent_dim, self.hidden_dim)
        self.input_gates = nn.Linear(latent_dim + 2 * n_hypotheses, gates, bias=False)
        self.hidden_gates = nn.Linear(self.hidden_dim, gates, bias=False)
        self.bias = nn.Parameter(torch.zeros(gates))
        self.hyper = nn.Linear(FEATURE_DIM, 64)
        self.scales = nn.ModuleList(
            nn.Sequential(nn.Linear(64, 128), nn.Linear(128, gates)) for _ in range(3)
        )
        for scale in self.scales:  # every scale starts at 1: a plain layer-norm LSTM
            nn.init.zeros_(scale[1].weight)
            nn.init.ones_(scale[1].bias)
        self.norm = nn.LayerNorm(self.hidden_dim, elementwise_affine=False)
        self.norm_weight = nn.Parameter(torch.ones(4, self.hidden_dim))
        self.norm_bias = nn.Parameter(torch.zeros(4, self.hidden_dim))
        self.velocity = nn.Linear(self.hidden_dim, 2 * n_hypotheses)

    def start(self, latent: torch.Tensor, current: torch.Tensor):
        """input0 = [x, a0 repeated K times] (B, 104) and h0 (B, 128), as EWTA's."""
        a0 = self.action0(current).repeat(1, self.k)
        return torch.cat([latent, a0], dim=-1), self.init_hidden(latent)

    def forward(self, latent: torch.Tensor, current: torch.Tensor) -> torch.Tensor:
        step_input, h = self.start(latent, current)
        hyper = self.hyper(torch.cat([step_input, h], dim=-1))
        scale_input, scale_hidden, scale_bias = (scale(hyper) for scale in self.scales)
        bias, c = scale_bias * self.bias, h
        velocities = []
        for _ in range(T_PRED):
            gates = (
                scale_input * self.input_gates(step_input)
                + scale_hidden * self.hidden_gates(h)
                + bias
            ).view(len(h), 4, self.hidden_dim)
            gates = self.norm(gates) * self.norm_weight + self.norm_bias
            i, f, g, o = gates.unbind(1)
            c = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
            h = torch.sigmoid(o) * torch.tanh(c)
            v = self.velocity(h)
            velocities.append(v)
            step_input = torch.cat([latent, v], dim=-1)
        v = torch.stack(velocities, dim=1).view(len(latent), T_PRED, self.k, 2)
        return v.transpose(1, 2)  # (B, K, T_pred, 2)


def contrastive_weight(epoch: int, start: int) -> float:
    """w of EWTA + w (prototypical + instance): 0 before epoch ``start``, 1 for its first
    four epochs, then 0.2."""
    if epoch < start:
        return 0.0
    return 1.0 if epoch < start + 4 else 0.2


def n_schedule(epoch: int, n_hypotheses: int) -> int:
    """FEND's EWTA n at an epoch (from 1): ⌊K / 2^⌊(epoch − 1) / 5⌋⌋, at least 1."""
    return max(n_hypotheses // 2 ** ((epoch - 1) // 5), 1)


class FEND(EWTA):
    """EWTA with the hyper decoder and a projection head (Linear 232 → 232,
    L2-normalised). Training batches carry the pattern classes in ``label`` (B, G), one
    column per granularity; ``start_epoch`` sets the epoch's weight and prototypes."""

    def __init__(self, cfg: BackboneConfig, settings: Settings):
        super().__init__(cfg, settings)
        self.decoder = HyperLSTMDecoder(self.encoder.latent_dim, cfg.n_hypotheses)
        self.projection = nn.Linear(FEATURE_DIM, FEATURE_DIM)
        self.term_weight = 0.0
        self.momentum: dict[str, torch.Tensor] | None = None  # not saved: training state
        self.prototypes: list[tuple[torch.Tensor, torch.Tensor]] = []  # (C, 232), φ (C,)

    def projected(self, batch: Batch) -> torch.Tensor:
        """(B, 232) L2-normalised projection of the feature."""
        return F.normalize(self.projection(self.feature(batch)), dim=-1)

    def start_epoch(self, epoch: int, train: Batch, batch_size: int) -> None:
        """From epoch ``contrastive_from``: move the momentum copy towards the weights (it
        starts as a copy) and compute the prototypes and φ of every granularity from its
        features of the whole training split."""
        self.term_weight = contrastive_weight(epoch, self.settings.contrastive_from)
        if self.term_weight == 0:
            return
        weights = {k: v.detach().clone() for k, v in self.state_dict().items()}
        if self.momentum is None:
            self.momentum = weights
        else:
            m = self.settings.momentum
            for key, value in self.momentum.items():
                if value.is_floating_point():
                    value.mul_(m).add_(weights[key], alpha=1 - m)
        self.load_state_dict(self.momentum)
        self.eval()
        train = train.to(next(self.parameters()).device)  # the loop's device
        with torch.no_grad():
            features = torch.cat([self.projected(b) for b in batches(train, batch_size)])
        self.load_state_dict(weights)
        self.prototypes = []
        for labels in train.label.T:
            n_classes = int(labels.max()) + 1
            sums = torch.zeros(n_classes, features.shape[1], device=features.device)
            sums = sums.index_add_(0, labels, features)
            prototypes = F.normalize(sums, dim=-1)
            self.prototypes.append((prototypes, concentrations(features, labels, prototypes)))

    def loss(self, batch: Batch, n: int) -> torch.Tensor:
        """Per sample: EWTA + w × the mean over granularities of prototypical + instance."""
        latent = self.encode(batch)
        loss = ewta_loss(self.decode(latent, batch), batch.y, n)
        if self.term_weight == 0:
            return loss
        features = F.normalize(self.projection(self.feature_of(latent, batch)), dim=-1)
        terms = [
            prototypical_loss(features, labels, prototypes, phi)
            + class_contrastive_loss(features, labels)
            for labels, (prototypes, phi) in zip(batch.label.T, self.prototypes, strict=True)
        ]
        return loss + self.term_weight * torch.stack(terms).mean(0)


MODEL = FEND
