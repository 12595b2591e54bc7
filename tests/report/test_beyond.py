import re

import numpy as np
import torch

from amend.report.beyond import diagnostics_page, diagnostics_tables, table4, table4_page
from tests.report.fixtures import NAMES

N = 200
DIFFICULTY = torch.arange(float(N))


def _record(seed: int) -> dict:
    """A seed's record of univ: EWTA's minFDE 1 + seed on every sample; ``weighted`` and
    ``ensemble`` 0.8 x it; ``distilled`` 0.8 x on the Top 5 % and 1.2 x elsewhere."""
    ewta = torch.full((N,), 1.0 + seed)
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
        "errors": {"univ": {"ewta.npz": (DIFFICULTY, errors)}},
        "beyond": {"univ": {
            "diagnose.json": {
                "n_experts": 3,
                "learnability": {"latent": learnt, "past": learnt},
                "train_gap_m": {"q50": 0.1 + seed, "below_0.1m": 0.5},
            },
            "labels.npz": {"val_clusters": permutation[labels], "val_c_best": permutation[labels]},
        }},
    }  # fmt: skip


COSTS = {"ewta": 1000.0, "weighted": 1000.0, "distilled": 1000.0, "ensemble": 300.0}


def test_table4_cells_differences_and_the_goal():
    raw = table4({"univ": [_record(0), _record(1)]}, COSTS, 0, NAMES)
    table = raw.set_index("method")
    ewta, weighted = table.loc["Traj++ EWTA"], table.loc["EWTA, difficulty-weighted loss (IV a)"]
    assert ewta["top1 minFDE"] == "1.50±0.71" and ewta["goal"] == "–" and ewta["Δ all"] == "–"
    assert weighted["top1 minFDE"] == "1.20±0.57"  # 0.8 and 1.6
    assert weighted["Δ all"] == "-0.30 [-0.30, -0.30]"  # every resample alike: no spread
    assert weighted["Top 1/3/5 % ÷ EWTA"] == "0.80/0.80/0.80"
    assert weighted["samples/s"] == "1000" and weighted["goal"] == "yes"
    assert table.loc["C experts' ensemble, reduced to 20 (IV b)", "goal"] == "no"  # 3.3 x cost
    distilled = table.loc["EWTA distilled from the ensemble (IV c)"]
    assert distilled["Top 1/3/5 % ÷ EWTA"] == "0.80/0.80/0.80"
    assert distilled["goal"] == "no"  # All is worse
    page = re.sub(r" *\| *", " | ", table4_page(raw, "the benchmark"))
    assert page.startswith("# Table IV")
    assert "| univ | EWTA, difficulty-weighted loss (IV a) | 0, 1 | 1.20±0.57 |" in page


def test_a_method_missing_from_a_seed_is_compared_on_the_seeds_that_hold_it():
    second = _record(1)
    del second["errors"]["univ"]["ewta.npz"][1]["weighted"]
    table = table4({"univ": [_record(0), second]}, COSTS, 0, NAMES).set_index("method")
    weighted = table.loc["EWTA, difficulty-weighted loss (IV a)"]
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
