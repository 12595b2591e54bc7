"""Long-tail metrics (DESIGN §2-3). Pure functions: tensors in, tensors out.

Per-sample functions return per-sample values; the caller reduces. Every function
rejects NaN inputs instead of letting them turn a table cell into NaN.
"""

from __future__ import annotations

import math

import torch

TOP_PERCENTS = (1, 3, 5)
VAR_LEVEL = 0.97


def _finite(name: str, tensor: torch.Tensor) -> torch.Tensor:
    if torch.isnan(tensor).any():
        raise ValueError(f"{name} contains NaN")
    return tensor


def min_ade_fde(pred: torch.Tensor, gt: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Best-of-K errors per sample: pred (N, K, T_pred, 2), gt (N, T_pred, 2), metres.

    The two minima are taken independently over the K hypotheses (DESIGN §3).
    """
    error = torch.linalg.vector_norm(_finite("pred", pred) - _finite("gt", gt)[:, None], dim=-1)
    return error.mean(-1).min(-1).values, error[..., -1].min(-1).values  # (N,), (N,)


def tail_indices(difficulty: torch.Tensor, percent: float) -> torch.Tensor:
    """Indices of the Top ``percent`` % hardest samples, as CFTP.

    Sort by difficulty (stable: ties keep their order, the later sample counts as the
    harder) and take the last ``int(N * percent / 100)``. An empty selection is an error,
    never a NaN mean.
    """
    n = len(_finite("difficulty", difficulty))
    count = int(n * percent / 100)
    if count == 0:
        raise ValueError(f"Top {percent}% of {n} samples selects none: int(N*k/100) == 0")
    return torch.sort(difficulty, stable=True).indices[n - count :]


def value_at_risk(errors: torch.Tensor, level: float = VAR_LEVEL) -> torch.Tensor:
    """VaR_level, paper eq. 2: the smallest observed e with P(E >= e) <= 1 - level.

    For distinct values this is ``sort(e)[ceil(level * N)]``; FEND's code takes
    ``sort(e)[int(level * N)]``, one order statistic lower when level * N is not an
    integer. When a tie at the top leaves no observed e that qualifies, the maximum
    (the level-quantile, inside the tie) is returned. Fewer than 1 / (1 - level)
    samples is an error.
    """
    ordered = torch.sort(_finite("errors", errors)).values
    n = len(ordered)
    minimum = math.ceil(round(1 / (1 - level), 9))
    if n < minimum:
        raise ValueError(f"VaR_{level} needs at least {minimum} samples, got {n}")
    at_least = n - torch.searchsorted(ordered, ordered, side="left")  # count(E >= e)
    allowed = at_least <= round((1 - level) * n, 9)
    return ordered[allowed][0] if allowed.any() else ordered[-1]


def tail_table(
    ade: torch.Tensor, fde: torch.Tensor, difficulty: torch.Tensor
) -> dict[str, dict[str, float]]:
    """The metrics-file block of one method: All, Top 1/3/5 % and VaR97, ADE and FDE."""
    table = {"all": {"ade": ade.mean().item(), "fde": fde.mean().item()}}
    for percent in TOP_PERCENTS:
        tail = tail_indices(difficulty, percent)
        table[f"top{percent}"] = {"ade": ade[tail].mean().item(), "fde": fde[tail].mean().item()}
    table["var97"] = {"ade": value_at_risk(ade).item(), "fde": value_at_risk(fde).item()}
    return table


def bootstrap_tails(
    errors: dict[str, tuple[torch.Tensor, torch.Tensor]],
    difficulty: torch.Tensor,
    n_resamples: int,
    seed: int,
) -> dict[str, dict[str, dict[str, torch.Tensor]]]:
    """Bootstrap replicates of each method's All and Top k % minADE/minFDE (R,) over the
    test samples, resampled with replacement: {method: {row: {"ade", "fde"}}}.

    Every method sees the same resamples, so differences between methods are paired; each
    resample's tail is chosen again by its own difficulty ranking, as ``tail_indices``.
    """
    n = len(_finite("difficulty", difficulty))
    generator = torch.Generator().manual_seed(seed)
    index = torch.randint(0, n, (n_resamples, n), generator=generator)
    ranked = index.gather(1, torch.sort(difficulty[index], dim=1, stable=True).indices)
    tails = {"all": index}
    for percent in TOP_PERCENTS:
        count = int(n * percent / 100)
        if count == 0:
            raise ValueError(f"Top {percent}% of {n} samples selects none: int(N*k/100) == 0")
        tails[f"top{percent}"] = ranked[:, n - count :]
    return {
        method: {
            row: {"ade": ade[rows].mean(1), "fde": fde[rows].mean(1)} for row, rows in tails.items()
        }
        for method, (ade, fde) in errors.items()
    }


def percentile_interval(replicates: torch.Tensor, level: float = 0.95) -> tuple[float, float]:
    """The central ``level`` interval of bootstrap replicates (percentile method)."""
    tail = (1 - level) / 2
    levels = torch.tensor([tail, 1 - tail], dtype=replicates.dtype)
    low, high = torch.quantile(_finite("replicates", replicates), levels)
    return low.item(), high.item()


def relative(table: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
    """Top k % / All, the paper's right-hand columns of Table I."""
    if any(value != value for row in table.values() for value in row.values()):
        raise ValueError(f"relative metrics of a table with NaN: {table}")
    return {
        f"top{p}": {m: table[f"top{p}"][m] / table["all"][m] for m in ("ade", "fde")}
        for p in TOP_PERCENTS
    }


def aggregate_folds(
    per_fold: dict[str, dict[str, dict[str, float]]], n_test: dict[str, int]
) -> dict[str, dict[str, dict[str, float]]]:
    """Across folds: ``mean`` (plain, as the paper's figures) and ``weighted`` by samples.

    per_fold: {fold: {row: {metric: value}}} of one method, all folds with the same rows.
    """
    folds = list(per_fold)
    total = sum(n_test[fold] for fold in folds)
    rows = per_fold[folds[0]]
    result: dict[str, dict[str, dict[str, float]]] = {"mean": {}, "weighted": {}}
    for row, metrics in rows.items():
        for metric in metrics:
            values = [per_fold[fold][row][metric] for fold in folds]
            if any(value != value for value in values):
                raise ValueError(f"{row}.{metric} is NaN in one of the folds {folds}")
            weighted = sum(v * n_test[f] for v, f in zip(values, folds, strict=True)) / total
            result["mean"].setdefault(row, {})[metric] = sum(values) / len(values)
            result["weighted"].setdefault(row, {})[metric] = weighted
    return result


def routing_accuracy(selected: torch.Tensor, expert_errors: torch.Tensor) -> float:
    """Fraction of samples whose selected expert (N,) has the lowest error (N, C).

    A selection tied with the best error counts as correct.
    """
    errors = _finite("expert_errors", expert_errors)
    chosen = errors.gather(1, selected[:, None].long())[:, 0]
    return (chosen <= errors.min(1).values).float().mean().item()
