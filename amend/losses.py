"""Training losses, per sample (the caller weights and reduces)."""

from __future__ import annotations

import math

import torch


def ewta_loss(pred: torch.Tensor, gt: torch.Tensor, n: int) -> torch.Tensor:
    """Evolving winner-takes-all, CFTP's per-step variant (DESIGN §4).

    pred (B, K, T_pred, 2), gt (B, T_pred, 2), metres. At every step keep the n smallest
    Euclidean errors over the K hypotheses and sum them, and sum over steps: (B,).
    n = 1 is the per-step minimum; it must not be special-cased (CFTP's bug gave 0).
    """
    error = torch.linalg.vector_norm(pred - gt[:, None], dim=-1)  # (B, K, T_pred)
    return error.topk(n, dim=1, largest=False).values.sum(dim=(1, 2))


def supervised_contrastive_loss(
    features: torch.Tensor,
    positive: torch.Tensor,
    kept: torch.Tensor,
    temperature: float,
    base_temperature: float = 0.07,
) -> torch.Tensor:
    """Supervised contrastive loss per anchor (B,), the form CFTP and FEND share.

    features (B, D), L2-normalised; positive, kept (B, B) bool: anchor i's positives and
    the pairs in its softmax (positives included; i itself never). loss_i =
    −(temperature / base_temperature) × the mean over i's positives of log softmax_ij over
    the kept j; 0 for an anchor without positives.
    """
    itself = torch.eye(len(features), dtype=torch.bool, device=features.device)
    positive, kept = positive & ~itself, (kept | positive) & ~itself
    logits = features @ features.T / temperature
    # a finite fill: an anchor with nothing kept gets finite (unused) values, not NaN
    logits = logits.masked_fill(~kept, torch.finfo(logits.dtype).min / 2)
    log_softmax = logits - torch.logsumexp(logits, dim=1, keepdim=True)
    n_positive = positive.sum(dim=1)
    mean_positive = (log_softmax * positive).sum(dim=1) / n_positive.clamp(min=1)
    return -(temperature / base_temperature) * mean_positive


def difficulty_contrastive_loss(
    features: torch.Tensor,
    difficulty: torch.Tensor,
    *,
    temperature: float = 0.1,
    positive_within: float = 0.1,
    negative_beyond: float = 2.0,
) -> torch.Tensor:
    """CFTP's contrastive loss on the Kalman difficulty (DESIGN §7), per anchor (B,).

    For anchor i, positives are j ≠ i with |d_i − d_j| < positive_within, negatives those
    with |d_i − d_j| > negative_beyond; the other pairs are neutral, out of the softmax.
    """
    gap = (difficulty[:, None] - difficulty[None]).abs()
    positive = gap < positive_within
    return supervised_contrastive_loss(
        features, positive, positive | (gap > negative_beyond), temperature
    )


def class_contrastive_loss(
    features: torch.Tensor, labels: torch.Tensor, temperature: float = 0.1
) -> torch.Tensor:
    """FEND's instance term (DESIGN §7): positives share the anchor's class, every other
    sample is a negative. (B,)."""
    same = labels[:, None] == labels[None]
    return supervised_contrastive_loss(features, same, torch.ones_like(same), temperature)


def concentrations(
    features: torch.Tensor, labels: torch.Tensor, prototypes: torch.Tensor
) -> torch.Tensor:
    """FEND's per-class temperature φ (C,) from (momentum) features (N, D), their classes
    (N,) and the normalised class means (C, D): mean ‖f − c‖ / log(n_c + 10), clipped to
    its 10th–90th percentiles over the classes and rescaled to mean 0.1."""
    n_classes = len(prototypes)
    distance = torch.linalg.vector_norm(features - prototypes[labels], dim=-1)
    count = torch.bincount(labels, minlength=n_classes).to(features.dtype)
    total = torch.zeros(n_classes, dtype=features.dtype).index_add_(0, labels, distance)
    phi = total / count.clamp(min=1) / torch.log(count + 10)
    phi = phi.clamp(torch.quantile(phi, 0.1).item(), torch.quantile(phi, 0.9).item())
    return 0.1 * phi / phi.mean()


def prototypical_loss(
    features: torch.Tensor, labels: torch.Tensor, prototypes: torch.Tensor, phi: torch.Tensor
) -> torch.Tensor:
    """FEND's prototypical term: cross-entropy of f · c_k / φ_k over the prototypes (B,)."""
    logits = features @ prototypes.T / phi
    return torch.nn.functional.cross_entropy(logits, labels, reduction="none")


# Trajectron++'s CVAE (DESIGN §7): the pieces of its ELBO, each a pure function.


def sigmoid_anneal(step: int, start: float, finish: float, center: float, divisor: float) -> float:
    """Trajectron++'s sigmoid annealer: start → finish, halfway at ``center`` steps,
    over a width of center / divisor steps."""
    return start + (finish - start) / (1 + math.exp(-(step - center) / (center / divisor)))


def gaussian2d_log_prob(mean: torch.Tensor, cov: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """log N(x; mean, cov) of 2-D points: mean, x (..., 2), cov (..., 2, 2) -> (...)."""
    a, b, c = cov[..., 0, 0], cov[..., 0, 1], cov[..., 1, 1]
    det = a * c - b * b
    dx, dy = (x - mean).unbind(-1)
    quadratic = (c * dx * dx - 2 * b * dx * dy + a * dy * dy) / det
    return -math.log(2 * math.pi) - 0.5 * torch.log(det) - 0.5 * quadratic


def mixture_log_prob(log_probs: torch.Tensor, log_weights: torch.Tensor) -> torch.Tensor:
    """log Σ_k w_k p_k: component log-densities (B, K, ...) and log weights (B, K) -> (B, ...)."""
    weights = log_weights.reshape(*log_weights.shape, *[1] * (log_probs.dim() - 2))
    return torch.logsumexp(log_probs + weights, dim=1)


def velocity_covariance(log_sigma: torch.Tensor, corr: torch.Tensor) -> torch.Tensor:
    """(..., 2, 2) covariance of a bivariate Gaussian from log σ (..., 2) and ρ (...)."""
    sx, sy = log_sigma.exp().unbind(-1)
    off = corr * sx * sy
    return torch.stack([sx * sx, off, off, sy * sy], dim=-1).unflatten(-1, (2, 2))


def integrate_positions(
    velocity_mean: torch.Tensor, velocity_cov: torch.Tensor, dt: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """Trajectron++'s single integrator on a per-step velocity Gaussian (..., T, 2) and
    (..., T, 2, 2): positions from 0 with mean dt × Σ_{s≤t} μ_s and covariance
    dt² × Σ_{s≤t} Σ_s (independent steps)."""
    return torch.cumsum(velocity_mean, dim=-2) * dt, torch.cumsum(velocity_cov, dim=-3) * dt**2


def categorical_kl(q_logits: torch.Tensor, p_logits: torch.Tensor) -> torch.Tensor:
    """KL(q ‖ p) of categorical distributions given by logits (B, K) -> (B,)."""
    log_q, log_p = q_logits.log_softmax(-1), p_logits.log_softmax(-1)
    return (log_q.exp() * (log_q - log_p)).sum(-1)


def free_bits_kl(kl: torch.Tensor, kl_min: float) -> torch.Tensor:
    """Trajectron++'s bound: the batch-mean KL (B,), raised to at least ``kl_min``."""
    return kl.mean().clamp(min=kl_min)


def mutual_information(logits: torch.Tensor) -> torch.Tensor:
    """Trajectron++'s estimate of I(x; z) over a batch of categorical logits (B, K):
    the entropy of the batch-mean distribution minus the mean entropy."""
    probs = logits.softmax(-1)
    mean = probs.mean(0)

    def entropy(p: torch.Tensor) -> torch.Tensor:
        return -(p * p.clamp(min=1e-30).log()).sum(-1)

    return entropy(mean) - entropy(probs).mean()
