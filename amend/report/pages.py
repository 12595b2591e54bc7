"""Every page and figure of ``reports/``, registered once: a new page is one function and
one entry in ``PAGES`` (or ``FIGURES``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from amend.figures import expert_radar, placeholder, sweep_figure
from amend.io import read_csv
from amend.records import Index
from amend.report import beyond, studies, tables, timings
from amend.report.common import Names
from amend.report.intervals import intervals_page
from amend.report.run import Run, fold_series, merge_errors


@dataclass(frozen=True)
class Inputs:
    """What the pages read: this workspace's run and the legacy protocol's, the indexed
    experiment records ({name: ``records.load_record``}) and their index, this run's
    learning curves ({(stage, fold): curves}), the bootstrap seed and the inference
    samples/s of ``benchmarks/inference_cost.py`` ({method: samples/s}) and the rows'
    names."""

    this: Run
    legacy: Run
    records: dict[str, dict]
    index: Index
    curves: dict[tuple[str, str], list[pd.DataFrame]]
    seed: int
    costs: dict[str, float]
    names: Names

    def summaries(self, names: list[str]) -> dict[str, dict]:
        return {name: self.records[name]["summary"] for name in names}


def _legacy(page: str, builder: Callable[[Inputs, Run], str], amend: bool = False):
    """``builder`` on the legacy run, or a page saying what is missing."""

    def build(inputs: Inputs) -> str:
        legacy = inputs.legacy
        if legacy.summary is None or (amend and not legacy.table2):
            missing = "record with AMEND" if amend else "record"
            return (
                f"# {page} (LEGACY protocol, LEAKING)\n\n"
                f"No leaking {missing} in `experiments/index.yaml` yet: "
                "`make legacy FOLD=<fold>`.\n"
            )
        return builder(inputs, legacy)

    return build


def _table2_runs(inputs: Inputs) -> Run:
    recorded = inputs.summaries(inputs.index.table2)
    runs = {"this run": inputs.this.summary}
    runs |= {f"experiment {n}": s for n, s in recorded.items()} | fold_series(recorded)
    return Run(inputs.this.per_fold, inputs.this.summary, table2=runs)


def _sweeps(inputs: Inputs) -> dict[str, list[pd.DataFrame]]:
    names = sorted({n for sweep in inputs.index.sweeps.values() for n in sweep.records})
    table = studies.sweep_table({name: inputs.records[name] for name in names})
    return studies.sweep_panels(table, inputs.index.sweeps)


def _seed_groups(inputs: Inputs) -> dict[str, dict[str, dict]]:
    return {gid: inputs.summaries(names) for gid, names in inputs.index.seeds.items()}


def _seed_errors(inputs: Inputs) -> dict[str, list[tuple]]:
    """{fold: [merged errors of each seed record]} of the single-fold seed groups."""
    groups = {}
    for names in inputs.index.seeds.values():
        records = [inputs.records[name] for name in names]
        folds = {fold for r in records for fold in r["summary"]["n_test"]}
        if len(folds) == 1:
            (fold,) = folds
            groups[fold] = [merge_errors(r["errors"][fold]) for r in records]
    return groups


def _beyond_groups(inputs: Inputs) -> dict[str, list[dict]]:
    return {fold: [inputs.records[n] for n in names] for fold, names in inputs.index.beyond.items()}


COSTS_SOURCE = "`benchmarks/inference_cost.py --out metrics/inference_cost.json`"

PAGES: dict[str, Callable[[Inputs], str]] = {
    "table1.md": lambda i: tables.table1_page(i.this, i.names),
    "table1_legacy.md": _legacy("Table I", lambda i, run: tables.table1_page(run, i.names)),
    "protocols.md": lambda i: tables.protocols_page(i.this, i.legacy, i.names),
    "table2.md": lambda i: tables.table2_page(_table2_runs(i), i.names),
    "table2_legacy.md": _legacy(
        "Table II", lambda i, run: tables.table2_page(run, i.names), amend=True
    ),
    "table3.md": lambda i: tables.table3_page(i.this),
    "table3_legacy.md": _legacy("Table III", lambda i, run: tables.table3_page(run), amend=True),
    "intervals.md": lambda i: intervals_page(i.this, i.seed, i.names),
    "intervals_legacy.md": _legacy(
        "Bootstrap 95 % intervals", lambda i, run: intervals_page(run, i.seed, i.names)
    ),
    "sweeps.md": lambda i: studies.sweeps_page(_sweeps(i)),
    "seeds.md": lambda i: studies.seeds_page(studies.seed_table(_seed_groups(i), i.names)),
    "seed_oracle.md": lambda i: studies.seed_oracle_page(
        studies.seed_oracle_table(_seed_errors(i))
    ),
    "timings.md": lambda i: timings.timings_page(timings.training_minutes(i.curves)),
    "provenance.md": lambda i: studies.provenance_page(studies.provenance_table(i.records)),
    "table4.md": lambda i: beyond.table4_page(
        beyond.table4(_beyond_groups(i), i.costs, i.seed, i.names),
        beyond.choices_table(_beyond_groups(i)),
        beyond.explore_table([i.records[name] for name in i.index.explore]),
        COSTS_SOURCE,
    ),
    "router_diagnostics.md": lambda i: beyond.diagnostics_page(
        beyond.diagnostics_tables(_beyond_groups(i))
    ),
}


def fde_matrix(matrix: pd.DataFrame) -> np.ndarray:
    """The evaluate stage's expert-by-cluster table as (C_expert, C_cluster) minFDE."""
    return matrix.pivot(index="expert", columns="cluster", values="fde").to_numpy()


def fig2(run: Run) -> Figure:
    """Fig. 2 from the run's expert-cluster matrix, or a figure saying there is none."""
    if run.matrix is None:
        return placeholder("No experiment record of the legacy protocol with AMEND yet")
    fold, path = run.matrix
    if not path.exists():
        return placeholder(f"No AMEND evaluation of {fold} in this run")
    title = f"Per-expert minFDE (m) on each cluster split, {fold} test set"
    if run.sources is not None:
        record = path.parents[1].name
        title = (
            f"LEGACY protocol (LEAKING): per-expert minFDE (m),\n{fold} test set, record {record}"
        )
    return expert_radar(fde_matrix(read_csv(path)), title)


FIGURES: dict[str, Callable[[Inputs], Figure]] = {
    "fig2_radar.png": lambda i: fig2(i.this),
    "fig2_radar_legacy.png": lambda i: fig2(i.legacy),
    "sweeps.png": lambda i: sweep_figure(
        _sweeps(i), tuple(f"{row}_fde" for row in studies.SWEEP_ROWS)
    ),
}


def build(inputs: Inputs) -> tuple[dict[str, str], dict[str, Figure]]:
    """Every page's text and every figure."""
    return {name: page(inputs) for name, page in PAGES.items()}, {
        name: figure(inputs) for name, figure in FIGURES.items()
    }
