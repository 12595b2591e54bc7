"""Training losses, per sample (the caller weights and reduces)."""

from __future__ import annotations

import torch


def ewta_loss(pred: torch.Tensor, gt: torch.Tensor, n: int) -> torch.Tensor:
    """Evolving winner-takes-all, CFTP's per-step variant (DESIGN §4).

    pred (B, K, T_pred, 2), gt (B, T_pred, 2), metres. At every step keep the n smallest
    Euclidean errors over the K hypotheses and sum them, and sum over steps: (B,).
    n = 1 is the per-step minimum; it must not be special-cased (CFTP's bug gave 0).
    """
    error = torch.linalg.vector_norm(pred - gt[:, None], dim=-1)  # (B, K, T_pred)
    return error.topk(n, dim=1, largest=False).values.sum(dim=(1, 2))


def difficulty_contrastive_loss(
    features: torch.Tensor,
    difficulty: torch.Tensor,
    *,
    temperature: float = 0.1,
    base_temperature: float = 0.07,
    positive_within: float = 0.1,
    negative_beyond: float = 2.0,
) -> torch.Tensor:
    """CFTP's supervised contrastive loss on the Kalman difficulty (DESIGN §7), per anchor.

    features (B, D), L2-normalised; difficulty (B,). For anchor i, positives are j ≠ i
    with |d_i − d_j| < positive_within, negatives those with |d_i − d_j| > negative_beyond;
    the other pairs and i itself are left out of the softmax. loss_i = −(temperature /
    base_temperature) × the mean over i's positives of log softmax_ij; 0 without positives.
    """
    gap = (difficulty[:, None] - difficulty[None]).abs()
    itself = torch.eye(len(features), dtype=torch.bool, device=features.device)
    positive = (gap < positive_within) & ~itself
    kept = positive | (gap > negative_beyond)
    logits = features @ features.T / temperature
    # a finite fill: an anchor with nothing kept gets finite (unused) values, not NaN
    logits = logits.masked_fill(~kept, torch.finfo(logits.dtype).min / 2)
    log_softmax = logits - torch.logsumexp(logits, dim=1, keepdim=True)
    n_positive = positive.sum(dim=1)
    mean_positive = (log_softmax * positive).sum(dim=1) / n_positive.clamp(min=1)
    return -(temperature / base_temperature) * mean_positive
