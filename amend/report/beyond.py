"""Table IV (methods beyond the paper) and the router diagnostics, from the records of
``experiments/index.yaml``'s ``beyond`` groups ({fold: records differing in seed only})."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pandas as pd
import torch

from amend.beyond.diagnostics import label_agreement
from amend.metrics import bootstrap_tails, percentile_interval, tail_table
from amend.report.common import Names, number, render
from amend.report.intervals import BOOTSTRAP_RESAMPLES
from amend.report.run import merge_errors

TABLE4_METHODS = (
    "ewta", "amend", "weighted", "ensemble", "seed_ensemble", "distilled", "distilled_ensemble",
    "distilled_seed_ensemble", "distilled_weighted", "soft_router",
)  # fmt: skip
TABLE4_ROWS = ("top1", "top3", "top5", "all")
TAIL_ROWS = ("top1", "top3", "top5")
LEARNERS = ("logistic", "boosting", "majority")
GOAL_RATIO, COST_LIMIT = 0.9, 1.2  # Top k % minFDE <= 0.9 x EWTA's at <= 1.2 x its cost


def _seed_errors(records: list[dict], fold: str) -> tuple[torch.Tensor, list[dict]]:
    """The fold's difficulty and each record's merged per-sample errors (same samples)."""
    merged = [merge_errors(record["errors"][fold]) for record in records]
    difficulty = merged[0][0]
    for record, (other, _) in zip(records, merged, strict=True):
        if not torch.equal(other, difficulty):
            raise ValueError(f"index beyond.{fold}: {record['path']} holds other test samples")
    return difficulty, [errors for _, errors in merged]


def _interval(delta: float, replicates: torch.Tensor) -> str:
    low, high = percentile_interval(replicates)
    return f"{number(delta, True)} [{number(low, True)}, {number(high, True)}]"


def table4(
    groups: dict[str, list[dict]], costs: dict[str, float], seed: int, names: Names
) -> pd.DataFrame:
    """Per fold, each method's test minFDE (m): mean ± std (ddof 1) over the seed records
    that hold it; the difference to EWTA over the same seeds, with its paired 95 %
    bootstrap interval (every seed's and method's errors resampled alike, each replicate
    the mean over those seeds); the Top k % ratios to EWTA, inference samples/s
    (``costs``), and the goal: every Top k % ratio <= 0.9, All not resolvably worse
    (interval reaching 0 or below), and at most 1.2 x EWTA's inference time."""
    records = []
    for fold, group in groups.items():
        difficulty, seeds = _seed_errors(group, fold)
        if any("ewta" not in errors for errors in seeds):
            raise ValueError(f"index beyond.{fold}: a record has no EWTA errors")
        tails = [{m: tail_table(*e[m], difficulty) for m in e} for e in seeds]
        boot = [bootstrap_tails(e, difficulty, BOOTSTRAP_RESAMPLES, seed) for e in seeds]
        for m in (m for m in TABLE4_METHODS if any(m in e for e in seeds)):
            mine = [i for i, e in enumerate(seeds) if m in e]
            values = {
                method: {
                    row: np.array([tails[i][method][row]["fde"] for i in mine])
                    for row in TABLE4_ROWS
                }
                for method in (m, "ewta")
            }  # (S,) over the seeds that hold m
            mean = {row: values[m][row].mean() for row in TABLE4_ROWS}
            base = {row: values["ewta"][row].mean() for row in TABLE4_ROWS}
            delta = {
                row: torch.stack(
                    [boot[i][m][row]["fde"] - boot[i]["ewta"][row]["fde"] for i in mine]
                ).mean(0)
                for row in TABLE4_ROWS
            }  # (R,) replicates of the mean paired difference over the seeds
            ratios = [mean[row] / base[row] for row in TAIL_ROWS]
            speed = costs.get(m)
            cost_ok = speed is not None and costs.get("ewta", 0) / speed <= COST_LIMIT
            all_ok = percentile_interval(delta["all"])[0] <= 0
            goal = max(ratios) <= GOAL_RATIO and all_ok and cost_ok
            records.append({
                "fold": fold, "method": names.get(m, m),
                "seeds": ", ".join(str(group[i]["summary"]["setup"]["seed"]) for i in mine),
                **{f"{row} minFDE": _spread(values[m][row], 2) for row in TABLE4_ROWS},
                **({} if m == "ewta" else {
                    f"Δ {row}": _interval(mean[row] - base[row], delta[row]) for row in TABLE4_ROWS
                }),
                "Top 1/3/5 % ÷ EWTA": "/".join(f"{r:.2f}" for r in ratios),
                "samples/s": f"{speed:.0f}" if speed is not None else "–",
                "goal": "–" if m == "ewta" else ("yes" if goal else "no"),
            })  # fmt: skip
    columns = ["fold", "method", "seeds", *(f"{row} minFDE" for row in TABLE4_ROWS)]
    columns += [f"Δ {row}" for row in TABLE4_ROWS]
    columns += ["Top 1/3/5 % ÷ EWTA", "samples/s", "goal"]
    return pd.DataFrame.from_records(records, columns=columns).fillna("–")


def table4_page(table: pd.DataFrame, costs_source: str) -> str:
    text = (
        "# Table IV: long-tail methods beyond the paper, leak-free, minFDE20 (m)\n\n"
        "Generated by the `report` stage from the experiment records of "
        "`experiments/index.yaml`'s `beyond` groups (one record per seed, the same fold; "
        "`dvc exp run -S 'beyond.folds=[<fold>]' -S seed=<s>`, see docs/beyond.md). "
        "a. `weighted`: EWTA with loss weights 1 + β × the training sample's difficulty "
        "percentile; b. `ensemble`: the C experts' C × 20 hypotheses reduced to 20 by "
        "K-means on their endpoints; c. `distilled`: one EWTA trained on its loss plus its "
        "coverage of the ensemble's 20; d. `soft_router`: AMEND with the router trained on "
        "softmax(−minFDE / τ) targets. β, τ and every best epoch are chosen on validation "
        "(Top 5 % minADE + minFDE); the test split is read once. Cells: mean ± std over the "
        "seeds; `Δ`: minus EWTA, mean over seeds, [paired 95 % bootstrap interval, "
        f"{BOOTSTRAP_RESAMPLES} resamples of the test samples]. Goal: Top 1/3/5 % ≤ "
        f"{GOAL_RATIO} × EWTA's, All not resolvably worse, ≤ {COST_LIMIT} × EWTA's inference "
        f"time. Inference samples/s: {costs_source}.\n\n"
    )
    return text + (render(table) if not table.empty else "No `beyond` groups yet.\n")


def _spread(values, digits: int) -> str:
    """mean ± sample std (ddof 1) to ``digits`` decimals; one value alone."""
    if len(values) == 1:
        return f"{values[0]:.{digits}f}"
    return f"{np.mean(values):.{digits}f}±{np.std(values, ddof=1):.{digits}f}"


def diagnostics_tables(groups: dict[str, list[dict]]) -> dict[str, pd.DataFrame]:
    """The router diagnostics of each fold's seed records: label agreement between every
    pair of seeds, the classifiers' validation accuracy on ``c_best`` against the
    majority rate (mean ± std over seeds), and the training ranking's best-to-second gap."""
    agreement, learn, gaps = [], [], []
    for fold, group in groups.items():
        files = [record["beyond"][fold] for record in group]
        n = files[0]["diagnose.json"]["n_experts"]
        labels = [f["labels.npz"] for f in files]
        seeds = [record["summary"]["setup"]["seed"] for record in group]
        for (i, a), (j, b) in combinations(zip(seeds, labels, strict=True), 2):
            shares = label_agreement(
                a["val_clusters"], a["val_c_best"], b["val_clusters"], b["val_c_best"], n
            )
            agreement.append({
                "fold": fold, "seeds": f"{i}, {j}", "clusters agree": f"{shares['cluster']:.3f}",
                "c_best agrees": f"{shares['c_best']:.3f}", "chance 1/C": f"{1 / n:.3f}",
            })  # fmt: skip
        for basis in ("latent", "past"):
            scores = [f["diagnose.json"]["learnability"][basis] for f in files]
            learn.append({"fold": fold, "features": basis, **{
                name: _spread([s[name] for s in scores], 3) for name in LEARNERS
            }})  # fmt: skip
        summaries = [f["diagnose.json"]["train_gap_m"] for f in files]
        gaps.append(
            {"fold": fold, **{k: f"{np.mean([s[k] for s in summaries]):.3f}" for k in summaries[0]}}
        )
    return {
        "agreement": pd.DataFrame.from_records(agreement),
        "learnability": pd.DataFrame.from_records(learn),
        "gap": pd.DataFrame.from_records(gaps),
    }


def diagnostics_page(tables: dict[str, pd.DataFrame]) -> str:
    if tables["gap"].empty:
        return "# Router diagnostics\n\nNo `beyond` groups in `experiments/index.yaml` yet.\n"
    return (
        "# Router diagnostics: can any router learn `c_best`?\n\n"
        "Generated by the `report` stage from the `diagnose` stage's files in the records "
        "of `experiments/index.yaml`'s `beyond` groups (one record per seed).\n\n"
        "## Label stability\n\nThe validation samples' `c_best` under two seeds' experts. "
        "The experts of two seeds are matched by the overlap of their clusters (expert c "
        "trains on cluster c; Hungarian matching of the clusters' contingency table); "
        "`clusters agree` is the share of samples in matched clusters, `c_best agrees` the "
        "share whose best expert is the matched one.\n\n"
        + render(tables["agreement"])
        + "\n## Learnability\n\nValidation accuracy on `c_best` of classifiers fitted on the "
        "training split's `c_best`: logistic regression (standardised features) and "
        "scikit-learn's histogram gradient boosting, on the pretrained latent (64) or on "
        "20 simple past-only features (last and mean observed state, the neighbours' state, "
        "a neighbour near, history length); `majority`: always the most common training "
        "label. Mean ± std over seeds.\n\n"
        + render(tables["learnability"])
        + "\n## How decisive the training ranking is\n\nThe gap (m) between the best and "
        "the second-best expert's minFDE on each training sample: quantiles, and the share "
        "of samples with a gap below 0.05, 0.1 and 0.25 m. Mean over seeds.\n\n"
        + render(tables["gap"])
    )
