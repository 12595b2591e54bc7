"""Tables from metrics files: the fold summary, Tables I–III and Fig. 2 (DESIGN §3, §6)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pandas as pd
import torch

from amend.config import FOLDS
from amend.io import Errors
from amend.metrics import (
    TOP_PERCENTS,
    aggregate_folds,
    bootstrap_tails,
    percentile_interval,
    relative,
    tail_table,
)

ROWS = tuple(f"top{p}" for p in TOP_PERCENTS) + ("all", "var97")
METHOD_NAMES = {
    "trajectron": "Traj++ (CVAE)",
    "ewta": "Traj++ EWTA",
    "contrastive": "Contrastive (CFTP)",
    "fend": "FEND (re-implemented)",
    "amend": "AMEND",
    "amend_router": "AMEND, router",
    "amend_cluster": "AMEND, cluster-based routing (eq. 3)",
    "amend_random": "AMEND, random routing",
    "amend_oracle": "AMEND, oracle routing (upper bound)",
}
TABLE1_METHODS = (
    "trajectron",
    "ewta",
    "contrastive",
    "fend",
    "amend",
)  # the variants are Table II's rows
ROUTING = "routing_accuracy"  # the Table III block of a fold's metrics: {selection: {ade, fde}}
# DESIGN §6: the paper's Table I, 5-fold average as published, (minADE20, minFDE20).
PAPER_TABLE1 = {
    "Traj++ (CVAE)": {"top1": (0.58, 1.23), "top3": (0.65, 1.42), "all": (0.21, 0.41),
                      "var97": (0.78, 1.97)},
    "Traj++ EWTA": {"top1": (0.45, 0.89), "top3": (0.47, 0.99), "top5": (0.43, 0.89),
                    "all": (0.18, 0.32), "var97": (0.55, 1.18)},
    "Contrastive (CFTP)": {"top1": (0.45, 0.81), "top3": (0.48, 0.99), "top5": (0.44, 0.88),
                    "all": (0.18, 0.32), "var97": (0.56, 1.18)},
    "FEND": {"top1": (0.38, 0.74), "top3": (0.40, 0.85), "top5": (0.37, 0.76),
             "all": (0.17, 0.32)},
    "AMEND": {"top1": (0.43, 0.75), "top3": (0.48, 0.91), "top5": (0.43, 0.80),
              "all": (0.18, 0.31), "var97": (0.55, 1.11)},
}  # fmt: skip
# DESIGN §6: the paper's Table II variants and Table III routing accuracy (ADE, FDE).
PAPER_TABLE2 = {
    "AMEND (latent clustering, router)": PAPER_TABLE1["AMEND"],
    "clustering on trajectory endpoints": {"top1": (0.45, 0.81), "top3": (0.50, 0.99),
        "top5": (0.44, 0.87), "all": (0.18, 0.31), "var97": (0.57, 1.21)},
    "cluster-based routing": {"top1": (0.42, 0.85), "top3": (0.47, 0.94),
        "top5": (0.42, 0.82), "all": (0.18, 0.30), "var97": (0.57, 1.13)},
}  # fmt: skip
PAPER_TABLE3 = {"random": (0.33, 0.33), "cluster": (0.38, 0.36), "router": (0.39, 0.37)}
SELECTIONS = ("router", "cluster", "random", "oracle")


def methods(fold_metrics: dict) -> list[str]:
    """The method blocks of a fold's metrics (routing accuracy aggregates the same way)."""
    return [key for key in fold_metrics if key != "n_test"]


def merge_fold(files: dict[str, dict]) -> dict:
    """One fold's metrics files ({path: payload}, one per stage: ewta.json, amend.json) as
    one mapping."""
    merged: dict = {}
    for path, payload in sorted(files.items()):
        if "n_test" in merged and payload["n_test"] != merged["n_test"]:
            raise ValueError(
                f"{path}: n_test {payload['n_test']} differs from "
                f"{merged['n_test']} in the fold's other files"
            )
        clash = set(methods(payload)) & set(methods(merged))
        if clash:
            raise ValueError(f"{path}: methods {sorted(clash)} twice")
        merged.update(payload)
    return merged


def flat_metrics(payload: dict, prefix: str = "") -> dict[str, float]:
    """Nested metrics ``{"ewta": {"all": {"ade": x}}}`` as ``{"ewta.all.ade": x}``."""
    flat: dict[str, float] = {}
    for key, value in payload.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flat_metrics(value, f"{name}."))
        else:
            flat[name] = float(value)
    return flat


def summarise(per_fold: dict[str, dict], derivative: str, setup: dict | None = None) -> dict:
    """``metrics/summary.json``: plain and weighted 5-fold means per method.

    setup: the AMEND parameters of the run (cluster basis, C, α, routing), kept so that
    tables built from several experiments can say which number comes from which.
    """
    n_test = {fold: metrics["n_test"] for fold, metrics in per_fold.items()}
    summary: dict = {"mean": {}, "weighted": {}, "n_test": n_test}
    # a method missing from a fold (a partial run) has no 5-fold figure
    common = set.intersection(*(set(methods(metrics)) for metrics in per_fold.values()))
    for method in [m for m in methods(next(iter(per_fold.values()))) if m in common]:
        blocks = {fold: metrics[method] for fold, metrics in per_fold.items()}
        for scope, block in aggregate_folds(blocks, n_test).items():
            summary[scope][method] = block
    summary["protocol"] = {"derivative": derivative, "leaking": derivative == "central"}
    summary["setup"] = setup or {}
    return summary


def _pair(metrics: dict[str, float]) -> str:
    return f"{metrics['ade']:.2f}/{metrics['fde']:.2f}"


def _paper_block(rows: dict[str, tuple[float, float]]) -> dict[str, dict[str, float]]:
    return {row: {"ade": ade, "fde": fde} for row, (ade, fde) in rows.items()}


def _cells(block: dict) -> dict[str, str]:
    cells = {row: _pair(block[row]) if row in block else "–" for row in ROWS}
    if "all" in block and all(f"top{p}" in block for p in TOP_PERCENTS):
        rel = relative(block)
        cells.update({f"rel_{k}": f"{v['ade']:.1f}/{v['fde']:.1f}" for k, v in rel.items()})
    return cells


def table1(per_fold: dict[str, dict], summary: dict) -> pd.DataFrame:
    """Per fold, plain and weighted 5-fold mean, and the paper's rows, as 'ADE/FDE' cells."""
    records = []
    for fold, metrics in per_fold.items():
        for method in TABLE1_METHODS:
            if method in metrics:
                records.append({"scope": fold, "method": method, **_cells(metrics[method])})
    for scope in ("mean", "weighted"):
        for method in TABLE1_METHODS:
            if method in summary[scope]:
                block = summary[scope][method]
                records.append({"scope": f"5-fold {scope}", "method": method, **_cells(block)})
    for name, rows in PAPER_TABLE1.items():
        records.append({"scope": "paper (5-fold)", "method": name, **_cells(_paper_block(rows))})
    table = pd.DataFrame.from_records(records)
    table["method"] = table["method"].map(lambda m: METHOD_NAMES.get(m, m))
    return table.fillna("–")


def protocol_label(summary: dict) -> str:
    if summary["protocol"]["leaking"]:
        return "LEGACY protocol (data.derivative=central): inputs LEAK the first future position"
    return "leak-free protocol (data.derivative=backward)"


def markdown(table: pd.DataFrame) -> str:
    columns = list(table.columns)
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in table.to_numpy()]
    return "\n".join(lines) + "\n"


def _fold_sources(fold: str, sources: dict[str, str]) -> str:
    """'eth from `a`', or 'eth: ewta, amend from `a`, trajectron from `b`' ({method: name})."""
    names = list(dict.fromkeys(sources.values()))
    if len(names) == 1:
        return f"{fold} from `{names[0]}`"
    parts = (
        f"{', '.join(m for m, n in sources.items() if n == name)} from `{name}`" for name in names
    )
    return f"{fold}: " + ", ".join(parts)


def _title_origin(
    title: str, sources: dict[str, dict[str, str]] | None, files: str = "*.json"
) -> tuple[str, str]:
    """A page's title and the ``files`` it comes from: this run's, or with ``sources``
    ({fold: {method: archived experiment}}) the legacy protocol's archived experiments'."""
    if sources is None:
        return title, f"`metrics/folds/<fold>/{files}`"
    found = ", ".join(_fold_sources(fold, methods) for fold, methods in sources.items())
    return (
        f"{title} (LEGACY protocol, LEAKING)",
        f"the archived experiments' `reports/experiments/<name>/folds/<fold>/{files}` ({found})",
    )


def table1_markdown(
    table: pd.DataFrame, summary: dict, sources: dict[str, dict[str, str]] | None = None
) -> str:
    """Table I's page; ``sources`` ({fold: {method: archived experiment}}) for the legacy protocol's
    table, assembled from archived experiments (``legacy_folds``)."""
    protocol = summary["protocol"]["derivative"]
    title, origin = _title_origin("Table I: long-tail minADE20/minFDE20 (m) on ETH-UCY", sources)
    header = (
        f"# {title}\n\n"
        f"Protocol: {protocol_label(summary)}. Generated by the `report` stage from {origin} "
        f"(derivative={protocol}). Top k% by the Kalman difficulty; rel = Top k% / All. "
        "eth's Top 1% holds only 3 samples, so single-fold tail figures are noisy. "
        "`5-fold mean` is comparable with the paper's figures; `5-fold weighted` weights "
        "folds by their test samples (univ holds 71%).\n\n"
    )
    return header + markdown(table)


class Legacy(NamedTuple):
    """The legacy protocol's Table I folds (``legacy_folds``): {fold: merged metrics},
    {fold: {Table I method: experiment}}, both in ``FOLDS`` order, and their summary (None
    while no leaking experiment is archived)."""

    per_fold: dict[str, dict]
    sources: dict[str, dict[str, str]]
    summary: dict | None


def legacy_folds(runs: dict[str, dict]) -> Legacy:
    """The legacy protocol's Table I folds, assembled from the leaking archived experiments.

    runs: {name: {"summary": summary.json, "folds": {fold: merged metrics}}}. A method of a
    fold that several leaking experiments ran comes from the last in name order, so ``make
    legacy FOLD=eth`` (``legacy-central-eth``) replaces the methods of eth that an all-fold
    ``legacy-central`` ran, and a fold's parts may come from several experiments (``make
    legacy FOLD=eth TARGETS=...``).
    """
    per_fold, sources = {}, {}
    for name in sorted(runs):
        if runs[name]["summary"]["protocol"]["leaking"]:
            for fold, metrics in runs[name]["folds"].items():
                merged = per_fold.setdefault(fold, {})
                if merged.get("n_test", metrics["n_test"]) != metrics["n_test"]:
                    raise ValueError(
                        f"experiment {name}: {fold} has {metrics['n_test']} test samples, "
                        f"{merged['n_test']} in the leaking experiments before it"
                    )
                merged.update(metrics)
                shown = [m for m in TABLE1_METHODS if m in metrics]
                sources.setdefault(fold, {}).update(dict.fromkeys(shown, name))
    folds = [fold for fold in FOLDS if fold in per_fold]
    per_fold = {fold: per_fold[fold] for fold in folds}
    summary = summarise(per_fold, "central") if per_fold else None
    return Legacy(per_fold, {fold: sources[fold] for fold in folds}, summary)


def _no_legacy_page(page: str, missing: str) -> str:
    """A legacy protocol's page while no leaking ``missing`` is archived."""
    return (
        f"# {page} (LEGACY protocol, LEAKING)\n\n"
        f"No leaking {missing} archived yet: `make legacy [FOLD=<fold>]`.\n"
    )


def legacy_table1_markdown(legacy: Legacy) -> str:
    """reports/table1_legacy.md: Table I of the legacy protocol."""
    if legacy.summary is None:
        return _no_legacy_page("Table I", "experiment")
    return table1_markdown(table1(legacy.per_fold, legacy.summary), legacy.summary, legacy.sources)


def _amend_sources(legacy: Legacy) -> dict[str, dict[str, str]]:
    """{fold: {"amend": experiment}} for the legacy folds that have AMEND."""
    return {fold: {"amend": m["amend"]} for fold, m in legacy.sources.items() if "amend" in m}


def legacy_table3_markdown(legacy: Legacy) -> str:
    """reports/table3_legacy.md: Table III of the legacy protocol, from the leaking
    experiments that supply AMEND, whose metrics hold the routing accuracy."""
    amend = _amend_sources(legacy)
    if not amend:
        return _no_legacy_page("Table III", "experiment with AMEND")
    return table3_markdown(table3(legacy.per_fold, legacy.summary), legacy.summary, amend)


def protocols_table(summary: dict, legacy: Legacy) -> pd.DataFrame:
    """Table I's plain 5-fold means side by side, per method: the paper's, the leaking
    experiments' (``legacy``) and this run's; a source without the method is left out. The
    paper's rows keep its names (its FEND is the published model, ours a re-implementation)."""
    paper = {_method_key(name): (name, rows) for name, rows in PAPER_TABLE1.items()}
    runs = {
        "legacy experiments, LEGACY (leaks)": legacy.summary["mean"] if legacy.summary else {},
        f"this run, {_setup_columns(summary)['protocol']}": summary["mean"],
    }
    records = []
    for method in TABLE1_METHODS:
        if method in paper:
            name, rows = paper[method]
            records.append({"method": name, "source": "paper", **_cells(_paper_block(rows))})
        records += [
            {"method": METHOD_NAMES[method], "source": source, **_cells(blocks[method])}
            for source, blocks in runs.items()
            if method in blocks
        ]
    return pd.DataFrame.from_records(records).fillna("–")


def _method_key(paper_name: str) -> str:
    """The method of a row of the paper's Table I, whose names ours extend."""
    return next(m for m in TABLE1_METHODS if METHOD_NAMES[m].startswith(paper_name))


def protocols_markdown(table: pd.DataFrame) -> str:
    """reports/protocols.md: the two protocols and the paper, side by side."""
    return (
        "# Protocols side by side: plain 5-fold means of minADE20/minFDE20 (m)\n\n"
        "Generated by the `report` stage from the `5-fold mean` rows of this run's Table I "
        "and of the legacy protocol's (`table1_legacy.md`: its inputs LEAK the first future "
        "position, so it is shown for comparison with published figures only), beside the "
        "paper's Table I. A method missing from a protocol's five folds has no row there. "
        "rel = Top k% / All.\n\n"
    ) + markdown(table)


def legacy_table2_markdown(legacy: Legacy, runs: dict[str, dict]) -> str:
    """reports/table2_legacy.md: Table II of the legacy protocol: AMEND and its routing rows
    over the folds whose leaking experiments supply AMEND, with the setup those experiments
    share (``–`` where they differ). runs: as for ``legacy_folds``."""
    amend = _amend_sources(legacy)
    if not amend:
        return _no_legacy_page("Table II", "experiment with AMEND")
    setups = [runs[source["amend"]]["summary"].get("setup", {}) for source in amend.values()]
    shared = {k: v for k, v in setups[0].items() if all(s.get(k) == v for s in setups)}
    summary = summarise({fold: legacy.per_fold[fold] for fold in amend}, "central", shared)
    return table2_markdown(table2({"legacy experiments": summary}), summary, amend)


def legacy_fig2_source(legacy: Legacy, preferred: str) -> tuple[str, str] | None:
    """(fold, experiment) of the legacy protocol's Fig. 2: the leaking experiment that
    supplies AMEND of ``preferred`` (else of the first fold, in ``FOLDS`` order, that has
    it), whose ``expert_cluster/<fold>.csv`` its own evaluate stage wrote. None if none."""
    sources = legacy.sources
    folds = sorted((f for f in sources if "amend" in sources[f]), key=lambda f: f != preferred)
    return (folds[0], sources[folds[0]]["amend"]) if folds else None


SETUP_KEYS = (
    "seed", "cluster.basis", "cluster.n_clusters", "expert.alpha", "expert.init", "route.method"
)  # fmt: skip


def _setup_columns(summary: dict) -> dict[str, str]:
    # archived runs before AMEND have no setup; runs archived before the seed was
    # recorded all ran with the default seed 0
    setup = {"seed": 0, **summary.get("setup", {})}
    return {
        "protocol": "LEGACY (leaks)" if summary["protocol"]["leaking"] else "leak-free",
        "folds": "all 5" if set(summary["n_test"]) == set(FOLDS) else "+".join(summary["n_test"]),
        **{key: str(setup.get(key, "–")) for key in SETUP_KEYS},
    }


def table2(runs: dict[str, dict]) -> pd.DataFrame:
    """AMEND variants, plain mean over each run's folds: a row per run, and the routing
    rows of the first run with this workspace's setup.

    runs: {source: summary}; the first is this workspace's run, the others archived
    experiments (``reports/experiments/<name>/summary.json``), named in the source column.
    When this run has no AMEND figure over all its folds (AMEND ran on some folds only),
    the routing rows come from an archived run with the same setup.
    """
    records = []
    for source, summary in runs.items():
        if "amend" in summary["mean"]:
            row = {"source": source, "rows": "AMEND", **_setup_columns(summary)}
            records.append({**row, **_cells(summary["mean"]["amend"])})
    # routing rows: the first run with AMEND and this run's setup, whatever its folds
    setup = _setup_columns(next(iter(runs.values())))
    setup.pop("folds")
    for source, summary in runs.items():
        columns = _setup_columns(summary)
        if "amend" in summary["mean"] and setup.items() <= columns.items():
            for method in (f"amend_{selection}" for selection in SELECTIONS):
                if method in summary["mean"]:
                    row = {"source": source, "rows": METHOD_NAMES[method], **columns}
                    records.append({**row, **_cells(summary["mean"][method])})
            break
    for name, rows in PAPER_TABLE2.items():
        records.append({"source": "paper (5-fold)", "rows": name, **_cells(_paper_block(rows))})
    return pd.DataFrame.from_records(records).fillna("–")


def table3(per_fold: dict[str, dict], summary: dict) -> pd.DataFrame:
    """Routing accuracy (ADE-best / FDE-best) per fold, 5-fold means, and the paper's."""
    records = []
    scopes = {fold: metrics.get(ROUTING) for fold, metrics in per_fold.items()}
    scopes.update({f"5-fold {s}": summary[s].get(ROUTING) for s in ("mean", "weighted")})
    for scope, block in scopes.items():
        if block is not None:
            records.append({"scope": scope, **{k: _pair(v) for k, v in block.items()}})
    paper = {k: _pair(v) for k, v in _paper_block(PAPER_TABLE3).items()}
    records.append({"scope": "paper (average)", **paper})
    return pd.DataFrame.from_records(records).fillna("–")


def table2_markdown(
    table: pd.DataFrame, summary: dict, sources: dict[str, dict[str, str]] | None = None
) -> str:
    """Table II's page; ``sources`` as for ``table1_markdown``."""
    title, origin = _title_origin(
        "Table II: AMEND variants, plain mean of minADE20/minFDE20 (m) over `folds`", sources
    )
    label = protocol_label(summary)
    if sources is None:
        about = (
            f"This run: {label}. `source` names the run each row comes from: this "
            "workspace's `dvc repro`, or an archived DVC experiment whose summary is in "
            "`reports/experiments/<name>/`."
        )
    else:
        about = f"Protocol: {label}. Generated by the `report` stage from {origin}."
    return (
        f"# {title}\n\n{about} The routing rows share the experts of the AMEND row of "
        "their `source`; only the selection differs (oracle = best expert per sample, an "
        "upper bound).\n\n"
    ) + markdown(table)


def table3_markdown(
    table: pd.DataFrame, summary: dict, sources: dict[str, dict[str, str]] | None = None
) -> str:
    """Table III's page; ``sources`` as for ``table1_markdown``."""
    title, origin = _title_origin(
        "Table III: routing accuracy (ADE-best / FDE-best) on the test split", sources
    )
    return (
        f"# {title}\n\n"
        f"Protocol: {protocol_label(summary)}. Generated by the `report` stage from {origin}. "
        "Fraction of test samples whose selected "
        "expert has the lowest minADE (left) and minFDE (right) among the experts; a tie "
        "with the best counts as correct.\n\n"
    ) + markdown(table)


BOOTSTRAP_RESAMPLES = 1000
INTERVAL_ROWS = ("top1", "top3", "top5", "all")
REFERENCE = "ewta"  # the paired differences of reports/intervals.md are against EWTA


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


def interval_scopes(per_fold: dict[str, tuple], seed: int) -> dict[str, tuple[dict, dict]]:
    """Per fold and for the plain mean over folds: (estimates, bootstrap replicates) of
    every method's All and Top k % minADE/minFDE, for ``interval_table``.

    per_fold: {fold: (difficulty, errors)}. Each fold is resampled on its own; a replicate
    of the mean is the mean of the folds' replicates (methods present in every fold).
    Estimates are the figures on the test set itself.
    """
    scopes = {}
    for i, (fold, (difficulty, errors)) in enumerate(per_fold.items()):
        estimate = {m: tail_table(*e, difficulty) for m, e in errors.items()}
        scopes[fold] = estimate, bootstrap_tails(errors, difficulty, BOOTSTRAP_RESAMPLES, seed + i)
    if len(per_fold) > 1:
        common = set.intersection(*(set(errors) for _, errors in per_fold.values()))
        estimates, replicates = zip(*scopes.values(), strict=True)
        scopes["mean of folds"] = _mean_of(estimates, common), _mean_of(replicates, common)
    return scopes


def _mean_of(blocks: tuple[dict, ...], methods: set[str]) -> dict:
    """{method: {row: {ade, fde}}} averaged over ``blocks`` (floats or replicate tensors)."""
    return {
        method: {
            row: {m: sum(b[method][row][m] for b in blocks) / len(blocks) for m in ("ade", "fde")}
            for row in INTERVAL_ROWS
        }
        for method in methods
    }


def interval_table(scopes: dict[str, tuple[dict, dict]], metric: str) -> pd.DataFrame:
    """95 % bootstrap intervals of the Table I methods' All and Top k % ``metric`` in each
    scope of ``interval_scopes``, with each method's paired difference to EWTA.
    Cells: the estimate, then the interval."""
    records = []
    for scope, (estimate, replicates) in scopes.items():
        ranked = [m for m in TABLE1_METHODS if m in replicates]
        for method in ranked:
            cells = {
                row: _interval_cell(estimate[method][row][metric], replicates[method][row][metric])
                for row in INTERVAL_ROWS
            }
            records.append({"scope": scope, "method": METHOD_NAMES[method], **cells})
        if REFERENCE not in replicates:
            continue
        for method in (m for m in ranked if m != REFERENCE):
            cells = {
                row: _interval_cell(
                    estimate[method][row][metric] - estimate[REFERENCE][row][metric],
                    replicates[method][row][metric] - replicates[REFERENCE][row][metric],
                    signed=True,
                )
                for row in INTERVAL_ROWS
            }
            label = f"{METHOD_NAMES[method]} − {METHOD_NAMES[REFERENCE]}"
            records.append({"scope": scope, "method": label, **cells})
    return pd.DataFrame.from_records(records)


def interval_tables(scopes: dict[str, tuple[dict, dict]]) -> dict[str, pd.DataFrame]:
    """The minFDE and minADE ``interval_table`` of one bootstrap (``interval_scopes``)."""
    return {f"min{m.upper()}20 (m)": interval_table(scopes, m) for m in ("fde", "ade")}


def intervals_markdown(
    tables: dict[str, pd.DataFrame], summary: dict, sources: dict[str, dict[str, str]] | None = None
) -> str:
    """``reports/intervals.md``: the FDE and ADE interval tables of ``interval_table``;
    ``sources`` as for ``table1_markdown``."""
    title, origin = _title_origin(
        "Bootstrap 95 % intervals over test samples, minFDE20 / minADE20 (m)", sources, "*.npz"
    )
    header = (
        f"# {title}\n\n"
        f"Protocol: {protocol_label(summary)}. Generated by the `report` stage from the "
        f"per-sample errors of {origin}: "
        f"{BOOTSTRAP_RESAMPLES} resamples of each fold's test samples with replacement, "
        "each resample's Top k % chosen again by its own Kalman difficulty; percentile "
        "intervals. Cells: the test-set figure [2.5 %, 97.5 %]. `A − EWTA` rows are paired "
        "(the same resamples for both methods): an interval that excludes 0 is a "
        "difference the test samples resolve. These intervals cover the test sample only, "
        "not training noise: `reports/seeds.md` has the spread over seeds (of the leak-free "
        "protocol).\n"
    )
    sections = [
        f"\n## {metric}\n\n{markdown(table) if len(table) else 'No fold has per-sample errors.'}\n"
        for metric, table in tables.items()
    ]
    return header + "".join(sections)


def legacy_errors(files: dict[str, dict[str, dict]]) -> tuple[dict, dict[str, dict[str, str]]]:
    """The legacy protocol's per-sample errors, each method of each fold from the last
    leaking experiment in name order that has it, as ``legacy_folds`` takes the metrics.

    files: {leaking experiment: {fold: {path: (difficulty, errors)}}}. Returns
    {fold: (difficulty, errors)} and {fold: {method: experiment}}, in ``FOLDS`` order.
    """
    merged: dict[str, dict] = {}
    sources: dict[str, dict[str, str]] = {}
    for name in sorted(files):
        for fold, fold_files in files[name].items():
            merged.setdefault(fold, {}).update(fold_files)
            for _, errors in fold_files.values():
                shown = [m for m in TABLE1_METHODS if m in errors]
                sources.setdefault(fold, {}).update(dict.fromkeys(shown, name))
    folds = [fold for fold in FOLDS if merged.get(fold)]
    return {fold: merge_errors(merged[fold]) for fold in folds}, {f: sources[f] for f in folds}


def legacy_intervals_markdown(legacy: Legacy, files: dict[str, dict], seed: int) -> str:
    """reports/intervals_legacy.md: the intervals of the legacy protocol's per-sample errors
    (``legacy_errors`` of ``files``). The mean of folds only when every fold has errors: a
    mean over some folds is not the 5-fold mean."""
    errors, sources = legacy_errors(files)
    if not errors:
        return _no_legacy_page("Bootstrap 95 % intervals", "experiment with per-sample errors")
    scopes = interval_scopes(errors, seed)
    if set(errors) != set(FOLDS):
        scopes.pop("mean of folds", None)
    return intervals_markdown(interval_tables(scopes), legacy.summary, sources)


def _number(value: float, signed: bool) -> str:
    """``value`` to 2 decimals; ``signed``: with its sign, one that rounds to zero as +0.00."""
    return f"{round(float(value), 2) + 0.0:{'+' if signed else ''}.2f}"


def _interval_cell(estimate: float, replicates: torch.Tensor, signed: bool = False) -> str:
    low, high = percentile_interval(replicates)
    return f"{_number(estimate, signed)} [{_number(low, signed)}, {_number(high, signed)}]"


TIMED_STAGES = {  # stage: its learning curves under plots/, {fold} and {method} filled in
    "pretrain": "pretrain/{fold}.csv",
    "experts": "experts/{fold}/expert*.csv",
    "router": "router/{fold}.csv",
    "baseline@{method}": "baseline/{fold}/{method}.csv",
    "fend-autoencoder": "fend/{fold}/autoencoder.csv",
    "fend": "fend/{fold}/fend.csv",
}
AMEND_PART = ("pretrain", "experts", "router")


def training_minutes(curves: dict[tuple[str, str], list[pd.DataFrame]]) -> pd.DataFrame:
    """Minutes of training per stage (rows) and fold (columns): the sum of a learning
    curve's epoch seconds; the C experts train side by side, so theirs is the longest.

    curves: {(stage, fold): the stage's learning curves on the fold}. Adds the AMEND part
    (pretrain + experts + router, where a fold has all three) and the sum over folds.
    """
    minutes = {
        key: max(curve["seconds"].sum() for curve in stage_curves) / 60
        for key, stage_curves in curves.items()
        if stage_curves
    }
    table = pd.Series(minutes).unstack()  # (stage, fold) -> stage rows, fold columns
    folds = [fold for fold in FOLDS if fold in table.columns]
    others = sorted(set(table.index) - set(AMEND_PART))
    stages = [stage for stage in AMEND_PART if stage in table.index] + others
    table = table.reindex(index=stages, columns=folds)
    if set(AMEND_PART) <= set(table.index):
        table.loc["AMEND part"] = table.loc[list(AMEND_PART)].sum(min_count=len(AMEND_PART))
    table["sum of folds"] = table.sum(axis=1)
    return table


def timings_markdown(table: pd.DataFrame) -> str:
    cells = table.map(lambda v: "–" if pd.isna(v) else f"{v:.1f}").reset_index(names="stage")
    return (
        "# Training wall time (minutes) on the 2-core machine\n\n"
        "Generated by the `report` stage from the learning curves in `plots/`: the sum of "
        "each stage's epoch seconds (training and validation; the test evaluation and "
        "checkpoint writing add seconds). The C experts of a fold train side by side, one "
        "thread each, so their time is the longest expert's. `AMEND part` = pretrain + "
        "experts + router. Stages that ran while other work shared the two cores are "
        "slower than they need be.\n\n"
    ) + markdown(cells)


def fde_matrix(matrix: pd.DataFrame) -> np.ndarray:
    """The evaluate stage's expert-by-cluster table as (C_expert, C_cluster) minFDE."""
    return matrix.pivot(index="expert", columns="cluster", values="fde").to_numpy()


SWEPT = {"expert.alpha": "α", "cluster.n_clusters": "C"}  # the sweeps of reports/sweeps.md
SWEEP_ROWS = ("top1", "top3", "top5", "all")


def sweep_table(runs: dict[str, dict]) -> pd.DataFrame:
    """One row per archived experiment with AMEND: setup, validation score, test tail FDE.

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
                **_setup_columns(summary),
                "val_top5": float(np.mean(scores)),
                **{f"{row}_fde": block[row]["fde"] for row in SWEEP_ROWS},
            }
        )
    return pd.DataFrame.from_records(records)


def sweep_groups(table: pd.DataFrame, key: str) -> list[pd.DataFrame]:
    """Runs that differ only in ``key`` (same folds, protocol and other setup), ≥ 2 values;
    a setup archived under several names (``seed-0-hotel``, ``alpha-0.5-hotel``) counts
    once: under the name ``make sweep`` gives a run of this key (``seed-…`` in the seed
    sweep; an archive of older code may share its setup), else under its first name."""
    if table.empty:
        return []
    sweep_name = f"{key.split('.')[-1]}-"  # make sweep: <last part of key>-<value>[-<fold>]
    named = table["experiment"].str.split().str[-1].str.startswith(sweep_name)
    table = pd.concat([table[named], table[~named]])  # drop_duplicates keeps the first
    groups = [
        g.drop_duplicates(key).sort_values(key, key=lambda s: s.astype(float))
        for _, g in table.groupby(_fixed_keys(key))
    ]
    return [g for g in groups if len(g) > 1]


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
        row: f"{_number(mean[i, 0], signed)}±{std[i, 0]:.2f}/"
        f"{_number(mean[i, 1], signed)}±{std[i, 1]:.2f}"
        for i, row in enumerate(ROWS)
    }


def _seed_records(values: dict[str, np.ndarray], seeds: str, setup: dict) -> list[dict]:
    """The rows of one seed group: each method's cells, then ``AMEND − EWTA``."""
    rows = {METHOD_NAMES[method]: _seed_cells(v) for method, v in values.items()}
    if len(values) == len(SEEDED_METHODS):
        rows["AMEND − EWTA"] = _seed_cells(values["amend"] - values["ewta"], signed=True)
    return [{"method": name, "seeds": seeds, **setup, **c} for name, c in rows.items()]


def seed_table(runs: dict[str, dict]) -> pd.DataFrame:
    """Mean ± std (over seeds, ddof 1) of each Table I cell, plain mean over folds, for
    every group of runs (this run and archived experiments: {source: summary}) that differ
    in ``seed`` only; a seed run under several names counts once (``sweep_groups``). Below
    the methods, ``AMEND − EWTA``: mean ± std over the seeds of each seed's difference.

    Single-fold groups of the same seeds and setup that cover every fold also give a
    ``5-fold mean`` group: each seed's plain mean over the folds, then mean ± std."""
    table = pd.DataFrame.from_records(
        [{"experiment": source, **_setup_columns(summary)} for source, summary in runs.items()]
    )
    records, by_fold = [], {}
    for group in sweep_groups(table, "seed"):
        summaries = [runs[source] for source in group["experiment"]]
        setup = group.iloc[0][_fixed_keys("seed")].to_dict()
        seeds = "+".join(group["seed"])
        values = {
            method: _seed_values(summaries, method)
            for method in SEEDED_METHODS
            if all(method in s["mean"] for s in summaries)
        }
        records += _seed_records(values, seeds, setup)
        if setup["folds"] in FOLDS:
            others = tuple((k, v) for k, v in setup.items() if k != "folds")
            by_fold.setdefault((seeds, others), {})[setup["folds"]] = values
    for (seeds, others), folds in by_fold.items():
        if set(folds) == set(FOLDS):
            common = [m for m in SEEDED_METHODS if all(m in v for v in folds.values())]
            mean = {m: np.mean([folds[f][m] for f in FOLDS], axis=0) for m in common}
            records += _seed_records(mean, seeds, {"folds": "5-fold mean", **dict(others)})
    return pd.DataFrame.from_records(records)


def seeds_markdown(table: pd.DataFrame) -> str:
    text = (
        "# Seeds: mean ± std over seeds of minADE20/minFDE20 (m)\n\n"
        "Generated by the `report` stage from this run and the archived experiments in "
        "`reports/experiments/<name>/` that differ from each other in `seed` only "
        "(`make seeds [FOLD=<fold>]`); each cell is the plain mean over the "
        "listed folds, then mean ± sample std over the seeds; `5-fold mean` rows join the "
        "single-fold runs of the same seeds and setup on all five folds, comparable with "
        "Table I's `5-fold mean`. `AMEND − EWTA` is the "
        "difference of the two within each seed, then mean ± std over the seeds: a tail "
        "difference smaller than its std is within the seed spread.\n\n"
    )
    return text + (markdown(table) if not table.empty else "No runs differ in seed only yet.\n")


def sweeps_markdown(table: pd.DataFrame) -> str:
    """reports/sweeps.md: each sweep's runs, the lowest validation score marked."""
    text = (
        "# Sweeps: AMEND under α and C\n\n"
        "Generated by the `report` stage from the archived experiments in "
        "`reports/experiments/<name>/` (`make experiment`). `val_top5`: validation Top 5 % "
        "minADE + minFDE of AMEND, the selection score; the test columns are minFDE20 (m), "
        "plain mean over the listed folds. ◀ marks the lowest validation score of a sweep.\n"
    )
    for key, symbol in SWEPT.items():
        groups = sweep_groups(table, key)
        text += f"\n## {symbol} (`{key}`)\n\n"
        if not groups:
            text += "No archived experiments vary it yet.\n"
        for group in groups:
            marks = np.where(group.index == group["val_top5"].idxmin(), " ◀", "")
            scores = [f"{v:.3f}{m}" for v, m in zip(group["val_top5"], marks, strict=True)]
            text += markdown(group.round(3).assign(val_top5=scores)) + "\n"
    return text
