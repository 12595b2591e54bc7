"""Section ``tracking``: the MLflow experiment every stage logs to. No stage declares it:
it names where runs are shown, and changes no output."""

from __future__ import annotations

from pydantic import Field

from amend.config.core import Section


class TrackingConfig(Section):
    experiment: str = Field("amend", min_length=1)


SECTION = TrackingConfig
