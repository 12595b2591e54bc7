"""Which expert predicts a sample (DESIGN §5.6), and prediction by the selected expert only."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from amend.data.batches import Batch
from amend.moe.clustering import nearest
from amend.train import predict


def cluster_route(latent: torch.Tensor, centroids: np.ndarray) -> torch.Tensor:
    """(N,) paper eq. 3: softmax of minus the latent distance to each centroid; the
    highest score is the nearest centroid, so the softmax itself is not needed."""
    return torch.from_numpy(nearest(latent, centroids))


def random_route(n_samples: int, n_experts: int, seed: int) -> torch.Tensor:
    """(N,) a uniformly random expert per sample, seeded."""
    generator = torch.Generator().manual_seed(seed)
    return torch.randint(0, n_experts, (n_samples,), generator=generator)


def routed_predict(
    experts: list[nn.Module], data: Batch, selected: torch.Tensor, batch_size: int
) -> torch.Tensor:
    """(N, K, T_pred, 2) world-frame predictions, each sample by its selected expert only.

    Samples are grouped by expert, so the cost is one backbone pass per sample whatever C.
    """
    if len(selected) != len(data) or selected.min() < 0 or selected.max() >= len(experts):
        raise ValueError(f"routed_predict: selections must be {len(data)} indices < {len(experts)}")
    out: torch.Tensor | None = None
    for c, expert in enumerate(experts):
        index = torch.nonzero(selected == c)[:, 0]
        if len(index) == 0:
            continue
        pred = predict(expert, data.select(index), batch_size)
        if out is None:
            out = pred.new_empty((len(data), *pred.shape[1:]))
        out[index] = pred
    return out
