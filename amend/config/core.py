"""What every section of ``params.yaml`` shares: the frozen, strict base model, the folds,
and errors that name the key and what it accepts.

Every section forbids unknown keys and checks types and ranges, so a typo in a
``dvc exp run -S`` override stops a stage before any work.
"""

from __future__ import annotations

from typing import Literal, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from amend.errors import InputError

FOLDS = ("eth", "hotel", "univ", "zara1", "zara2")
Fold = Literal["eth", "hotel", "univ", "zara1", "zara2"]


class ConfigError(InputError):
    """``params.yaml`` (or an override of it) is not a valid configuration."""


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Top(Section):
    """The two top-level values of params.yaml."""

    folds: list[Fold] = Field(default_factory=lambda: list(FOLDS), min_length=1)
    seed: int = Field(0, ge=0)


M = TypeVar("M", bound=BaseModel)


def _allowed_keys(loc: tuple, model: type[BaseModel]) -> list[str]:
    for part in loc[:-1]:
        annotation = model.model_fields[part].annotation
        if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
            return []
        model = annotation
    return sorted(model.model_fields)


def describe(error: dict, model: type[BaseModel], prefix: str = "") -> str:
    """One line naming the key (``prefix`` before the error's location) and the problem."""
    loc = tuple(error["loc"])
    key = ".".join(str(part) for part in (prefix, *loc) if part != "")
    if error["type"] == "extra_forbidden":
        allowed = ", ".join(_allowed_keys(loc, model))
        return f"{key}: unknown key; allowed keys here: {allowed}"
    if error["type"] == "value_error":  # a validator's own message names its keys
        return str(error["ctx"]["error"])
    return f"{key}: {error['msg']} (got {error['input']!r})"


def validate(model: type[M], raw: object, prefix: str, source: str) -> M:
    """``raw`` as ``model``; a ConfigError naming every bad key under ``prefix``."""
    try:
        return model.model_validate(raw if raw is not None else {})
    except ValidationError as exc:
        lines = "\n  ".join(describe(error, model, prefix) for error in exc.errors())
        raise ConfigError(f"{source}: invalid parameters:\n  {lines}") from None
