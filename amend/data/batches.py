"""The batch dataclass and the in-memory loader over a fold split."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import torch

from amend.io import load_arrays


@dataclass(frozen=True)
class Batch:
    """Encoder inputs and targets of B samples (see amend.data.folds.model_inputs).

    World frame, here and in every prediction: the scene's coordinates less the file's
    mean position (Trajectron++'s centring); the split's ``offset_m`` adds it back, into
    the raw files' own frame (``amend.scoring``)."""

    x_hist: torch.Tensor  # (B, T_obs, 6) standardised agent states, agent frame
    x_nbr: torch.Tensor  # (B, T_obs, 6) summed standardised neighbour states
    has_nbr: torch.Tensor  # (B,) 1.0 when a neighbour is within the radius at t
    first: torch.Tensor  # (B,) long, first observed step
    y: torch.Tensor  # (B, T_pred, 2) future relative to the current position, agent frame, m
    rot: torch.Tensor  # (B, 2, 2) world -> agent frame
    origin: torch.Tensor  # (B, 2) current position, world frame, m
    future: torch.Tensor  # (B, T_pred, 2) future positions, world frame, m
    heading_fixed: torch.Tensor  # (B,) bool, rotated by heading normalisation
    difficulty: torch.Tensor  # (B,) Kalman difficulty, m
    label: torch.Tensor  # (B,) long class target (router's c_best), (B, G) FEND's classes; -1 unset

    def __len__(self) -> int:
        return len(self.first)

    def select(self, index: torch.Tensor | slice) -> Batch:
        return Batch(**{f.name: getattr(self, f.name)[index] for f in dataclasses.fields(self)})

    def to(self, device: torch.device) -> Batch:
        """Every tensor on ``device`` (the same tensors when they are there already)."""
        return Batch(**{f.name: getattr(self, f.name).to(device) for f in dataclasses.fields(self)})


def load_split(path: Path) -> Batch:
    """A whole split of a fold as one Batch of tensors, from ``fold-split``'s ``.npz``."""
    arrays = load_arrays(path)
    tensors = {key: torch.from_numpy(value) for key, value in arrays.items()}
    return Batch(
        x_hist=tensors["x_hist"],
        x_nbr=tensors["x_nbr"],
        has_nbr=(tensors["n_nbr"] > 0).float(),
        first=tensors["first"].long(),
        y=tensors["y"],
        rot=tensors["rot"],
        origin=tensors["origin"],
        future=tensors["fut_m"],
        heading_fixed=tensors["heading_fixed"],
        difficulty=tensors["difficulty"],
        label=torch.full((len(tensors["first"]),), -1, dtype=torch.long),
    )


def load_fold(folder: Path) -> tuple[Batch, Batch, Batch]:
    """The train, val and test splits of a fold, as ``fold-split`` wrote them."""
    train, val, test = (load_split(folder / f"{s}.npz") for s in ("train", "val", "test"))
    return train, val, test


def to_world(traj: torch.Tensor, rot: torch.Tensor, origin: torch.Tensor) -> torch.Tensor:
    """Agent-frame positions (B, ..., 2) back to world-frame metres: origin + R^T p."""
    flat = traj.reshape(len(traj), -1, 2)
    world = torch.einsum("bji,bpj->bpi", rot, flat) + origin[:, None]
    return world.reshape(traj.shape)


def _rotate_pairs(rot: torch.Tensor, values: torch.Tensor) -> torch.Tensor:
    pairs = values.reshape(*values.shape[:-1], -1, 2)
    return torch.einsum("bij,btkj->btki", rot, pairs).reshape(values.shape)


def augment(batch: Batch, step_deg: int, generator: torch.Generator) -> Batch:
    """CFTP's rotation augmentation by a random multiple of ``step_deg`` degrees.

    Rotating a scene about its origin before heading normalisation is undone exactly for
    heading-normalised agents, so only the others are rotated (inputs, target and frame).
    """
    if step_deg == 0:
        return batch
    steps = torch.randint(0, math.ceil(360 / step_deg), (len(batch),), generator=generator)
    steps = steps.to(batch.first.device)  # drawn on the CPU, whatever the batch's device
    angle = torch.deg2rad(steps * float(step_deg)) * (~batch.heading_fixed)
    cos, sin = torch.cos(angle), torch.sin(angle)
    r = torch.stack([torch.stack([cos, -sin], -1), torch.stack([sin, cos], -1)], -2)  # (B, 2, 2)
    return dataclasses.replace(
        batch,
        x_hist=_rotate_pairs(r, batch.x_hist),
        x_nbr=_rotate_pairs(r, batch.x_nbr),
        y=_rotate_pairs(r, batch.y),
        rot=r @ batch.rot,
    )


def batches(data: Batch, batch_size: int) -> Iterator[Batch]:
    """Consecutive batches in order, the last one possibly smaller (for inference)."""
    for start in range(0, len(data), batch_size):
        yield data.select(slice(start, start + batch_size))
