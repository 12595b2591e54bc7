"""Planar rotations of states laid out as (x, y, vx, vy, ax, ay).

Only +, −, ×, ÷ and sqrt, which IEEE 754 rounds exactly, so a fold split has the same
bytes whatever SIMD instructions numpy dispatches to (no trigonometry, no einsum, whose
sums of products become fused multiply-adds on some CPUs and not on others).
"""

from __future__ import annotations

import numpy as np


def norm(vectors: np.ndarray) -> np.ndarray:
    """(...,) Euclidean lengths of (..., 2) vectors."""
    return np.sqrt(vectors[..., 0] * vectors[..., 0] + vectors[..., 1] * vectors[..., 1])


def heading_rotation(velocity: np.ndarray, active: np.ndarray) -> np.ndarray:
    """(S, 2, 2) rotations turning each ``velocity`` (S, 2) to +y; identity where inactive
    or at rest.

    AMEND, "Data Preprocessing": the last known direction of motion points along +y. With
    u = v / |v| the rotation by π/2 − atan2(v_y, v_x) is [[u_y, −u_x], [u_x, u_y]].
    """
    speed = norm(velocity)
    turn = active & (speed > 0)
    u = np.where(turn[:, None], velocity, (0.0, 1.0)) / np.where(turn, speed, 1.0)[:, None]
    return np.stack([np.stack([u[:, 1], -u[:, 0]], -1), np.stack([u[:, 0], u[:, 1]], -1)], -2)


def rotate(rot: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Apply (S, 2, 2) rotations to (S, ..., 2) vectors."""
    r = rot.reshape(len(rot), *([1] * (vectors.ndim - 2)), 2, 2)
    x, y = vectors[..., 0], vectors[..., 1]
    return np.stack([r[..., 0, 0] * x + r[..., 0, 1] * y, r[..., 1, 0] * x + r[..., 1, 1] * y], -1)


def rotate_states(rot: np.ndarray, states: np.ndarray) -> np.ndarray:
    """Apply (S, 2, 2) rotations to (S, T, 6) states, each (x, y) pair alike."""
    return rotate(rot, states.reshape(*states.shape[:-1], 3, 2)).reshape(states.shape)
