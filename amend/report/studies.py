"""Studies over experiment records: the sweeps of α and C, and the spread over seeds."""

from __future__ import annotations

import numpy as np
import pandas as pd
import torch

from amend.config.core import FOLDS
from amend.metrics import tail_table
from amend.moe.ranking import best_expert
from amend.records import RecordError
from amend.report.common import (
    ROWS,
    SETUP_KEYS,
    Names,
    number,
    pair,
    render,
    setup_columns,
)

SWEPT = {"expert.alpha": "α", "cluster.n_clusters": "C"}  # the sweeps of reports/sweeps.md
SWEEP_ROWS = ("top1", "top3", "top5", "all")


def sweep_table(runs: dict[str, dict]) -> pd.DataFrame:
    """One row per experiment record with AMEND: setup, validation score, test tail FDE.

    runs: {name: {"summary": summary.json, "val": {fold: metrics/val/<fold>.json}}}.
    val_top5 is AMEND's validation Top 5 % minADE + minFDE, plain mean over the run's
    folds: the score α is chosen on. Test columns are the plain mean over the same folds.
    """
    records = []
    for name, run in runs.items():
        summary, val = run["summary"], run["val"]
        if "amend" not in summary["mean"] or not val:
            continue
        block = summary["mean"]["amend"]
        scores = [m["amend"]["top5"]["ade"] + m["amend"]["top5"]["fde"] for m in val.values()]
        records.append(
            {
                "experiment": name,
                **setup_columns(summary),
                "val_top5": float(np.mean(scores)),
                **{f"{row}_fde": block[row]["fde"] for row in SWEEP_ROWS},
            }
        )
    return pd.DataFrame.from_records(records)


def declared_group(table: pd.DataFrame, key: str, names: list[str], where: str) -> pd.DataFrame:
    """The rows of ``table`` (a column ``experiment`` and ``setup_columns``) of the records
    ``names`` that the index declares a group varying ``key``, sorted by ``key``; an error
    naming ``where`` when a record is not in ``table``, or the records differ in another
    setup column too, or two share a value of ``key``."""
    if key not in SETUP_KEYS:
        raise RecordError(f"{where}: key {key!r} is not one of {list(SETUP_KEYS)}")
    rows = table.set_index("experiment")
    if absent := [n for n in names if n not in rows.index]:
        raise RecordError(f"{where}: {absent} have no AMEND result with validation metrics")
    group = rows.loc[names].reset_index()
    varying = [k for k in _fixed_keys(key) if group[k].nunique() > 1]
    if varying:
        raise RecordError(f"{where}: its records differ in {varying} besides {key}")
    if group[key].duplicated().any():
        raise RecordError(f"{where}: two records share a value of {key}")
    return group.sort_values(key, key=lambda s: s.astype(float), ignore_index=True)


def _fixed_keys(key: str) -> list[str]:
    """The columns a sweep of ``key`` holds fixed."""
    return ["folds", "protocol", *(k for k in SETUP_KEYS if k != key)]


SEEDED_METHODS = ("ewta", "amend")  # the rows issue-level claims compare across seeds


def _seed_values(summaries: list[dict], method: str) -> np.ndarray:
    """(seeds, ROWS, ade/fde): ``method``'s plain-mean cells in each seed's summary."""
    cells = [[s["mean"][method][row] for row in ROWS] for s in summaries]
    return np.array([[[cell["ade"], cell["fde"]] for cell in seed] for seed in cells])


def _seed_cells(pairs: np.ndarray, signed: bool = False) -> dict[str, str]:
    """(seeds, ROWS, ade/fde) values as mean ± sample std cells (ddof 1) over the seeds."""
    mean, std = pairs.mean(0), pairs.std(0, ddof=1)
    return {
        row: f"{number(mean[i, 0], signed)}±{std[i, 0]:.2f}/"
        f"{number(mean[i, 1], signed)}±{std[i, 1]:.2f}"
        for i, row in enumerate(ROWS)
    }


def _seed_records(
    values: dict[str, np.ndarray], seeds: str, setup: dict, names: Names
) -> list[dict]:
    """The rows of one seed group: each method's cells, then ``AMEND − EWTA``."""
    rows = {names[method]: _seed_cells(v) for method, v in values.items()}
    if len(values) == len(SEEDED_METHODS):
        rows["AMEND − EWTA"] = _seed_cells(values["amend"] - values["ewta"], signed=True)
    return [{"method": name, "seeds": seeds, **setup, **c} for name, c in rows.items()]


def seed_table(groups: dict[str, dict[str, dict]], names: Names) -> pd.DataFrame:
    """Mean ± std (over seeds, ddof 1) of each Table I cell, plain mean over folds, for each
    seed group ({id: {source: summary}}, ``experiments/index.yaml``'s ``seeds``). Below the
    methods, ``AMEND − EWTA``: mean ± std over the seeds of each seed's difference.

    Single-fold groups of the same seeds and setup that cover every fold also give a
    ``5-fold mean`` group: each seed's plain mean over the folds, then mean ± std."""
    records, by_fold = [], {}
    for gid, runs in groups.items():
        table = pd.DataFrame.from_records(
            [{"experiment": source, **setup_columns(s)} for source, s in runs.items()]
        )
        group = declared_group(table, "seed", list(runs), f"index seeds.{gid}")
        summaries = [runs[source] for source in group["experiment"]]
        setup = group.iloc[0][_fixed_keys("seed")].to_dict()
        seeds = "+".join(group["seed"])
        values = {
            method: _seed_values(summaries, method)
            for method in SEEDED_METHODS
            if all(method in s["mean"] for s in summaries)
        }
        records += _seed_records(values, seeds, setup, names)
        if setup["folds"] in FOLDS:
            others = tuple((k, v) for k, v in setup.items() if k != "folds")
            by_fold.setdefault((seeds, others), {})[setup["folds"]] = values
    for (seeds, others), folds in by_fold.items():
        if set(folds) == set(FOLDS):
            common = [m for m in SEEDED_METHODS if all(m in v for v in folds.values())]
            mean = {m: np.mean([folds[f][m] for f in FOLDS], axis=0) for m in common}
            records += _seed_records(mean, seeds, {"folds": "5-fold mean", **dict(others)}, names)
    return pd.DataFrame.from_records(records)


def seeds_page(table: pd.DataFrame) -> str:
    text = (
        "# Seeds: mean ± std over seeds of minADE20/minFDE20 (m)\n\n"
        "Generated by the `report` stage from the experiment records "
        "`experiments/<name>/` of each seed group in `experiments/index.yaml`, which differ "
        "in `seed` only (`make seeds FOLD=<fold>`); each cell is the plain mean over the "
        "listed folds, then mean ± sample std over the seeds; `5-fold mean` rows join the "
        "single-fold runs of the same seeds and setup on all five folds, comparable with "
        "Table I's `5-fold mean`. `AMEND − EWTA` is the "
        "difference of the two within each seed, then mean ± std over the seeds: a tail "
        "difference smaller than its std is within the seed spread.\n\n"
    )
    return text + (
        render(table) if not table.empty else "No seed groups in `experiments/index.yaml` yet.\n"
    )


def sweep_panels(table: pd.DataFrame, sweeps: dict) -> dict[str, list[pd.DataFrame]]:
    """{key: its sweeps' rows (``declared_group``)} for ``SWEPT`` and every other key that
    ``sweeps`` (``experiments/index.yaml``'s, {id: Sweep}) varies."""
    panels: dict[str, list[pd.DataFrame]] = {key: [] for key in SWEPT}
    for gid, sweep in sweeps.items():
        group = declared_group(table, sweep.key, sweep.records, f"index sweeps.{gid}")
        panels.setdefault(sweep.key, []).append(group)
    return panels


def sweeps_page(panels: dict[str, list[pd.DataFrame]]) -> str:
    """reports/sweeps.md: each sweep's runs, the lowest validation score marked."""
    text = (
        "# Sweeps: AMEND under α and C\n\n"
        "Generated by the `report` stage from the experiment records `experiments/<name>/` "
        "of each sweep in `experiments/index.yaml`. `val_top5`: validation Top 5 % "
        "minADE + minFDE of AMEND, the selection score; the test columns are minFDE20 (m), "
        "plain mean over the listed folds. ◀ marks the lowest validation score of a sweep.\n"
    )
    for key, groups in panels.items():
        text += f"\n## {SWEPT.get(key, key)} (`{key}`)\n\n"
        if not groups:
            text += "No experiment records vary it yet.\n"
        for group in groups:
            marks = np.where(group.index == group["val_top5"].idxmin(), " ◀", "")
            scores = [f"{v:.3f}{m}" for v, m in zip(group["val_top5"], marks, strict=True)]
            text += render(group.round(3).assign(val_top5=scores)) + "\n"
    return text


ORACLE_ROWS = ("top1", "top3", "top5", "all")


def seed_oracle_table(groups: dict[str, list[tuple]]) -> pd.DataFrame:
    """Per fold and as the plain mean over folds: EWTA and AMEND (mean over the seeds), the
    AMEND oracle over its experts (mean over the seeds), and the seed oracle, the
    per-sample best of the seeds' EWTA backbones by the ranking rule of ``c_best``.

    groups: {fold: [(difficulty, errors) of each seed's record]}; errors hold ``ewta``,
    ``amend`` and ``amend_oracle``. Cells: minADE20/minFDE20.
    """
    blocks: dict[str, dict[str, dict]] = {}
    for fold, seeds in groups.items():
        difficulty = seeds[0][0]
        if any(not torch.equal(d, difficulty) for d, _ in seeds):
            raise ValueError(f"seed group {fold}: its records hold other test samples")
        ade = torch.stack([errors["ewta"][0] for _, errors in seeds], 1)  # (N, S)
        fde = torch.stack([errors["ewta"][1] for _, errors in seeds], 1)
        best = best_expert(ade, fde)[:, None]
        oracle = ade.gather(1, best)[:, 0], fde.gather(1, best)[:, 0]
        blocks[fold] = {
            name: _mean_block([tail_table(*e[method], difficulty) for _, e in seeds])
            for name, method in SEED_ORACLE_METHODS.items()
        }
        blocks[fold]["seed oracle (best EWTA seed per sample)"] = tail_table(*oracle, difficulty)
    if set(groups) == set(FOLDS):
        blocks["5-fold mean"] = {
            name: _mean_block([blocks[fold][name] for fold in FOLDS]) for name in blocks[FOLDS[0]]
        }
    return pd.DataFrame.from_records(
        [{"scope": scope, "method": name, **{r: pair(**block[r]) for r in ORACLE_ROWS}}
         for scope, methods in blocks.items() for name, block in methods.items()]
    )  # fmt: skip


SEED_ORACLE_METHODS = {
    "Traj++ EWTA (mean over seeds)": "ewta",
    "AMEND (mean over seeds)": "amend",
    "AMEND oracle over its experts (mean over seeds)": "amend_oracle",
}


def _mean_block(blocks: list[dict]) -> dict:
    """The mean of tail-table blocks ({row: {ade, fde}}), row by row."""
    return {
        row: {m: float(np.mean([b[row][m] for b in blocks])) for m in ("ade", "fde")}
        for row in ORACLE_ROWS
    }


def seed_oracle_page(table: pd.DataFrame) -> str:
    """reports/seed_oracle.md: how much of AMEND's oracle headroom plain seeds give."""
    text = (
        "# Seed oracle: the best of three EWTA seeds against AMEND's oracle, "
        "minADE20/minFDE20 (m)\n\n"
        "Generated by the `report` stage from the per-sample errors of the seed groups in "
        "`experiments/index.yaml` (records that differ in `seed` only). The seed oracle "
        "picks, for each test sample, the seed whose plain EWTA backbone ranks best by "
        "minADE + minFDE ranks (the rule that makes AMEND's `c_best` labels); the AMEND "
        "oracle picks the best of its C experts the same way. Both are upper bounds no "
        "router reaches. When the seed oracle matches the AMEND oracle, the oracle's "
        "headroom is variance between trained models, not specialisation of the experts.\n\n"
    )
    return text + (render(table) if not table.empty else "No seed groups yet.\n")


BEFORE_PIN = "before-pin"  # the kernels of records made before amend/kernels.py pinned them


def provenance_table(records: dict[str, dict]) -> pd.DataFrame:
    """Each record's machine (its ``record.yaml``'s, ``amend.kernels.machine``) and whether a
    rerun on another CPU gives its bits: only under pinned kernels, on an AVX2 CPU with the
    same torch."""
    rows = []
    for name, record in records.items():
        machine = record["meta"].get("machine") or {"kernels": BEFORE_PIN}
        pinned = machine["kernels"] == "pinned"
        rows.append({
            "record": name,
            "cpu": machine.get("cpu", "not recorded"),
            "torch": machine.get("torch", "not recorded"),
            "kernels": machine["kernels"],
            "bit for bit": f"yes, on any AVX2 CPU with torch {machine['torch']}" if pinned
            else "no: made before torch's kernels were pinned",
        })  # fmt: skip
    return pd.DataFrame.from_records(rows)


def provenance_page(table: pd.DataFrame) -> str:
    """reports/provenance.md: which records a rerun reproduces bit for bit."""
    return (
        "# Experiment records: machine and kernels\n\n"
        "Generated by the `report` stage from each record's `record.yaml`. A record made "
        "under pinned kernels (`amend/kernels.py`: ATen, MKL and oneDNN on AVX2) is "
        "reproduced bit for bit by a rerun on any CPU with AVX2 and the same torch; one "
        f"made before the pin (`{BEFORE_PIN}`) was computed with the CPU's own kernels, "
        "and a rerun agrees with it to rounding only.\n\n"
    ) + (render(table) if not table.empty else "No experiment records yet.\n")
