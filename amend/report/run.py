"""A protocol's results as the pages read them (``Run``): this workspace's run, or the
legacy protocol's, assembled from the experiment records ``experiments/index.yaml`` names."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import torch

from amend.config.core import FOLDS
from amend.io import Errors
from amend.records import RecordError
from amend.report.common import merge_fold, summarise

ErrorFiles = dict[str, dict[str, tuple[torch.Tensor, Errors]]]  # {fold: {path: contents}}


@dataclass(frozen=True)
class Run:
    """One protocol's results: {fold: merged metrics}, their summary (None: no fold yet),
    {fold: (difficulty, errors)}, {fold: {method: record}} (None for this workspace's
    run), Table II's {source: summary}, and Fig. 2's (fold, expert-cluster matrix path)."""

    per_fold: dict[str, dict]
    summary: dict | None
    errors: dict[str, tuple] = field(default_factory=dict)
    sources: dict[str, dict[str, str]] | None = None
    table2: dict[str, dict] = field(default_factory=dict)
    matrix: tuple[str, Path] | None = None


def merge_errors(files: dict[str, tuple[torch.Tensor, Errors]]) -> tuple:
    """One fold's per-sample error files ({path: contents}, one ``<stage>.npz`` per stage)
    as (difficulty, errors): every file must hold the same test samples in the same order;
    a method in several files is taken from the last."""
    difficulty, merged = None, {}
    for path, (file_difficulty, errors) in files.items():
        if difficulty is not None and not torch.equal(file_difficulty, difficulty):
            raise ValueError(f"{path}: other test samples than its fold's")
        difficulty = file_difficulty
        merged.update(errors)
    return difficulty, merged


def origin(run: Run, title: str, files: str = "*.json", only: str | None = None) -> tuple[str, str]:
    """A page's title and the ``files`` it comes from: this run's, or the legacy
    protocol's records (of method ``only``, if given)."""
    if run.sources is None:
        return title, f"`metrics/folds/<fold>/{files}`"
    parts = []
    for fold, methods in run.sources.items():
        shown = {m: n for m, n in methods.items() if only in (None, m)}
        names = list(dict.fromkeys(shown.values()))
        if len(names) == 1:
            parts.append(f"{fold} from `{names[0]}`")
        elif names:
            by_name = (f"{', '.join(m for m, n in shown.items() if n == name)} from `{name}`"
                       for name in names)  # fmt: skip
            parts.append(f"{fold}: " + ", ".join(by_name))
    return (
        f"{title} (LEGACY protocol, LEAKING)",
        f"the experiment records' `experiments/<name>/folds/<fold>/{files}` ({', '.join(parts)})",
    )


def fold_series(summaries: dict[str, dict]) -> dict[str, dict]:
    """The single-fold records ({name: summary}) whose names differ only in their fold and
    that together hold every fold, with one protocol and setup: each series as one summary
    of the five folds, ``{"experiments <name, its fold as <fold>>": summary}``."""
    series: dict[str, dict[str, dict]] = {}
    for name, summary in summaries.items():
        fold, *more = summary["n_test"]
        if not more and fold in name:
            series.setdefault(name.replace(fold, "<fold>"), {})[fold] = summary
    found = {}
    for pattern, by_fold in series.items():
        kinds = {json.dumps([s["protocol"], s["setup"]], sort_keys=True) for s in by_fold.values()}
        if set(by_fold) == set(FOLDS) and len(kinds) == 1:
            first = by_fold[FOLDS[0]]
            per_fold = {f: {"n_test": by_fold[f]["n_test"][f], **by_fold[f]["mean"]} for f in FOLDS}
            derivative = first["protocol"]["derivative"]
            found[f"experiments {pattern}"] = summarise(per_fold, derivative, first["setup"])
    return found


def legacy_run(records: dict[str, dict], sources: dict[str, dict[str, str]], fig2_fold: str) -> Run:
    """The legacy protocol's run: each method's metrics file and per-sample errors of each
    fold from the record ``sources`` (the index's ``legacy``: {fold: {method: record}})
    names. records: {name: ``records.load_record``}. A record of the leak-free protocol, or
    one without the fold's ``<method>.json``, is an error naming the index entry."""
    per_fold, errors = {}, {}
    for fold, methods in sources.items():
        files, error_files = {}, {}
        for method, name in methods.items():
            record, entry = records[name], f"index legacy.{fold}.{method}"
            if not record["summary"]["protocol"]["leaking"]:
                raise RecordError(f"{entry}: record {name} is of the leak-free protocol")
            found = [p for p in record["folds"].get(fold, {}) if Path(p).stem == method]
            if not found:
                raise RecordError(f"{entry}: record {name} has no folds/{fold}/{method}.json")
            files[found[0]] = record["folds"][fold][found[0]]
            error_files.update(
                (p, e) for p, e in record["errors"].get(fold, {}).items() if Path(p).stem == method
            )
        per_fold[fold] = merge_fold(files)
        if error_files:
            errors[fold] = merge_errors(error_files)
    if not per_fold:
        return Run({}, None)
    amend = {fold: m["amend"] for fold, m in sources.items() if "amend" in m}
    table2 = {}
    if amend:
        setups = [records[name]["summary"].get("setup", {}) for name in amend.values()]
        shared = {k: v for k, v in setups[0].items() if all(s.get(k) == v for s in setups)}
        table2 = {
            "legacy experiments": summarise({f: per_fold[f] for f in amend}, "central", shared)
        }
    preferred = sorted(amend, key=lambda fold: fold != fig2_fold)
    matrix = None
    if preferred:  # the record that supplies AMEND of fig2_fold, else of the first fold
        fold = preferred[0]
        matrix = fold, Path(records[amend[fold]]["path"]) / "expert_cluster" / f"{fold}.csv"
    folds = [fold for fold in FOLDS if fold in per_fold]
    return Run(
        {fold: per_fold[fold] for fold in folds},
        summarise({fold: per_fold[fold] for fold in folds}, "central"),
        errors,
        sources,
        table2,
        matrix,
    )
