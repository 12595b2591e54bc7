"""Section ``train``: the one training loop (DESIGN §4), shared by the backbone, experts
and router; a schedule of its own is a set of changes to it (``TrainOverrides``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, ValidationError

from amend.config.core import Section, describe


class TrainConfig(Section):
    max_steps: int = Field(18000, ge=1)  # budget in optimiser steps, whatever the fold size
    batch_size: int = Field(256, ge=1)
    lr: float = Field(1e-3, gt=0)
    lr_decay: float = Field(0.99975, gt=0, le=1)  # per iteration, no floor
    clip_value: float = Field(1.0, gt=0)  # element-wise gradient clipping
    ewta_patience: int = Field(2, ge=1)  # plateau epochs before n *= 0.8
    stop_patience: int = Field(10, ge=1)  # plateau epochs at n = 1 before stopping
    eval_batch_size: int = Field(4096, ge=1)
    # where the loop trains and predicts: auto = CUDA when a device is there (results on
    # the CPU do not depend on this setting); bf16: autocast to bfloat16 on CUDA only
    device: Literal["auto", "cpu", "cuda"] = "auto"
    bf16: bool = False


SECTION = TrainConfig

TrainOverrides = dict[str, float | int]  # keys of the train section and their new values


def check_overrides(overrides: TrainOverrides, prefix: str) -> None:
    """Validate changes to the train section; errors name ``prefix``.<key>."""
    try:
        TrainConfig(**overrides)
    except ValidationError as exc:
        raise ValueError(
            "; ".join(describe(e, TrainConfig, prefix) for e in exc.errors())
        ) from None


def train_with(train: TrainConfig, overrides: TrainOverrides) -> TrainConfig:
    """The train section with a schedule's changes (validated when params were loaded)."""
    return train.model_copy(update=overrides)
