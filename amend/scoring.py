"""Scoring anyone's predictions on a fold's test split, on the same Kalman tail.

A prediction file is an ``.npz`` of ``scene`` (str), ``frame`` (int), ``track`` (int), one
row per test sample (the keys of ``data/folds/<fold>/test_index.csv``, in any order;
``frame`` counts 0.4 s steps from the file's first frame, raw frame // 10 minus the first's),
and ``pred`` (N, 20, T_pred, 2): 20 hypotheses of the future positions in metres, in the raw
files' world frame, the coordinates as the files hold them. ``check`` refuses a file that is
not that, naming what is wrong, and moves ``pred`` into the split's frame, centred on each
file's mean position (``fold-split``'s ``offset_m``), where it is scored: distances, hence
the errors, are the world frame's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from amend.data import T_PRED
from amend.data.raw import SCENES, TEST_SCENES
from amend.errors import InputError
from amend.io import load_arrays

K = 20  # best-of-20, as every row of Table I
KEYS = ("scene", "frame", "track")
# the first predicted position (0.4 s ahead) this far from the current one is no walk: the
# file is centred, normalised, relative to the agent or in pixels, not world-frame metres
FIRST_STEP_LIMIT_M = 2.0


class PredictionError(InputError):
    """A prediction file that cannot be scored; the message says what is wrong."""


def load_predictions(path: Path) -> dict[str, np.ndarray]:
    """The arrays of a prediction file, checked for the four names and nothing else."""
    try:
        arrays = load_arrays(path)
    except (OSError, ValueError) as error:
        raise PredictionError(f"{path}: not a readable .npz ({error})") from None
    missing = [name for name in (*KEYS, "pred") if name not in arrays]
    if missing:
        raise PredictionError(f"{path}: no array {missing}; expected scene, frame, track, pred")
    extra = sorted(set(arrays) - {*KEYS, "pred"})
    if extra:
        raise PredictionError(f"{path}: unexpected arrays {extra}")
    return arrays


def split_keys(split: dict[str, np.ndarray]) -> list[tuple[str, int, int]]:
    """(scene, frame, track) of each test sample of a ``fold-split`` test split, in order."""
    return [
        (SCENES[s], int(f), int(t))
        for s, f, t in zip(split["scene"], split["frame"], split["track"], strict=True)
    ]


def align(path: Path, arrays: dict[str, np.ndarray], fold: str, keys: list) -> np.ndarray:
    """The row of ``arrays`` for each of the fold's test ``keys``, in their order; an error
    for missing, extra or duplicated keys, or keys of another fold's test scenes."""
    given = [
        (str(s), int(f), int(t))
        for s, f, t in zip(arrays["scene"], arrays["frame"], arrays["track"], strict=True)
    ]
    scenes = sorted({scene for scene, _, _ in given})
    if scenes and not set(scenes) & set(TEST_SCENES[fold]):
        owners = sorted({f for f, tested in TEST_SCENES.items() if set(scenes) & set(tested)})
        raise PredictionError(
            f"{path}: its samples are of scenes {scenes} (test scenes of {owners or 'no fold'}), "
            f"not of fold {fold}'s test scenes {list(TEST_SCENES[fold])}"
        )
    rows: dict[tuple, int] = {}
    twice = []
    for row, key in enumerate(given):
        if key in rows:
            twice.append(key)
        rows[key] = row
    problems = []
    if twice:
        problems.append(f"{len(twice)} keys twice (first {twice[0]})")
    missing = [key for key in keys if key not in rows]
    if missing:
        problems.append(f"{len(missing)} test samples missing (first {missing[0]})")
    extra = sorted(set(rows) - set(keys))
    if extra:
        problems.append(f"{len(extra)} keys not in fold {fold}'s test split (first {extra[0]})")
    if problems:
        raise PredictionError(f"{path}: {'; '.join(problems)}")
    return np.array([rows[key] for key in keys])


def check(
    path: Path, pred: np.ndarray, future: torch.Tensor, origin: torch.Tensor, offset: torch.Tensor
) -> torch.Tensor:
    """``pred`` (N, K, T_pred, 2), world frame, as a float tensor in the test split's centred
    frame, once its shape, values and scale fit the split's ``future`` (N, T_pred, 2) and
    current positions ``origin`` (N, 2), both centred on their file's mean ``offset`` (N, 2)."""
    expected = (len(future), K, T_PRED, 2)
    if pred.ndim != 4 or pred.shape[0] != len(future) or pred.shape[2:] != expected[2:]:
        raise PredictionError(f"{path}: pred has shape {pred.shape}, expected {expected}")
    if pred.shape[1] != K:
        fewer = "fewer than" if pred.shape[1] < K else "not"
        raise PredictionError(f"{path}: pred has {pred.shape[1]} hypotheses, {fewer} {K}")
    if not np.issubdtype(pred.dtype, np.floating):
        raise PredictionError(f"{path}: pred is {pred.dtype}, expected floating-point metres")
    world = torch.from_numpy(pred.astype(np.float64))
    if not torch.isfinite(world).all():
        bad = int((~torch.isfinite(world)).any(dim=(1, 2, 3)).sum())
        raise PredictionError(f"{path}: pred has NaN or infinite values in {bad} samples")
    _check_first_step(path, world[:, :, 0], origin.double(), offset)
    # subtracted in float64: a float64 file of centred float32 positions + offset_m (what
    # amend.cli.predict writes) comes back to the very float32 positions
    return (world - offset[:, None, None]).float()


def _check_first_step(
    path: Path, first: torch.Tensor, origin: torch.Tensor, offset: torch.Tensor
) -> None:
    """Refuse a file whose first positions (N, K, 2) are no walk from the current ones,
    naming the frame they look like: centred on the file's mean, or anything else."""

    def median_distance(to: torch.Tensor) -> float:
        return (first - to[:, None]).norm(dim=-1).median().item()

    distance = median_distance(origin + offset)
    if distance <= FIRST_STEP_LIMIT_M:
        return
    # fold-split's centred frame puts the first step near origin; a file relative to the
    # agent puts it near 0, which a centred position can be near too: the nearer one wins
    centred = median_distance(origin)
    if centred < min(FIRST_STEP_LIMIT_M, median_distance(torch.zeros_like(origin))):
        means = ", ".join(f"({x:.3f}, {y:.3f})" for x, y in torch.unique(offset, dim=0).tolist())
        looks = (
            f"centred on the file's mean position (x, y) = {means} (the test split's "
            "offset_m): add it back"
        )
    else:
        looks = "normalised, relative to the agent or in pixels"
    raise PredictionError(
        f"{path}: the first predicted positions lie a median {distance:.2f} from the agents' "
        f"current positions (a walk moves under {FIRST_STEP_LIMIT_M} m in 0.4 s): pred "
        f"looks {looks}; expected metres in the raw files' world frame"
    )
