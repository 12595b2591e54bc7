"""K-means clusters of the training samples (DESIGN §5.2).

Basis ``latent``: the pretrained encoder's 64-number latent. Basis ``trajectory``: the
endpoint of the normalised future (agent frame, heading along +y, metres from the
current position); it needs the future, so val/test assignments in that basis are for
analysis only, and cluster-based routing always uses latent centroids (below).
"""

from __future__ import annotations

import logging

import numpy as np
import torch
from sklearn.cluster import KMeans
from torch import nn

from amend.data.batches import Batch
from amend.train import infer

log = logging.getLogger(__name__)
NEAR_EMPTY_FRACTION = 0.01  # a cluster with fewer training samples than this is reported


def encode_split(model: nn.Module, data: Batch, batch_size: int) -> torch.Tensor:
    """(N, 64) latents of a whole split, eval mode (no dropout)."""
    return infer(model, model.encode, data, batch_size)


def basis_features(basis: str, latent: torch.Tensor, data: Batch) -> np.ndarray:
    """(N, D) float64 features K-means runs on."""
    features = latent if basis == "latent" else data.y[:, -1]  # (N, 64) or (N, 2)
    return features.double().numpy()


def fit_centroids(features: np.ndarray, n_clusters: int, n_init: int, seed: int) -> np.ndarray:
    """(C, D) K-means centroids of the training features (several inits, seeded)."""
    if len(features) < n_clusters:
        raise ValueError(f"{len(features)} samples cannot make cluster.n_clusters={n_clusters}")
    kmeans = KMeans(n_clusters=n_clusters, n_init=n_init, random_state=seed)
    return kmeans.fit(features).cluster_centers_


def nearest(features: np.ndarray | torch.Tensor, centroids: np.ndarray) -> np.ndarray:
    """(N,) index of the nearest centroid (ties: lower index)."""
    points = torch.as_tensor(np.asarray(features), dtype=torch.float64)
    return torch.cdist(points, torch.as_tensor(centroids)).argmin(1).numpy()


def latent_centroids(latent: torch.Tensor, labels: np.ndarray, n_clusters: int) -> np.ndarray:
    """(C, 64) mean training latent per cluster: the centres of cluster-based routing.

    For basis ``latent`` these are the K-means centroids at convergence; for basis
    ``trajectory`` they carry the trajectory clusters into the space routing can see.
    """
    one_hot = np.eye(n_clusters)[labels]  # (N, C)
    counts = one_hot.sum(0)
    if (counts == 0).any():
        raise ValueError(f"empty clusters {np.flatnonzero(counts == 0).tolist()}")
    return (one_hot.T @ latent.double().numpy()) / counts[:, None]


def cluster_sizes(labels: np.ndarray, n_clusters: int) -> tuple[list[int], list[int]]:
    """Training samples per cluster, and the clusters that are empty or near-empty."""
    sizes = np.bincount(labels, minlength=n_clusters).tolist()
    small = [c for c, size in enumerate(sizes) if size < NEAR_EMPTY_FRACTION * len(labels)]
    for c in small:
        log.warning("cluster %d holds %d of %d training samples", c, sizes[c], len(labels))
    return sizes, small
