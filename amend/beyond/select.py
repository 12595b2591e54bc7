"""The one validation score Table IV's methods choose their settings by."""

from __future__ import annotations

import math

import torch

from amend.metrics import tail_table

CHOICE_ROW = "top5"  # as reports/sweeps.md chooses α: validation Top 5 % minADE + minFDE


def tail_score(ade: torch.Tensor, fde: torch.Tensor, difficulty: torch.Tensor) -> float:
    """Validation Top 5 % minADE + minFDE (m): the lower, the better the tail."""
    block = tail_table(ade, fde, difficulty)[CHOICE_ROW]
    return block["ade"] + block["fde"]


def best(scores: dict[float, float]) -> float:
    """The candidate with the lowest score (ties: the first listed); a score that is not a
    finite number (a training that diverged) never wins."""
    finite = {candidate: score for candidate, score in scores.items() if math.isfinite(score)}
    if not finite:
        raise ValueError(f"no candidate has a finite validation score: {scores}")
    return min(finite, key=finite.__getitem__)
