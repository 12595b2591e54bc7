"""The params one stage declares in ``dvc.yaml``, typed, and no other.

DVC re-runs a stage when a param it declares changes, and only then; a stage that read an
undeclared key would keep stale outputs when that key changed. So a stage reads its
params through ``StageParams``: each declared section validated whole by its module's
``SECTION`` model (imported by name, so a stage loads the config code of its own sections
alone), and every key it did not declare refused with a message naming it.
"""

from __future__ import annotations

import importlib
import importlib.util
from pathlib import Path
from types import SimpleNamespace

import yaml
from pydantic import BaseModel, RootModel

from amend.config.core import ConfigError, Top, validate

NOT_SECTIONS = ("core", "stage", "params")  # modules of amend.config that are no section


def _check_section(name: str, source: str) -> None:
    """A top-level key names a section module (looked up, not imported)."""
    if name in NOT_SECTIONS or importlib.util.find_spec(f"amend.config.{name}") is None:
        raise ConfigError(f"{source}: {name}: unknown section (no amend/config/{name}.py)")


def _section_model(name: str) -> type[BaseModel]:
    return importlib.import_module(f"amend.config.{name}").SECTION


class StageParams:
    """Attribute access to the declared part of validated params; any other key is a
    ConfigError naming the stage and the key."""

    def __init__(self, value: object, declared: dict, raw: dict, stage: str, prefix: str = ""):
        self._value, self._declared, self._raw = value, declared, raw
        self._stage, self._prefix = stage, prefix

    def __getattr__(self, key: str) -> object:
        if key.startswith("_"):
            raise AttributeError(key)
        if key not in self._declared:
            raise ConfigError(
                f"stage {self._stage} reads {self._prefix}{key}, which its params in dvc.yaml "
                "do not list: add it there, so that a change of it re-runs the stage"
            )
        return self._narrow(key)

    def __getitem__(self, key: str) -> object:
        return self.__getattr__(key)

    def _narrow(self, key: str) -> object:
        value = getattr(self._value, key) if not isinstance(self._value, dict) else self._value[key]
        declared, raw = self._declared[key], (self._raw or {}).get(key)
        if isinstance(value, RootModel):
            value = value.root
        if declared == raw or not isinstance(declared, dict):
            return value  # declared whole
        return StageParams(value, declared, raw, self._stage, f"{self._prefix}{key}.")

    def flat(self) -> dict[str, object]:
        """``{"section.key": value}`` of every declared leaf, for MLflow."""
        return _flat(self._declared, self._prefix)


def _flat(declared: dict, prefix: str) -> dict[str, object]:
    flat: dict[str, object] = {}
    for key, value in declared.items():
        if isinstance(value, dict) and value:
            flat.update(_flat(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def stage_params(stage: str, path: Path, declared: dict) -> StageParams:
    """The view of ``path`` (params.yaml) for ``stage``, whose dvc.yaml params are
    ``declared`` (as ``dvc.api.params_show(stages=...)`` gives them); every top-level key of
    the file must be a section, and each declared section is valid."""
    source = str(path)
    raw = yaml.safe_load(path.read_text()) or {}
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: expected a mapping of sections, got {type(raw).__name__}")
    top_keys = set(Top.model_fields)
    for key in raw:
        if key not in top_keys:
            _check_section(key, source)
    top = validate(Top, {k: raw[k] for k in top_keys if k in raw}, "", source)
    values = {
        key: getattr(top, key)
        if key in top_keys
        else validate(_section_model(key), raw.get(key), key, source)
        for key in declared
    }
    return StageParams(SimpleNamespace(**values), declared, raw, stage)
