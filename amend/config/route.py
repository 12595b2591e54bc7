"""Section ``route``: which selection is the headline AMEND row (DESIGN §5.6)."""

from __future__ import annotations

from typing import Literal

from amend.config.core import Section


class RouteConfig(Section):
    method: Literal["router", "cluster"] = "router"


SECTION = RouteConfig
