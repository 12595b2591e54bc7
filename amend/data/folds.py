"""Samples of a fold split (DESIGN §1): tracks, states, neighbours, model inputs.

Every step is vectorised over rows, samples or neighbour pairs; the only Python loops
run over files, over the 8 history steps, or over chunks of samples.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from amend.config.data import DataConfig
from amend.data import DT_S, T_HIST, T_PRED
from amend.data.difficulty import kalman_difficulty
from amend.data.geometry import heading_rotation, norm, rotate, rotate_states
from amend.data.raw import SCENES, DataError, read_tracks

log = logging.getLogger(__name__)

# Trajectron++'s fixed standardisation (CFTP's inputs): positions by the attention
# radius 3.0, velocities by 2.0, accelerations by 1.0, all with mean 0.
STATE_SCALE = np.array([3.0, 3.0, 2.0, 2.0, 1.0, 1.0])
_CHUNK = 4096  # samples per neighbour-search chunk, bounds memory


def _derivative(values: np.ndarray, starts: np.ndarray, ends: np.ndarray, mode: str) -> np.ndarray:
    """d/dt along each track segment of ``values`` (R, 2), rows sorted by segment, frame.

    backward: (x_i - x_{i-1}) / dt, the first step copying the second (Trajectron++'s
    fixed ``derivative_of``). central: numpy's ``gradient`` as the pre-2021 code, whose
    value at the last observed step already contains the next (future) position.
    """
    back = np.empty_like(values)
    back[1:] = np.diff(values, axis=0) / DT_S
    first = np.flatnonzero(starts)
    back[first] = back[first + 1]
    if mode == "backward":
        return back
    interior = ~(starts | ends)
    central = back.copy()
    central[interior] = (back[interior] + back[np.flatnonzero(interior) + 1]) / 2
    return central


def file_mean(xy: np.ndarray) -> np.ndarray:
    """(2,) mean of a file's (R, 2) positions, its sums rounded once (``math.fsum``): the
    same bits whatever summation order numpy's SIMD reductions would take."""
    return np.array([math.fsum(column) for column in xy.T]) / len(xy)


def _segments(path: Path) -> tuple[np.ndarray, ...]:
    """Rows of one file as (segment, frame, track id, xy), sorted, with xy less the file's
    mean position (2,), returned last; tracks split at gaps.

    A track with a frame gap is split into its contiguous pieces (never interpolated),
    with a warning naming the file and track; pieces of one point are dropped, as
    Trajectron++ drops one-point tracks.
    """
    rows = read_tracks(path)
    frames = (rows[:, 0] // 10).astype(np.int64)
    frames -= frames.min()
    track = rows[:, 1].astype(np.int64)
    mean = file_mean(rows[:, 2:4])
    xy = rows[:, 2:4] - mean  # per-file mean, as Trajectron++
    order = np.lexsort((frames, track))
    frames, track, xy, raw = frames[order], track[order], xy[order], rows[order, 0]
    same_track = np.diff(track) == 0
    step = np.diff(frames)
    duplicate = same_track & (step == 0)
    if duplicate.any():
        i = np.flatnonzero(duplicate)[0]
        raise DataError(
            f"{path}: track {track[i]} has two rows for frame {raw[i + 1]:g} (frames "
            f"{raw[i]:g} and {raw[i + 1]:g} fall in one step once divided by 10)"
        )
    for i in np.flatnonzero(same_track & (step > 1)):
        log.warning(
            "%s: track %d has no rows between frames %g and %g; split there",
            path,
            track[i],
            raw[i],
            raw[i + 1],
        )
    segment = np.concatenate([[0], np.cumsum(~same_track | (step > 1))])
    length = np.bincount(segment)
    keep = length[segment] >= 2
    segment = np.unique(segment[keep], return_inverse=True)[1]
    return segment, frames[keep], track[keep], xy[keep], mean


def scene_states(path: Path, derivative: str) -> tuple[np.ndarray, ...]:
    """Dense grid of states (n_seg, T_HIST - 1 + n_frames + T_PRED, 6), NaN where absent,
    in the file's centred frame.

    Frame f of the file sits at grid column f + T_HIST - 1, so every sample's window
    is in range. Also returns the raw track id and the (first, last) frame of each
    segment, and the file's mean position (2,) that the grid's positions lack.
    """
    segment, frames, track, xy, mean = _segments(path)
    starts = np.r_[True, segment[1:] != segment[:-1]]
    ends = np.r_[segment[1:] != segment[:-1], True]
    velocity = _derivative(xy, starts, ends, derivative)
    accel = _derivative(velocity, starts, ends, derivative)
    n_seg = segment.max() + 1
    grid = np.full((n_seg, T_HIST - 1 + frames.max() + 1 + T_PRED, 6), np.nan)
    grid[segment, frames + T_HIST - 1] = np.concatenate([xy, velocity, accel], axis=1)
    span = np.stack([frames[starts], frames[ends]], axis=1)  # (n_seg, 2)
    return grid, track[starts], span, mean


def _sample_windows(span: np.ndarray, min_history: int) -> tuple[np.ndarray, np.ndarray]:
    """Every (segment, frame t) with ``min_history`` observed and T_PRED future points."""
    lo = span[:, 0] + min_history - 1
    count = np.maximum(span[:, 1] - T_PRED - lo + 1, 0)
    seg = np.repeat(np.arange(len(span)), count)
    offset = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    return seg, lo[seg] + offset


def _neighbours(grid: np.ndarray, seg: np.ndarray, col: np.ndarray, radius_m: float):
    """(sample, neighbour segment) pairs present at t within ``radius_m``, sorted."""
    samples, segments = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
    for lo in range(0, len(seg), _CHUNK):
        cols, own = col[lo : lo + _CHUNK], seg[lo : lo + _CHUNK]
        others = grid[:, cols, :2]  # (n_seg, s, 2), NaN where absent
        distance = norm(others - grid[own, cols, None, :2].transpose(1, 0, 2))
        close = distance <= radius_m  # NaN compares False: absent agents are never close
        close[own, np.arange(len(own))] = False
        sample, neighbour = np.nonzero(close.T)
        samples.append(sample + lo)
        segments.append(neighbour)
    return np.concatenate(samples), np.concatenate(segments)


def _file_samples(path: Path, scene_id: int, cfg: DataConfig, min_history: int) -> dict:
    """Raw windows of one file's samples, in its centred frame (``_segments``).

    offset_m: (S, 2) the file's mean position, float64: centred + offset_m is the raw
    file's world frame (``amend.scoring``).
    """
    grid, track, span, mean = scene_states(path, cfg.derivative)
    seg, t = _sample_windows(span, min_history)
    col = t + T_HIST - 1  # grid column of frame t
    window = col[:, None] + np.arange(1 - T_HIST, 1)  # (S, T_HIST)
    future = col[:, None] + np.arange(1, T_PRED + 1)  # (S, T_PRED)
    nbr_sample, nbr_seg = _neighbours(grid, seg, col, cfg.radius_m)
    nbr_hist = grid[nbr_seg[:, None], window[nbr_sample]]  # (M, T_HIST, 6)
    return {
        "hist_m": np.nan_to_num(grid[seg[:, None], window]),  # (S, T_HIST, 6), 0 before first
        "first": np.maximum(0, T_HIST - 1 - (t - span[seg, 0])),
        "fut_m": grid[seg[:, None], future, :2],  # (S, T_PRED, 2)
        "nbr_sample": nbr_sample,
        "nbr_hist_m": np.nan_to_num(nbr_hist),
        "nbr_mask": ~np.isnan(nbr_hist[..., 0]),  # (M, T_HIST)
        "scene": np.full(len(seg), scene_id),
        "frame": t,
        "track": track[seg],
        "offset_m": np.tile(mean, (len(seg), 1)),
    }


def model_inputs(samples: dict, cfg: DataConfig) -> dict[str, np.ndarray]:
    """Standardised, heading-normalised encoder inputs and targets (DESIGN §1).

    x_hist: (S, T_HIST, 6) agent states relative to its current position, / STATE_SCALE.
    x_nbr: (S, T_HIST, 6) sum over neighbours of their states relative to the agent's
        current state, / STATE_SCALE, zero where a neighbour is absent (CFTP's code puts
        minus the agent's state there, which leaks its absolute position).
    y: (S, T_PRED, 2) future positions relative to the current one, agent frame, metres.
    rot: (S, 2, 2) world -> agent frame; origin: (S, 2) current position (world, metres).
    """
    hist, first = samples["hist_m"], samples["first"]
    current = hist[:, -1]  # (S, 6)
    origin = current[:, :2]
    agent = hist.copy()
    agent[..., :2] -= origin[:, None]
    agent = agent / STATE_SCALE
    agent[np.arange(T_HIST)[None] < first[:, None]] = 0.0
    nbr = samples["nbr_sample"]
    relative = (samples["nbr_hist_m"] - current[nbr][:, None]) / STATE_SCALE
    relative *= samples["nbr_mask"][..., None]
    nbr_sum = np.zeros_like(agent)
    np.add.at(nbr_sum, nbr, relative)
    speed = norm(current[:, 2:4])
    fixed = (speed >= cfg.heading_min_speed_mps) & cfg.rotate_heading
    rot = heading_rotation(current[:, 2:4], fixed)
    return {
        "x_hist": rotate_states(rot, agent).astype(np.float32),
        "x_nbr": rotate_states(rot, nbr_sum).astype(np.float32),
        "n_nbr": np.bincount(nbr, minlength=len(hist)),
        "heading_fixed": fixed,
        "rot": rot.astype(np.float32),
        "origin": origin.astype(np.float32),
        "y": rotate(rot, samples["fut_m"] - origin[:, None]).astype(np.float32),
    }


def build_split(files: list[tuple[str, Path]], cfg: DataConfig, min_history: int) -> dict:
    """All samples of one split: raw windows, neighbours, model inputs and difficulty."""
    if not files:
        raise DataError("a split needs at least one raw file")
    parts = [_file_samples(path, SCENES.index(scene), cfg, min_history) for scene, path in files]
    shift = np.cumsum([0] + [len(part["frame"]) for part in parts[:-1]])
    for part, offset in zip(parts, shift, strict=True):
        part["nbr_sample"] = part["nbr_sample"] + offset
    samples = {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}
    samples["difficulty"] = kalman_difficulty(
        samples["hist_m"][..., :2], samples["first"], samples["fut_m"][:, -1]
    )
    samples.update(model_inputs(samples, cfg))
    for key in ("hist_m", "fut_m", "nbr_hist_m", "difficulty"):
        samples[key] = samples[key].astype(np.float32)
    return samples
