"""Section ``backbones``: what each backbone is, one entry per ``amend/models/<name>.py``.

An entry is the backbone's row name in the tables (``label``) and its own settings, which
its module's ``Settings`` checks when the model is built (``amend.models.registry``): this
section reads no model module, so the tables' names cost no stage a model's code.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, RootModel

from amend.config.core import Section


class BackboneSettings(Section):
    """A backbone's own settings: its entry less ``label``; a model module's ``Settings``
    subclasses this with the backbone's fields."""


class Entry(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True, strict=True)

    label: str = Field(min_length=1)


class BackbonesConfig(RootModel[dict[str, Entry]]):
    """{name: entry}, in the order of Table I's rows."""

    def __getitem__(self, name: str) -> Entry:
        return self.root[name]


SECTION = BackbonesConfig
