"""Section ``expert`` (DESIGN §5.3, paper eq. 1)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from amend.config.core import Section


class ExpertConfig(Section):
    alpha: float = Field(0.5, ge=0, le=1)
    init: Literal["scratch", "pretrained"] = "scratch"


SECTION = ExpertConfig
