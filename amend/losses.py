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
