"""The Kalman-filter difficulty score that defines the tail (DESIGN §2, as CFTP)."""

from __future__ import annotations

import numpy as np

from amend.data import T_PRED
from amend.data.geometry import norm

PROCESS_NOISE = 1e-5
MEASUREMENT_NOISE = 1e-4


def kalman_difficulty(hist_xy: np.ndarray, first: np.ndarray, target_xy: np.ndarray) -> np.ndarray:
    """FDE of a constant-velocity Kalman filter extrapolated ``T_pred`` steps.

    hist_xy: (S, T_obs, 2) observed positions in metres, front-padded before ``first``.
    first: (S,) index of each sample's first observed step (0 for a full history).
    target_xy: (S, 2) true position T_PRED steps after the last observation.
    Runs per coordinate with a fixed velocity v (the mean observed displacement); the
    velocity variance Pv only feeds the position variance P, as in CFTP's filter.
    """
    n_obs = hist_xy.shape[1]
    rows = np.arange(len(hist_xy))
    start = hist_xy[rows, first]  # (S, 2)
    velocity = (hist_xy[:, -1] - start) / (n_obs - 1 - first)[:, None]  # (S, 2)
    x = start.copy()
    p = np.ones(len(hist_xy))
    pv = np.ones(len(hist_xy))
    for step in range(1, n_obs):
        active = step > first  # the filter of a short history starts at its first point
        p_pred = p + pv + PROCESS_NOISE
        pv_pred = pv + PROCESS_NOISE
        gain = p_pred / (p_pred + MEASUREMENT_NOISE)
        gain_v = pv_pred / (pv_pred + MEASUREMENT_NOISE)
        x_pred = x + velocity
        x_new = x_pred + gain[:, None] * (hist_xy[:, step] - x_pred)
        x = np.where(active[:, None], x_new, x)
        p = np.where(active, p_pred - gain * p_pred, p)
        pv = np.where(active, pv_pred - gain_v * pv_pred, pv)
    extrapolated = x + T_PRED * velocity
    return norm(extrapolated - target_xy)
