import logging

import numpy as np
import pytest
import torch

from amend.moe.clustering import (
    basis_features,
    cluster_sizes,
    fit_centroids,
    latent_centroids,
    nearest,
)


def _blobs() -> np.ndarray:
    rng = np.random.default_rng(0)
    centres = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    return np.concatenate([c + 0.1 * rng.standard_normal((50, 2)) for c in centres])


def test_kmeans_finds_separated_clusters_and_is_seeded():
    points = _blobs()
    centroids = fit_centroids(points, 3, n_init=4, seed=0)
    found = sorted(map(tuple, np.round(centroids)))
    assert found == [(0.0, 0.0), (0.0, 10.0), (10.0, 0.0)]
    np.testing.assert_array_equal(centroids, fit_centroids(points, 3, n_init=4, seed=0))
    labels = nearest(points, centroids)
    assert [len(set(labels[i : i + 50])) for i in (0, 50, 100)] == [1, 1, 1]


def test_too_few_samples_for_the_clusters():
    with pytest.raises(ValueError, match="n_clusters=3"):
        fit_centroids(np.zeros((2, 2)), 3, n_init=1, seed=0)


def test_nearest_breaks_ties_by_lower_index():
    centroids = np.array([[1.0, 0.0], [-1.0, 0.0]])
    assert nearest(np.array([[0.0, 0.0], [-2.0, 0.0]]), centroids).tolist() == [0, 1]


def test_latent_centroids_are_cluster_means():
    latent = torch.tensor([[0.0, 2.0], [2.0, 4.0], [10.0, 10.0]])
    centres = latent_centroids(latent, np.array([0, 0, 1]), 2)
    np.testing.assert_allclose(centres, [[1.0, 3.0], [10.0, 10.0]])
    with pytest.raises(ValueError, match=r"empty clusters \[2\]"):
        latent_centroids(latent, np.array([0, 0, 1]), 3)


def test_near_empty_clusters_are_reported(caplog):
    labels = np.array([0] * 150 + [1] * 1 + [2] * 49)  # cluster 1: 0.5 % < 1 %
    with caplog.at_level(logging.WARNING):
        sizes, small = cluster_sizes(labels, 4)
    assert sizes == [150, 1, 49, 0]
    assert small == [1, 3]
    assert "cluster 1 holds 1 of 200" in caplog.text


def test_trajectory_basis_is_the_normalised_endpoint(hotel):
    data = hotel.select(slice(0, 5))
    latent = torch.zeros(5, 64)
    np.testing.assert_array_equal(basis_features("trajectory", latent, data), data.y[:, -1])
    assert basis_features("latent", latent, data).shape == (5, 64)
