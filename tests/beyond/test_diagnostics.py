import dataclasses

import numpy as np
import pytest
import torch

from amend.beyond.diagnostics import gap_summary, label_agreement, learnability, past_features


def test_the_gap_is_best_to_second_best():
    summary = gap_summary(np.array([[1.0, 1.3, 2.0], [0.52, 0.5, 3.0]]))
    assert summary["q50"] == pytest.approx(0.16)  # gaps 0.3 and 0.02
    assert summary["below_0.05m"] == 0.5 and summary["below_0.25m"] == 0.5


def test_relabelled_experts_agree_fully_once_matched():
    rng = np.random.default_rng(0)
    labels, c_best = rng.integers(0, 3, 300), rng.integers(0, 3, 300)
    permutation = np.array([2, 0, 1])  # run b names run a's expert c as permutation[c]
    same = label_agreement(labels, c_best, permutation[labels], permutation[c_best], 3)
    assert same == {"cluster": 1.0, "c_best": 1.0}
    other = label_agreement(labels, c_best, permutation[labels], rng.integers(0, 3, 300), 3)
    assert other["cluster"] == 1.0 and other["c_best"] == pytest.approx(1 / 3, abs=0.08)


def test_a_label_in_the_features_is_learnt_and_the_majority_rate_is_the_common_share():
    rng = np.random.default_rng(0)
    labels = np.r_[np.zeros(300, int), np.ones(100, int)]
    features = np.c_[labels + rng.normal(0, 0.1, 400), rng.normal(size=400)]
    scores = learnability(features, labels, features, labels, seed=0)
    assert scores["majority"] == 0.75
    assert scores["logistic"] > 0.95 and scores["boosting"] > 0.95


def test_past_features_average_the_observed_steps_only(hotel):
    features = past_features(hotel)
    assert features.shape == (len(hotel), 20) and np.isfinite(features).all()
    two = hotel.select(slice(0, 2))
    two = dataclasses.replace(two, first=torch.tensor([5, 0]))  # sample 0 observed from step 5
    features = past_features(two)
    assert np.allclose(features[0, 6:12], two.x_hist[0, 5:].mean(0).double().numpy())
    assert np.allclose(features[1, 6:12], two.x_hist[1].mean(0).double().numpy())
    assert features[:, -1].tolist() == [hotel.x_hist.shape[1] - 5, hotel.x_hist.shape[1]]
