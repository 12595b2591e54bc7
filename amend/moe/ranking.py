"""Expert errors and the per-sample best expert (DESIGN §5.4)."""

from __future__ import annotations

import pandas as pd
import torch
from torch import nn

from amend.data.batches import Batch
from amend.train import evaluate


def expert_errors(
    experts: list[nn.Module], data: Batch, batch_size: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """(N, C) minADE and (N, C) minFDE of every expert on every sample, metres."""
    errors = [evaluate(expert, data, batch_size) for expert in experts]
    ade, fde = zip(*errors, strict=True)
    return torch.stack(ade, 1), torch.stack(fde, 1)


def ranks(errors: torch.Tensor) -> torch.Tensor:
    """(N, C) rank of each expert per sample, 1 = lowest error (ties: lower index first)."""
    order = torch.argsort(errors, dim=1, stable=True)
    return torch.argsort(order, dim=1, stable=True) + 1


def best_expert(ade: torch.Tensor, fde: torch.Tensor) -> torch.Tensor:
    """(N,) c_best = argmin(R_FDE + R_ADE); ties broken by FDE, then by lower index."""
    rank_sum = ranks(ade) + ranks(fde)  # (N, C)
    tied = rank_sum == rank_sum.min(1, keepdim=True).values
    return torch.where(tied, fde, torch.inf).argmin(1)  # argmin takes the first minimum


def errors_by_cluster(
    ade: torch.Tensor, fde: torch.Tensor, labels: torch.Tensor, n_clusters: int
) -> pd.DataFrame:
    """Mean minADE/minFDE of each expert (N, C) on each cluster's samples (paper Fig. 2)."""
    records = []
    for expert in range(ade.shape[1]):
        for cluster in range(n_clusters):
            mine = labels == cluster
            records.append(
                {
                    "expert": expert,
                    "cluster": cluster,
                    "n": int(mine.sum()),
                    "ade": ade[mine, expert].mean().item(),
                    "fde": fde[mine, expert].mean().item(),
                }
            )
    return pd.DataFrame.from_records(records)
