import re

import numpy as np
import pandas as pd
import pytest
import torch

from amend.config.core import FOLDS
from amend.report.beyond import (
    MEAN_SCOPE,
    choices_table,
    diagnostics_page,
    diagnostics_tables,
    explore_table,
    table4,
    table4_page,
)
from tests.report.fixtures import NAMES

N = 200
DIFFICULTY = torch.arange(float(N))


def _record(seed: int, fold: str = "univ", scale: float = 1.0) -> dict:
    """A seed's record of ``fold``: EWTA's minFDE ``scale`` x (1 + seed) on every sample;
    ``weighted`` and ``ensemble`` 0.8 x it; ``distilled`` 0.8 x on the Top 5 % and 1.2 x
    elsewhere."""
    ewta = torch.full((N,), scale * (1.0 + seed))
    tail = DIFFICULTY >= N * 0.95
    errors = {
        "ewta": (ewta, ewta),
        "weighted": (0.8 * ewta, 0.8 * ewta),
        "ensemble": (0.8 * ewta, 0.8 * ewta),
        "distilled": (ewta, torch.where(tail, 0.8, 1.2) * ewta),
    }
    labels = np.tile([0, 1, 2], 20)
    permutation = np.array([1, 2, 0]) if seed else np.arange(3)
    learnt = {"logistic": 0.4 + 0.1 * seed, "boosting": 0.5, "majority": 0.45}
    return {
        "path": f"experiments/s{seed}",
        "summary": {"setup": {"seed": seed}},
        "errors": {fold: {"ewta.npz": (DIFFICULTY, errors)}},
        "beyond": {fold: {
            "diagnose.json": {
                "n_experts": 3,
                "learnability": {"latent": learnt, "past": learnt},
                "train_gap_m": {"q50": 0.1 + seed, "below_0.1m": 0.5},
            },
            "labels.npz": {"val_clusters": permutation[labels], "val_c_best": permutation[labels]},
            "weighted.json": {
                "form": "percentile", "chosen": [3.0, 30.0, 0.0][seed],
                "val_top5_score": {"0.0": 2.0, "3.0": 1.9 - seed, "30.0": 1.8},
            },
        }},
    }  # fmt: skip


COSTS = {"ewta": 1000.0, "weighted": 1000.0, "distilled": 1000.0, "ensemble": 300.0}


def test_table4_cells_differences_and_the_goal():
    raw = table4({"univ": [_record(0), _record(1)]}, COSTS, 0, NAMES)
    table = raw.set_index("method")
    ewta, weighted = table.loc["Traj++ EWTA"], table.loc["EWTA, weighted loss (IV a)"]
    assert ewta["top1 minFDE"] == "1.50±0.71" and ewta["goal"] == "–" and ewta["Δ all"] == "–"
    assert weighted["top1 minFDE"] == "1.20±0.57"  # 0.8 and 1.6
    assert weighted["Δ all"] == "-0.30 [-0.30, -0.30]"  # every resample alike: no spread
    assert weighted["Top 1/3/5 % ÷ EWTA"] == "0.80/0.80/0.80"
    assert weighted["samples/s"] == "1000" and weighted["goal"] == "yes"
    assert table.loc["C experts' ensemble, reduced to 20 (IV b)", "goal"] == "no"  # 3.3 x cost
    distilled = table.loc["EWTA distilled from the ensemble (IV c)"]
    assert distilled["Top 1/3/5 % ÷ EWTA"] == "0.80/0.80/0.80"
    assert distilled["goal"] == "no"  # All is worse
    empty = pd.DataFrame()
    page = re.sub(r" *\| *", " | ", table4_page(raw, empty, empty, "the benchmark"))
    assert page.startswith("# Table IV")
    assert "| univ | EWTA, weighted loss (IV a) | 0, 1 | 1.20±0.57 |" in page


def test_a_method_missing_from_a_seed_is_compared_on_the_seeds_that_hold_it():
    second = _record(1)
    del second["errors"]["univ"]["ewta.npz"][1]["weighted"]
    table = table4({"univ": [_record(0), second]}, COSTS, 0, NAMES).set_index("method")
    weighted = table.loc["EWTA, weighted loss (IV a)"]
    assert weighted["seeds"] == "0" and weighted["top1 minFDE"] == "0.80"  # one seed: no std
    assert weighted["Δ all"] == "-0.20 [-0.20, -0.20]"  # against seed 0's EWTA only
    assert table.loc["Traj++ EWTA", "seeds"] == "0, 1"


def test_the_diagnostics_match_relabelled_experts_and_average_the_seeds():
    tables = diagnostics_tables({"univ": [_record(0), _record(1)]})
    agreement = tables["agreement"].iloc[0]
    assert agreement["clusters agree"] == agreement["c_best agrees"] == "1.000"
    assert agreement["chance 1/C"] == "0.333"
    learn = tables["learnability"].set_index("features")
    assert learn.loc["latent", "logistic"] == "0.450±0.071"
    assert learn.loc["past", "majority"] == "0.450±0.000"
    assert tables["gap"].iloc[0]["q50"] == "0.600"
    assert diagnostics_page(tables).startswith("# Router diagnostics")
    assert "No `beyond` groups" in diagnostics_page(diagnostics_tables({}))


def test_the_mean_of_five_folds_averages_each_seed_over_the_folds_then_the_seeds():
    groups = {
        fold: [_record(0, fold, 1.0 + i), _record(1, fold, 1.0 + i)] for i, fold in enumerate(FOLDS)
    }
    del groups["eth"][1]["errors"]["eth"]["ewta.npz"][1]["weighted"]  # eth: seed 0 only
    table = table4(groups, COSTS, 0, NAMES)
    assert list(table["fold"].unique()) == [*FOLDS, MEAN_SCOPE]
    mean = table[table["fold"] == MEAN_SCOPE].set_index("method")
    # EWTA per seed s: mean over folds of (1 + i)(1 + s) = 3 (1 + s): 3 and 6
    assert mean.loc["Traj++ EWTA", "top1 minFDE"] == f"4.50±{np.std([3, 6], ddof=1):.2f}"
    assert mean.loc["Traj++ EWTA", "seeds"] == "0, 1"
    weighted = mean.loc["EWTA, weighted loss (IV a)"]
    assert weighted["seeds"] == "0"  # the one seed every fold holds
    assert weighted["top1 minFDE"] == "2.40"  # 0.8 x 3
    assert weighted["Δ all"] == "-0.60 [-0.60, -0.60]"
    assert weighted["goal"] == "yes"


def test_a_mean_row_needs_every_fold_and_a_seed_twice_is_refused():
    table = table4({"eth": [_record(0, "eth")], "univ": [_record(0)]}, COSTS, 0, NAMES)
    assert MEAN_SCOPE not in set(table["fold"])
    with pytest.raises(ValueError, match="two records of seed 0"):
        table4({"univ": [_record(0), _record(0)]}, COSTS, 0, NAMES)


def test_the_choices_say_where_each_chosen_value_lies_in_its_grid():
    choices = choices_table({"univ": [_record(0), _record(1), _record(2)]}).set_index("seed")
    assert choices.loc[0, "in the grid"] == "inside"  # 3 of 0, 3, 30
    assert choices.loc[1, "in the grid"] == "upper end"  # 30
    assert choices.loc[2, "in the grid"] == "inside"  # 0: the plain loss, the control
    assert choices.loc[0, "val Top 5 % score per value"] == "0: 2.000, 3: 1.900, 30: 1.800"
    assert choices.loc[0, "parameter"] == "β"
    single = _record(0)
    single["beyond"]["univ"]["weighted.json"]["val_top5_score"] = {"3.0": 1.9}
    assert choices_table({"univ": [single]}).iloc[0]["in the grid"] == "the only value"


def test_the_exploration_keeps_the_lowest_validation_score_of_each_stage():
    percentile, top = _record(0), _record(0)
    top["path"] = "experiments/explore-top"
    top["beyond"]["univ"] = {
        "weighted.json": {"form": "top", "chosen": 5.0, "val_top5_score": {"5.0": 1.5, "1.0": 2.0}},
        "distilled_ensemble.json": {"val_top5_score": 1.7},
        "distilled_seed_ensemble.json": {"val_top5_score": 1.6},
    }
    table = explore_table([percentile, top]).set_index("variant")
    assert table.loc["form percentile", "chosen"] == "β = 3"
    assert table.loc["form percentile", "val Top 5 % score"] == "1.900"
    assert table.loc["form percentile", "kept"] == "no"
    assert (
        table.loc["form top", "kept"] == "yes" and table.loc["form top", "record"] == "explore-top"
    )
    assert table.loc["student seed_ensemble", "kept"] == "yes"
    assert table.loc["student ensemble", "kept"] == "no"
    other_seed = _record(1)  # its own split of scores: its best form is kept apart
    other_seed["beyond"]["univ"]["weighted.json"]["chosen"] = 30.0  # score 1.8, above 1.5
    kept = explore_table([percentile, top, other_seed]).set_index(["variant", "seed"])["kept"]
    assert kept["form top", 0] == "yes" and kept["form percentile", 1] == "yes"


def test_without_ewta_s_cost_no_method_reaches_the_goal():
    table = table4({"univ": [_record(0)]}, {"weighted": 1000.0}, 0, NAMES).set_index("method")
    assert table.loc["EWTA, weighted loss (IV a)", "goal"] == "no"
