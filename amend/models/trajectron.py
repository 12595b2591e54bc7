"""Trajectron++'s CVAE (DESIGN §7), the Table I "Traj++" row, behind the backbone interface."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from pydantic import Field
from torch import nn
from torch.distributions import OneHotCategorical

from amend.config.backbone import BackboneConfig
from amend.config.backbones import BackboneSettings
from amend.data import DT_S, T_PRED
from amend.data.batches import Batch, to_world
from amend.losses import (
    categorical_kl,
    free_bits_kl,
    gaussian2d_log_prob,
    integrate_positions,
    mixture_log_prob,
    mutual_information,
    sigmoid_anneal,
    velocity_covariance,
)
from amend.models.encoder import STATE_DIM, Encoder


class Settings(BackboneSettings):
    """backbones.trajectron: Trajectron++'s own sizes and bounds."""

    n_values: int = Field(25, ge=1)  # one discrete latent variable with this many values
    future_dim: int = Field(32, ge=1)  # bidirectional LSTM over the future, per direction
    hidden_dim: int = Field(128, ge=1)  # decoder GRU
    log_likelihood_max: float = 6.0  # per step
    kl_min: float = Field(0.07, ge=0)  # free bits
    mlp_dropout: float = Field(0.1, ge=0, lt=1)  # keep 0.9


def _schedule(step: int) -> dict[str, float]:
    """Trajectron++'s annealers at an optimiser step: KL weight and z-logit clip.

    Its Gumbel-softmax temperature is annealed too but never read: training enumerates z.
    """
    return {
        "kl_weight": sigmoid_anneal(step, 0.0, 100.0, center=400, divisor=4),
        "logit_clip": sigmoid_anneal(step, 0.05, 5.0, center=300, divisor=5),
    }


def _centred(logits: torch.Tensor, clip: float | None) -> torch.Tensor:
    """Logits with mean zero, clipped to ±clip during training (Trajectron++)."""
    logits = logits - logits.mean(-1, keepdim=True)
    return logits if clip is None else logits.clamp(-clip, clip)


class Trajectron(nn.Module):
    """x (the shared encoder's 64 numbers) → p(z | x); with the future, q(z | x, y); a GRU
    decoder on [x, z] emits a bivariate Gaussian over the velocity at each step, fed its own
    sample back, integrated to positions. ``step`` counts optimiser steps for the annealers.
    """

    def __init__(self, cfg: BackboneConfig, settings: Settings):
        super().__init__()
        self.config, self.settings = cfg, settings
        n_values, future_dim, hidden_dim = (
            settings.n_values,
            settings.future_dim,
            settings.hidden_dim,
        )
        self.encoder = Encoder(cfg.dropout)
        self.n_samples = cfg.n_hypotheses  # trajectories per prediction
        self.n_start = 1  # no hypotheses: only the stopping rule of amend.train.fit applies
        x_dim = Encoder.latent_dim
        self.future_h0 = nn.Linear(STATE_DIM, future_dim)
        self.future_c0 = nn.Linear(STATE_DIM, future_dim)
        self.future = nn.LSTM(2, future_dim, batch_first=True, bidirectional=True)
        self.future_dropout = nn.Dropout(cfg.dropout)
        self.prior = nn.Sequential(
            nn.Linear(x_dim, 32),
            nn.ReLU(),
            nn.Dropout(settings.mlp_dropout),
            nn.Linear(32, n_values),
        )
        self.posterior = nn.Linear(x_dim + 4 * future_dim, n_values)
        self.action0 = nn.Linear(STATE_DIM, 2)
        self.init_hidden = nn.Linear(x_dim + n_values, hidden_dim)
        self.cell = nn.GRUCell(x_dim + n_values + 2, hidden_dim)
        self.gaussian = nn.Linear(hidden_dim, 5)  # velocity mean (2), log σ (2), ρ (1)
        self.register_buffer("step", torch.zeros((), dtype=torch.long))

    def encode(self, batch: Batch) -> torch.Tensor:
        return self.encoder(batch)  # (B, 64)

    def encode_future(self, batch: Batch) -> torch.Tensor:
        """[h, c] of both directions over the future positions (B, 128), for q(z | x, y)."""
        current = batch.x_hist[:, -1]
        zeros = current.new_zeros(
            len(current), self.settings.future_dim
        )  # the backward direction's start
        h0 = torch.stack([self.future_h0(current), zeros])
        c0 = torch.stack([self.future_c0(current), zeros])
        _, (h, c) = self.future(batch.y, (h0, c0))
        state = torch.cat([h[0], h[1], c[0], c[1]], dim=-1)
        return self.future_dropout(state)

    def decode(
        self, x: torch.Tensor, z: torch.Tensor, current: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Per-step velocity Gaussians of the rollout: mean, log σ (B, T_pred, 2), ρ (B, T_pred).

        The GRU's input is [x, z, action] and only the action changes from step to step, so
        ``_gru_gates`` computes the [x, z] part of every gate once per rollout.
        """
        zx = torch.cat([x, z], dim=-1)
        constant, from_action, from_hidden, hidden_bias_n = _gru_gates(self.cell, zx)
        h, action = self.init_hidden(zx), self.action0(current)
        means, log_sigmas, corrs = [], [], []
        for _ in range(T_PRED):
            # nn.GRUCell(cat([zx, action]), h), each gate (r, u, n) its own matrix product
            pairs = zip(constant, from_action, strict=True)
            r, u, n = (torch.addmm(c, action, w) for c, w in pairs)
            r = torch.sigmoid(r.addmm(h, from_hidden[0]))
            u = torch.sigmoid(u.addmm(h, from_hidden[1]))
            n = torch.tanh(n + r * torch.addmm(hidden_bias_n, h, from_hidden[2]))
            h = n + u * (h - n)  # (1 − u) n + u h
            out = self.gaussian(h)
            mean, log_sigma, corr = out[:, :2], out[:, 2:4], torch.tanh(out[:, 4])
            action = _sample(mean, log_sigma, corr)
            means.append(mean)
            log_sigmas.append(log_sigma)
            corrs.append(corr)
        return torch.stack(means, 1), torch.stack(log_sigmas, 1), torch.stack(corrs, 1)

    def trajectories(self, batch: Batch) -> torch.Tensor:
        """``n_samples`` draws, relative positions in the agent frame, m: (B, K, T_pred, 2).

        As Trajectron++'s best-of-N: z from p(z | x) per trajectory, then every step's
        velocity drawn from the rollout's Gaussians (a draw of its own, not the one fed
        back to the decoder), integrated from 0.
        """
        k = self.n_samples
        x = self.encode(batch).repeat_interleave(k, dim=0)
        z = OneHotCategorical(logits=_centred(self.prior(x), None)).sample()
        mean, log_sigma, corr = self.decode(x, z, batch.x_hist[:, -1].repeat_interleave(k, 0))
        velocity = _sample(mean, log_sigma, corr)
        return (torch.cumsum(velocity, dim=1) * DT_S).unflatten(0, (len(batch), k))

    def predict(self, batch: Batch) -> torch.Tensor:
        return to_world(self.trajectories(batch), batch.rot, batch.origin)  # (B, K, T_pred, 2)

    def loss(self, batch: Batch, n: int) -> torch.Tensor:
        """Per sample: −log p(y | x) + (KL weight × free-bits KL − I(x; z)) (B,).

        As Trajectron++'s training: the decoder rolls out every value of z, and each
        step's position likelihood is the mixture of the 25 rollouts weighted by
        q(z | x, y), clamped, summed over the steps. The KL bound and the mutual
        information are batch terms, added to every sample so the mean is the loss.
        Counts an optimiser step for the annealers when training. n (EWTA's) is unused.
        """
        schedule, n_values = _schedule(int(self.step)), self.settings.n_values
        if self.training:
            self.step += 1
        x = self.encode(batch)
        p_logits = _centred(self.prior(x), schedule["logit_clip"])
        q_logits = self.posterior(torch.cat([x, self.encode_future(batch)], dim=-1))
        q_logits = _centred(q_logits, schedule["logit_clip"])
        every_z = torch.eye(n_values, device=x.device).repeat(len(x), 1)  # (B × 25, 25)
        mean, log_sigma, corr = self.decode(
            x.repeat_interleave(n_values, 0),
            every_z,
            batch.x_hist[:, -1].repeat_interleave(n_values, 0),
        )
        position_mean, position_cov = integrate_positions(
            mean, velocity_covariance(log_sigma, corr), DT_S
        )
        per_z = gaussian2d_log_prob(
            position_mean, position_cov, batch.y.repeat_interleave(n_values, 0)
        ).unflatten(0, (-1, n_values))  # (B, 25, T_pred)
        log_likelihood = mixture_log_prob(per_z, q_logits.log_softmax(-1))  # (B, T_pred)
        log_likelihood = log_likelihood.clamp(max=self.settings.log_likelihood_max).sum(-1)  # (B,)
        kl = free_bits_kl(categorical_kl(q_logits, p_logits), self.settings.kl_min)
        batch_terms = schedule["kl_weight"] * kl - mutual_information(p_logits)
        return -log_likelihood + batch_terms


MODEL = Trajectron


def _gru_gates(cell: nn.GRUCell, constant_input: torch.Tensor) -> tuple:
    """``cell``'s weights for an input [constant_input, action (2)], per gate r, u, n:
    the constant input's part (N, H) with the biases that add to it, the action's weights
    (2, H), the hidden state's (H, H), and the hidden bias of n, which r multiplies.

    nn.GRUCell's arithmetic with a twelfth of its input products over a 12-step rollout and
    no concatenation or gate split per step; docs/speed.md has its samples/s.
    """
    size = cell.hidden_size
    r_u = slice(0, 2 * size)
    bias = torch.cat([cell.bias_ih[r_u] + cell.bias_hh[r_u], cell.bias_ih[2 * size :]])
    constant = F.linear(constant_input, cell.weight_ih[:, :-2], bias).split(size, dim=-1)
    from_action = cell.weight_ih[:, -2:].T.split(size, dim=-1)
    from_hidden = cell.weight_hh.T.split(size, dim=-1)
    return constant, from_action, from_hidden, cell.bias_hh[2 * size :]


def _sample(mean: torch.Tensor, log_sigma: torch.Tensor, corr: torch.Tensor) -> torch.Tensor:
    """A reparameterised draw of the bivariate Gaussians: mean (..., 2) + L ε."""
    sx, sy = log_sigma.exp().unbind(-1)
    e1, e2 = torch.randn_like(mean).unbind(-1)
    rest = (1 - corr * corr).clamp(min=1e-5).sqrt()
    return mean + torch.stack([sx * e1, sy * (corr * e1 + rest * e2)], dim=-1)
