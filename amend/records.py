"""Experiment records: what the report reads of a DVC experiment, and the index grouping them.

A record ``experiments/<name>/`` holds ``record.yaml`` (the metadata: name, DVC experiment
revision, baseline commit, the params set, targets, start and end), ``summary.json``,
``folds/<fold>/<method>.json`` and ``.npz``, ``val/<fold>.json``,
``expert_cluster/<fold>.csv``, ``beyond/<fold>/`` (Table IV's choices and diagnostics) and
``plots/`` (learning curves) of the folds it ran; a
record migrated from before the exporter has ``migrated_from`` in its metadata and keeps
the ``timings.md`` page of its learning curves instead of ``plots/``.
``experiments/index.yaml`` declares which records each report page reads (``Index``);
``add_to_index`` names a new record in its groups. ``amend.export`` writes records.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError, ValidationInfo, field_validator

from amend.config.core import FOLDS
from amend.errors import InputError
from amend.io import atomic_path, load_arrays, load_errors, read_json

INDEX = "index.yaml"
METADATA = "record.yaml"


class RecordError(InputError):
    """A record or the index is missing, malformed, duplicated or unknown."""


def _unique(names: list[str], where: str) -> list[str]:
    twice = sorted({name for name in names if names.count(name) > 1})
    if twice:
        raise ValueError(f"{where}: {', '.join(twice)} listed twice")
    return names


class Sweep(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    key: str  # the swept parameter, e.g. expert.alpha
    records: list[str]

    @field_validator("records")
    @classmethod
    def _once(cls, names: list[str]) -> list[str]:
        return _unique(names, "records")


class Index(BaseModel):
    """``experiments/index.yaml``: the groups of records each report page reads."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    table2: list[str] = []  # Table II's AMEND rows beside this run's
    sweeps: dict[str, Sweep] = {}
    seeds: dict[str, list[str]] = {}  # records that differ in seed only
    legacy: dict[str, dict[str, str]] = {}  # {fold: {method: record}}
    beyond: dict[str, list[str]] = {}  # {fold: records of Table IV's stages, differing in seed}
    explore: list[str] = []  # Table IV's forms and students tried on validation before the study

    @field_validator("table2", "explore")
    @classmethod
    def _once(cls, names: list[str], info: ValidationInfo) -> list[str]:
        return _unique(names, info.field_name)

    @field_validator("seeds")
    @classmethod
    def _seeds_once(cls, groups: dict[str, list[str]]) -> dict[str, list[str]]:
        return {gid: _unique(names, f"seeds.{gid}") for gid, names in groups.items()}

    @field_validator("beyond")
    @classmethod
    def _beyond_folds(cls, folds: dict[str, list[str]]) -> dict[str, list[str]]:
        if unknown := sorted(set(folds) - set(FOLDS)):
            raise ValueError(f"unknown folds {unknown}; expected some of {list(FOLDS)}")
        return {fold: _unique(names, f"beyond.{fold}") for fold, names in folds.items()}

    @field_validator("legacy")
    @classmethod
    def _folds(cls, folds: dict[str, dict[str, str]]) -> dict[str, dict[str, str]]:
        unknown = sorted(set(folds) - set(FOLDS))
        if unknown:
            raise ValueError(f"unknown folds {unknown}; expected some of {list(FOLDS)}")
        return {fold: folds[fold] for fold in FOLDS if fold in folds}

    def names(self) -> set[str]:
        """Every record the index names."""
        names = set(self.table2) | set(self.explore)
        names.update(n for sweep in self.sweeps.values() for n in sweep.records)
        names.update(n for group in self.seeds.values() for n in group)
        names.update(n for methods in self.legacy.values() for n in methods.values())
        names.update(n for group in self.beyond.values() for n in group)
        return names


def load_index(folder: Path) -> Index:
    """The index of the records in ``folder``, checked against the folders there: a name
    without a record is missing, a record the index does not name is unknown."""
    path = folder / INDEX
    if not path.is_file():
        raise RecordError(f"{path}: no index of the experiment records")
    try:
        index = Index.model_validate(yaml.safe_load(path.read_text()) or {})
    except ValidationError as exc:
        lines = "\n  ".join(
            f"{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in exc.errors(include_url=False)
        )
        raise RecordError(f"{path}: invalid index:\n  {lines}") from None
    named = index.names()
    present = {p.name for p in folder.iterdir() if p.is_dir()}
    if missing := sorted(named - present):
        raise RecordError(f"{path}: names records with no folder in {folder}: {missing}")
    if unknown := sorted(present - named):
        raise RecordError(
            f"{path}: does not name the records {unknown}; add each to a group or delete it"
        )
    return index


def save_index(folder: Path, index: Index, header: str) -> None:
    """Write ``index`` (after the comment ``header``) to ``folder/index.yaml``."""
    body = yaml.safe_dump(index.model_dump(exclude_defaults=True), sort_keys=False, width=100)
    with atomic_path(folder / INDEX) as tmp:
        tmp.write_text(header + body)


def add_to_index(folder: Path, record: Path, groups: list[str], key: str | None) -> None:
    """Name ``record`` in each of ``groups`` of ``folder``'s index (once)."""
    path = folder / INDEX
    header = "".join(line for line in path.read_text().splitlines(True) if line.startswith("#"))
    index = Index.model_validate(yaml.safe_load(path.read_text()) or {}).model_dump()
    name = record.name
    for group in groups:
        kind, _, gid = group.partition("/")
        if kind in ("table2", "explore") and not gid:
            index[kind] += [name] if name not in index[kind] else []
        elif kind == "seeds" and gid:
            members = index["seeds"].setdefault(gid, [])
            members += [name] if name not in members else []
        elif kind == "sweeps" and gid:
            sweep = index["sweeps"].setdefault(gid, {"key": key, "records": []})
            if key is None or sweep["key"] != key:
                raise RecordError(f"--into {group}: needs --key {sweep['key'] or '<param>'}")
            sweep["records"] += [name] if name not in sweep["records"] else []
        elif kind == "beyond" and gid:
            members = index["beyond"].setdefault(gid, [])
            members += [name] if name not in members else []
        elif kind == "legacy":
            for method_file in sorted((record / "folds").glob("*/*.json")):
                index["legacy"].setdefault(method_file.parent.name, {})[method_file.stem] = name
        else:
            raise RecordError(
                f"--into {group}: expected table2, sweeps/<id>, seeds/<id>, beyond/<fold>, explore "
                "or legacy"
            )
    index["sweeps"] = {gid: Sweep(**s) for gid, s in index["sweeps"].items()}
    save_index(folder, Index(**index), header)
    load_index(folder)


def load_record(folder: Path) -> dict:
    """A record: its folder, summary, metadata, and of the folds it ran the validation
    metrics, test metrics, per-sample errors and Table IV's files ({"path", "summary",
    "meta", "val", "folds": {fold: {json path: payload}}, "errors": {fold: {npz path:
    contents}}, "beyond": {fold: {file name: payload or arrays}}})."""
    for name in ("summary.json", METADATA):
        if not (folder / name).is_file():
            raise RecordError(f"{folder}: no {name}")
    summary = read_json(folder / "summary.json")
    folds = {
        fold: {str(f): read_json(f) for f in sorted((folder / "folds" / fold).glob("*.json"))}
        for fold in summary["n_test"]
    }
    val_files = (folder / "val" / f"{fold}.json" for fold in summary["n_test"])
    errors = {
        fold: {str(f): load_errors(f) for f in sorted((folder / "folds" / fold).glob("*.npz"))}
        for fold in summary["n_test"]
    }
    beyond = {
        fold: {f.name: (read_json(f) if f.suffix == ".json" else load_arrays(f))
               for f in sorted((folder / "beyond" / fold).glob("*.*"))}
        for fold in summary["n_test"]
    }  # fmt: skip
    return {
        "path": str(folder),
        "beyond": beyond,
        "errors": errors,
        "summary": summary,
        "meta": yaml.safe_load((folder / METADATA).read_text()),
        "val": {f.stem: read_json(f) for f in val_files if f.exists()},
        "folds": folds,
    }
