"""Planar rotations of states laid out as (x, y, vx, vy, ax, ay)."""

from __future__ import annotations

import numpy as np


def rotation(angle: np.ndarray) -> np.ndarray:
    """(..., 2, 2) matrices rotating vectors counter-clockwise by ``angle`` radians."""
    cos, sin = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([cos, -sin], -1), np.stack([sin, cos], -1)], -2)


def heading_rotation(velocity: np.ndarray, active: np.ndarray) -> np.ndarray:
    """(S, 2, 2) rotations turning each ``velocity`` (S, 2) to +y; identity where inactive.

    AMEND, "Data Preprocessing": the last known direction of motion points along +y.
    """
    angle = np.pi / 2 - np.arctan2(velocity[:, 1], velocity[:, 0])
    return rotation(np.where(active, angle, 0.0))


def rotate_states(rot: np.ndarray, states: np.ndarray) -> np.ndarray:
    """Apply (S, 2, 2) rotations to (S, T, 6) states, each (x, y) pair alike."""
    pairs = states.reshape(*states.shape[:-1], 3, 2)
    return np.einsum("sij,stkj->stki", rot, pairs).reshape(states.shape)
