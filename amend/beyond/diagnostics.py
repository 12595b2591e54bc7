"""Why the router cannot win: how stable, learnable and decisive the ``c_best`` labels are."""

from __future__ import annotations

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from amend.data.batches import Batch

GAP_QUANTILES = (0.1, 0.25, 0.5, 0.75, 0.9)
GAP_BELOW_M = (0.05, 0.1, 0.25)


def past_features(data: Batch) -> np.ndarray:
    """(N, 20) what a sample's past shows, nothing of its future: the last observed state
    and the mean over the observed steps (standardised position, velocity, acceleration,
    agent frame), the neighbours' summed state at the last step, whether a neighbour is
    near, and the number of observed steps."""
    t_obs = data.x_hist.shape[1]
    observed = (torch.arange(t_obs)[None] >= data.first[:, None]).float()  # (N, T_obs)
    mean = (data.x_hist * observed[..., None]).sum(1) / observed.sum(1, keepdim=True)
    columns = [data.x_hist[:, -1], mean, data.x_nbr[:, -1], data.has_nbr[:, None]]
    columns.append(observed.sum(1, keepdim=True))
    return torch.cat(columns, dim=1).double().numpy()


def learnability(
    train: np.ndarray, train_labels: np.ndarray, val: np.ndarray, val_labels: np.ndarray, seed: int
) -> dict[str, float]:
    """Validation accuracy of two classifiers fitted on the training features and labels
    (logistic regression on standardised features, gradient boosting), and the majority
    rate: the accuracy of always answering the training split's most common label."""
    models = {
        "logistic": make_pipeline(StandardScaler(), LogisticRegression(max_iter=1000)),
        "boosting": HistGradientBoostingClassifier(random_state=seed),
    }
    result = {
        name: float(model.fit(train, train_labels).score(val, val_labels))
        for name, model in models.items()
    }
    result["majority"] = float((val_labels == np.bincount(train_labels).argmax()).mean())
    return result


def gap_summary(fde: np.ndarray) -> dict[str, float]:
    """How decisive the training ranking is: quantiles of the gap (m) between the best and
    the second-best expert's minFDE (N, C), and the share of samples under each threshold."""
    ordered = np.sort(fde, axis=1)
    gap = ordered[:, 1] - ordered[:, 0]
    summary = {f"q{round(100 * q)}": float(np.quantile(gap, q)) for q in GAP_QUANTILES}
    summary |= {f"below_{t}m": float((gap < t).mean()) for t in GAP_BELOW_M}
    return summary


def label_agreement(
    labels_a: np.ndarray, c_best_a: np.ndarray, labels_b: np.ndarray, c_best_b: np.ndarray, n: int
) -> dict[str, float]:
    """Agreement between two runs on the same samples: their experts matched by the overlap
    of their clusters (expert c trains on cluster c; Hungarian matching of the cluster
    contingency table), then the share of samples whose cluster and whose ``c_best`` agree.
    Chance agreement of ``c_best`` is about 1/C."""
    overlap = np.zeros((n, n))
    np.add.at(overlap, (labels_a, labels_b), 1)
    rows, cols = linear_sum_assignment(-overlap)
    mapping = np.empty(n, dtype=int)
    mapping[cols] = rows  # run b's expert -> run a's
    return {
        "cluster": float((mapping[labels_b] == labels_a).mean()),
        "c_best": float((mapping[c_best_b] == c_best_a).mean()),
    }
