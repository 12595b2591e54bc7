"""Table IV b and c: the C experts as one ensemble, and its distillation into one backbone."""

from __future__ import annotations

import torch
from torch import nn

from amend.config.backbone import BackboneConfig
from amend.config.backbones import BackboneSettings
from amend.data.batches import Batch
from amend.losses import ewta_loss
from amend.models.ewta import EWTA
from amend.train import predict

CHUNK = 4096  # samples reduced at once: (B, C·K, K) assignments stay small


def _farthest_points(points: torch.Tensor, k: int) -> torch.Tensor:
    """(B, k) indices of k of the M points (B, M, 2): first the one nearest their mean,
    then each time the one farthest from those already taken (deterministic)."""
    taken = torch.linalg.vector_norm(points - points.mean(1, keepdim=True), dim=-1).argmin(1)
    chosen = [taken]
    distance = torch.linalg.vector_norm(
        points - points[torch.arange(len(points)), taken][:, None], dim=-1
    )
    for _ in range(k - 1):
        nxt = distance.argmax(1)
        chosen.append(nxt)
        new = torch.linalg.vector_norm(
            points - points[torch.arange(len(points)), nxt][:, None], dim=-1
        )
        distance = torch.minimum(distance, new)
    return torch.stack(chosen, 1)


def reduce_hypotheses(pooled: torch.Tensor, k: int, iterations: int) -> torch.Tensor:
    """(B, k, T_pred, 2) from (B, M, T_pred, 2) pooled hypotheses, M ≥ k: K-means of the
    endpoints (farthest-point start, ``iterations`` Lloyd steps), each cluster's mean
    trajectory; a cluster left empty keeps the hypothesis it started from."""
    b, m = pooled.shape[:2]
    if m < k:
        raise ValueError(f"reduce_hypotheses: {m} pooled hypotheses cannot make {k}")
    ends = pooled[:, :, -1]  # (B, M, 2)
    start = _farthest_points(ends, k)  # (B, k)
    rows = torch.arange(b)[:, None]
    centres = ends[rows, start]  # (B, k, 2)
    for _ in range(iterations + 1):  # the last pass only assigns
        member = nn.functional.one_hot(torch.cdist(ends, centres).argmin(-1), k).to(ends.dtype)
        count = member.sum(1)  # (B, k)
        mean = member.transpose(1, 2) @ ends / count.clamp(min=1)[..., None]
        centres = torch.where(count[..., None] > 0, mean, centres)
    flat = pooled.flatten(2)  # (B, M, T_pred·2)
    mean = (member.transpose(1, 2) @ flat / count.clamp(min=1)[..., None]).view(
        b, k, *pooled.shape[2:]
    )
    return torch.where(count[..., None, None] > 0, mean, pooled[rows, start])


def ensemble_predict(
    experts: list[nn.Module], data: Batch, batch_size: int, k: int, iterations: int
) -> torch.Tensor:
    """(N, k, T_pred, 2) world-frame predictions: every expert's hypotheses pooled, reduced."""
    pooled = torch.cat([predict(expert, data, batch_size) for expert in experts], dim=1)
    return torch.cat(
        [reduce_hypotheses(part, k, iterations) for part in pooled.split(CHUNK)]
    )  # fmt: skip


def coverage_loss(pred: torch.Tensor, teacher: torch.Tensor) -> torch.Tensor:
    """(B,) mean over the teacher's hypotheses (B, K_t, T_pred, 2) of the summed per-step
    distance to the nearest of the student's (B, K, T_pred, 2): every teacher mode covered."""
    distance = torch.linalg.vector_norm(teacher[:, :, None] - pred[:, None], dim=-1).sum(-1)
    return distance.min(-1).values.mean(-1)  # (B, K_t, K) -> (B,)


def to_agent_frame(world: torch.Tensor, rot: torch.Tensor, origin: torch.Tensor) -> torch.Tensor:
    """World-frame positions (B, K, T, 2) into the agent frame of ``rot``/``origin``: the
    inverse of ``amend.data.batches.to_world``."""
    return torch.einsum("bij,bktj->bkti", rot, world - origin[:, None, None])


class Distilled(EWTA):
    """The EWTA backbone trained on EWTA's loss plus ``weight`` × its coverage of a teacher's
    hypotheses, which ride in ``batch.label`` as world-frame (B, K_t, T_pred, 2) positions
    (the training loop rotates a batch's frame, so they are moved into it per batch). Its
    weights are an EWTA's: the checkpoint loads as the backbone."""

    def __init__(self, cfg: BackboneConfig, settings: BackboneSettings, weight: float):
        super().__init__(cfg, settings)
        self.weight = weight

    def loss(self, batch: Batch, n: int) -> torch.Tensor:
        pred = self.trajectories(batch)  # (B, K, T_pred, 2), agent frame
        teacher = to_agent_frame(batch.label, batch.rot, batch.origin)
        return ewta_loss(pred, batch.y, n) + self.weight * coverage_loss(pred, teacher)
