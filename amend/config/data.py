"""Section ``data`` (DESIGN §1): samples, neighbours, states and normalisation."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from amend.config.core import Section


class DataConfig(Section):
    min_history: int = Field(2, ge=2, le=8)  # observed points a train/val sample needs
    radius_m: float = Field(3.0, gt=0)  # attention radius for neighbours
    derivative: Literal["backward", "central"] = "backward"  # central = legacy, leaks
    rotate_heading: bool = True  # AMEND's heading normalisation
    heading_min_speed_mps: float = Field(0.1, ge=0)  # slower agents stay unrotated
    augment_rotation_deg: int = Field(15, ge=0, le=180)  # training-time; 0 = off


SECTION = DataConfig
