"""Section ``cluster`` (DESIGN §5.2)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from amend.config.core import Section


class ClusterConfig(Section):
    basis: Literal["latent", "trajectory"] = "latent"
    n_clusters: int = Field(3, ge=1)
    n_init: int = Field(10, ge=1)


SECTION = ClusterConfig
