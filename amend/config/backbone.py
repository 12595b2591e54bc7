"""Section ``backbone`` (DESIGN §4): which backbone AMEND runs over, and the sizes every
backbone shares; what each one is lives in section ``backbones``."""

from __future__ import annotations

from pydantic import Field

from amend.config.core import Section


class BackboneConfig(Section):
    name: str = Field("ewta", min_length=1)  # a key of backbones: amend/models/<name>.py
    n_hypotheses: int = Field(20, ge=1)
    dropout: float = Field(0.25, ge=0, lt=1)


SECTION = BackboneConfig
