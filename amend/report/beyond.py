"""Table IV (methods beyond the paper) and the router diagnostics, from the records of
``experiments/index.yaml``'s ``beyond`` groups ({fold: records differing in seed only})."""

from __future__ import annotations

from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from amend.beyond.diagnostics import label_agreement
from amend.config.core import FOLDS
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


Scores = dict[int, dict[str, dict[str, tuple[float, torch.Tensor]]]]
# one scope's {seed: {method: {row: (test minFDE, its bootstrap replicates (R,))}}}


def _fold_scores(records: list[dict], fold: str, seed: int) -> Scores:
    """Each seed record's test minFDE and its bootstrap replicates; every seed's and
    method's errors are resampled alike (``seed`` draws the resamples)."""
    difficulty, seeds = _seed_errors(records, fold)
    scores: Scores = {}
    for record, errors in zip(records, seeds, strict=True):
        if "ewta" not in errors:
            raise ValueError(f"index beyond.{fold}: {record['path']} has no EWTA errors")
        key = record["summary"]["setup"]["seed"]
        if key in scores:
            raise ValueError(f"index beyond.{fold}: two records of seed {key}")
        boot = bootstrap_tails(errors, difficulty, BOOTSTRAP_RESAMPLES, seed)
        tails = {m: tail_table(*e, difficulty) for m, e in errors.items()}
        scores[key] = {
            m: {row: (tails[m][row]["fde"], boot[m][row]["fde"]) for row in TABLE4_ROWS}
            for m in errors
        }
    return scores


def _mean_of_folds(per_fold: dict[str, Scores]) -> Scores:
    """Per seed, the plain mean over the folds of each method's minFDE and of its
    replicates (each fold resampled on its own), for the seeds and methods every fold has."""
    folds = list(per_fold.values())
    mean: Scores = {}
    for s in sorted(set.intersection(*(set(scores) for scores in folds))):
        methods = set.intersection(*(set(scores[s]) for scores in folds))
        mean[s] = {
            m: {
                row: (
                    sum(scores[s][m][row][0] for scores in folds) / len(folds),
                    sum(scores[s][m][row][1] for scores in folds) / len(folds),
                )
                for row in TABLE4_ROWS
            }
            for m in methods
        }
    return mean


def _interval(delta: float, replicates: torch.Tensor) -> str:
    low, high = percentile_interval(replicates)
    return f"{number(delta, True)} [{number(low, True)}, {number(high, True)}]"


def _row(scope: str, method: str, scores: Scores, costs: dict[str, float], names: Names) -> dict:
    """One Table IV row over the seeds of ``scores`` that hold ``method``."""
    mine = [s for s in scores if method in scores[s]]
    value = {
        m: {row: np.array([scores[s][m][row][0] for s in mine]) for row in TABLE4_ROWS}
        for m in (method, "ewta")
    }  # (S,) over the seeds that hold the method
    mean = {row: value[method][row].mean() for row in TABLE4_ROWS}
    base = {row: value["ewta"][row].mean() for row in TABLE4_ROWS}
    delta = {
        row: torch.stack(
            [scores[s][method][row][1] - scores[s]["ewta"][row][1] for s in mine]
        ).mean(0)
        for row in TABLE4_ROWS
    }  # (R,) replicates of the mean paired difference over the seeds
    ratios = [mean[row] / base[row] for row in TAIL_ROWS]
    speed = costs.get(method)
    cost_ok = speed is not None and "ewta" in costs and costs["ewta"] / speed <= COST_LIMIT
    all_ok = percentile_interval(delta["all"])[0] <= 0
    goal = max(ratios) <= GOAL_RATIO and all_ok and cost_ok
    return {
        "fold": scope, "method": names.get(method, method),
        "seeds": ", ".join(str(s) for s in mine),
        **{f"{row} minFDE": _spread(value[method][row], 2) for row in TABLE4_ROWS},
        **({} if method == "ewta" else {
            f"Δ {row}": _interval(mean[row] - base[row], delta[row]) for row in TABLE4_ROWS
        }),
        "Top 1/3/5 % ÷ EWTA": "/".join(f"{r:.2f}" for r in ratios),
        "samples/s": f"{speed:.0f}" if speed is not None else "–",
        "goal": "–" if method == "ewta" else ("yes" if goal else "no"),
    }  # fmt: skip


MEAN_SCOPE = "mean of 5 folds"


def table4(
    groups: dict[str, list[dict]], costs: dict[str, float], seed: int, names: Names
) -> pd.DataFrame:
    """Per fold, and for the plain mean over the five folds once every fold has records,
    each method's test minFDE (m): mean ± std (ddof 1) over the seeds that hold it; the
    difference to EWTA over the same seeds, with its paired 95 % bootstrap interval (each
    fold's test samples resampled, every seed's and method's errors alike; a replicate is
    the mean over the seeds, of the mean over the folds); the Top k % ratios to EWTA,
    inference samples/s (``costs``), and the goal: every Top k % ratio <= 0.9, All not
    resolvably worse (interval reaching 0 or below), and at most 1.2 x EWTA's inference
    time. The mean row of a method holds the seeds it has on every fold."""
    scopes = {
        fold: _fold_scores(groups[fold], fold, seed + i)
        for i, fold in enumerate(FOLDS)
        if fold in groups
    }
    if len(scopes) == len(FOLDS):
        scopes[MEAN_SCOPE] = _mean_of_folds(scopes)
    records = [
        _row(scope, m, scores, costs, names)
        for scope, scores in scopes.items()
        for m in TABLE4_METHODS
        if any(m in methods for methods in scores.values())
    ]
    columns = ["fold", "method", "seeds", *(f"{row} minFDE" for row in TABLE4_ROWS)]
    columns += [f"Δ {row}" for row in TABLE4_ROWS]
    columns += ["Top 1/3/5 % ÷ EWTA", "samples/s", "goal"]
    return pd.DataFrame.from_records(records, columns=columns).fillna("–")


PARAMETERS = {"percentile": "β", "top": "q %", "focal": "γ"}  # beyond.weighted.form's grid


def choices_table(groups: dict[str, list[dict]]) -> pd.DataFrame:
    """What each seed's ``weighted`` stage chose on validation: its form, the grid with
    each value's validation Top 5 % score, the chosen value and where it lies: inside the
    grid, or at an end (an end that is not 0, the plain loss, says the optimum may lie
    beyond the grid)."""
    records = []
    for fold, group in groups.items():
        for record in group:
            choice = record["beyond"][fold].get("weighted.json")
            if choice is None:
                continue
            grid = sorted(float(value) for value in choice["val_top5_score"])
            chosen = choice["chosen"]
            if len(grid) == 1:
                place = "the only value"
            elif grid[0] < chosen < grid[-1] or chosen == 0:
                place = "inside"
            else:
                place = "upper end" if chosen == grid[-1] else "lower end"
            scores = choice["val_top5_score"]
            records.append({
                "fold": fold, "seed": record["summary"]["setup"]["seed"],
                "form": choice["form"], "parameter": PARAMETERS[choice["form"]],
                "val Top 5 % score per value": ", ".join(
                    f"{value:g}: {scores[str(value)]:.3f}" for value in grid
                ),
                "chosen": f"{chosen:g}", "in the grid": place,
            })  # fmt: skip
    return pd.DataFrame.from_records(records)


def explore_table(records: list[dict]) -> pd.DataFrame:
    """The forms of ``weighted`` and the students of ``distill`` tried on validation
    before the study (``explore`` records): each one's validation Top 5 % score (a form's
    at its chosen value), and which of each stage the study keeps: the lowest score of its
    fold and seed (validation scores compare on one split alone)."""
    rows = []
    for record in records:
        seed, name = record["summary"]["setup"]["seed"], Path(record["path"]).name
        for fold, files in record["beyond"].items():
            where = {"fold": fold, "seed": seed, "record": name}
            if choice := files.get("weighted.json"):
                rows.append({
                    "stage": "weighted", "variant": f"form {choice['form']}",
                    "chosen": f"{PARAMETERS[choice['form']]} = {choice['chosen']:g}",
                    "score": choice["val_top5_score"][str(float(choice["chosen"]))], **where,
                })  # fmt: skip
            for file in sorted(f for f in files if f.startswith("distilled_")):
                student = file.removeprefix("distilled_").removesuffix(".json")
                rows.append({
                    "stage": "distill", "variant": f"student {student}", "chosen": "–",
                    "score": files[file]["val_top5_score"], **where,
                })  # fmt: skip
    table = pd.DataFrame.from_records(rows)
    if table.empty:
        return table
    lowest = table.groupby(["stage", "fold", "seed"])["score"].transform("min")
    table["kept"] = (table["score"] == lowest).map({True: "yes", False: "no"})
    table["score"] = table["score"].map(lambda score: f"{score:.3f}")
    return table.rename(columns={"score": "val Top 5 % score"})


def table4_page(
    table: pd.DataFrame, choices: pd.DataFrame, explored: pd.DataFrame, costs_source: str
) -> str:
    text = (
        "# Table IV: long-tail methods beyond the paper, leak-free, minFDE20 (m)\n\n"
        "Generated by the `report` stage from the experiment records of "
        "`experiments/index.yaml`'s `beyond` groups (one record per seed and fold; "
        "`grids/beyond.yaml`, see docs/beyond.md). a. `weighted`: EWTA with per-sample loss "
        "weights of the form kept below, its parameter chosen on validation; b. `ensemble`: "
        "the C experts' C × 20 hypotheses reduced to 20 by K-means on their endpoints, and "
        "the seed ensemble: three EWTA seeds' 60 reduced alike; c. `distilled`: one EWTA "
        "trained on its loss plus its coverage of a teacher's 20; d. `soft_router`: AMEND "
        "with the router trained on softmax(−minFDE / τ) targets. Every parameter and best "
        "epoch is chosen on validation (Top 5 % minADE + minFDE); the test split is read "
        "once. Cells: mean ± std over the seeds; `Δ`: minus EWTA, mean over seeds, [paired "
        f"95 % bootstrap interval, {BOOTSTRAP_RESAMPLES} resamples of each fold's test "
        f"samples]; `{MEAN_SCOPE}`: per seed the plain mean over the folds (the paper's "
        "aggregate), then mean ± std over the seeds that every fold holds; its interval "
        "resamples each fold on its own. Goal: Top 1/3/5 % ≤ "
        f"{GOAL_RATIO} × EWTA's, All not resolvably worse, ≤ {COST_LIMIT} × EWTA's inference "
        f"time. Inference samples/s: {costs_source}.\n\n"
    )
    text += render(table) if not table.empty else "No `beyond` groups yet.\n"
    text += (
        "\n## The forms and students tried before the study\n\n"
        "The `explore` records of `experiments/index.yaml`: `weighted` under each form and "
        "every `distill` student, validation only. Of each stage the variant with the "
        "lowest validation Top 5 % score is kept for the study (all are at EWTA's cost); "
        "the others stay out of it.\n\n"
    )
    text += render(explored) if not explored.empty else "No `explore` records yet.\n"
    text += (
        "\n## What `weighted` chose\n\nPer fold and seed of the study: the grid's "
        "validation Top 5 % scores and the chosen value. `upper end` or a `lower end` "
        "other than 0 (the plain loss) says the optimum may lie beyond the grid, which "
        "`grids/beyond.yaml` then extends for that fold and seed.\n\n"
    )
    return text + (render(choices) if not choices.empty else "No `weighted` choices yet.\n")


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
