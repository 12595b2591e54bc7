"""Trajectron++'s history and edge encoders (DESIGN §4), shared by every backbone."""

from __future__ import annotations

import torch
from torch import nn

from amend.data.batches import Batch

STATE_DIM = 6  # (x, y, vx, vy, ax, ay)


class MaskedLSTM(nn.Module):
    """An LSTM over (B, T, D) that starts at each sample's first valid step.

    Each sequence is rotated so that its valid steps come first, run through one fused
    ``nn.LSTM`` call, and read at its last valid step: the same as running the LSTM on
    the valid suffix only (Trajectron++ packs the sequences instead), without a Python
    loop over the steps.
    """

    def __init__(self, d_in: int, d_hidden: int):
        super().__init__()
        self.lstm = nn.LSTM(d_in, d_hidden, batch_first=True)

    def forward(self, x: torch.Tensor, first: torch.Tensor) -> torch.Tensor:
        steps = x.shape[1]
        rotated = (torch.arange(steps, device=x.device) + first[:, None]) % steps
        out, _ = self.lstm(x.gather(1, rotated[..., None].expand(-1, -1, x.shape[2])))
        last = (steps - 1 - first)[:, None, None].expand(-1, 1, out.shape[2])
        return out.gather(1, last)[:, 0]  # (B, H) at the last observed step t


class Encoder(nn.Module):
    """x = [edge influence (32), history (32)]: the 64-number latent of DESIGN §4."""

    latent_dim = 64

    def __init__(self, dropout: float):
        super().__init__()
        self.history = MaskedLSTM(STATE_DIM, 32)
        self.edge = MaskedLSTM(2 * STATE_DIM, 32)
        self.dropout = nn.Dropout(dropout)

    def forward(self, batch: Batch) -> torch.Tensor:
        history = self.dropout(self.history(batch.x_hist, batch.first))  # (B, 32)
        joint = torch.cat([batch.x_nbr, batch.x_hist], dim=-1)  # (B, T_obs, 12)
        edge = self.dropout(self.edge(joint, batch.first))  # (B, 32)
        # One edge type: attention over edge types is the identity; the edge weight is
        # min(1, sum of 0/1 neighbour weights), then dropout again as Trajectron++.
        influence = self.dropout(edge * batch.has_nbr[:, None])
        return torch.cat([influence, history], dim=-1)  # (B, 64)
