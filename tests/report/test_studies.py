import pandas as pd
import pytest
import torch

from amend.config.core import FOLDS
from amend.records import Sweep
from amend.report.common import summarise
from amend.report.studies import (
    declared_group,
    seed_oracle_table,
    seed_table,
    seeds_page,
    sweep_panels,
    sweep_table,
    sweeps_page,
)
from tests.report.fixtures import AMEND_FOLDS, NAMES, PER_FOLD, SETUP, block

HOTEL = {"hotel": AMEND_FOLDS["eth"]}


def _sweep_run(alpha: float, val_top5_fde: float, folds=AMEND_FOLDS, basis="latent") -> dict:
    summary = summarise(folds, "backward", {**SETUP, "expert.alpha": alpha, "cluster.basis": basis})
    val = {fold: {"amend": {"top5": {"ade": 0.1, "fde": val_top5_fde}}} for fold in folds}
    return {"summary": summary, "val": val}


SWEEP_RUNS = {
    "alpha-1": _sweep_run(1.0, 0.7),
    "alpha-0": _sweep_run(0.0, 0.9),
    "alpha-0.5": _sweep_run(0.5, 0.4),
    "alpha-0.5-again": _sweep_run(0.5, 0.3),
    "basis-trajectory": _sweep_run(0.5, 0.1, basis="trajectory"),
    "alpha-0-hotel": _sweep_run(0.0, 0.2, folds=HOTEL),
    "ewta-only": {"summary": summarise(PER_FOLD, "backward"), "val": {}},  # no AMEND
}


def test_a_declared_sweep_is_sorted_by_its_key_and_marks_the_lowest_validation_score():
    table = sweep_table(SWEEP_RUNS)
    assert "ewta-only" not in set(table.experiment)
    assert table.set_index("experiment").val_top5["alpha-0.5"] == pytest.approx(0.5)
    sweeps = {"alpha": Sweep(key="expert.alpha", records=["alpha-1", "alpha-0", "alpha-0.5"])}
    panels = sweep_panels(table, sweeps)
    (alpha,) = panels["expert.alpha"]
    assert alpha.experiment.tolist() == ["alpha-0", "alpha-0.5", "alpha-1"]
    assert alpha["folds"].iloc[0] == "eth+univ"
    assert alpha["all_fde"].tolist() == pytest.approx([0.5, 0.5, 0.5])  # block(0.5)
    assert panels["cluster.n_clusters"] == []
    text = sweeps_page(panels)
    assert "| 0.500 ◀ " in text and text.count("◀") == 2  # the legend and the one mark
    assert "No experiment records vary it yet." in text  # the C section


@pytest.mark.parametrize(
    ("names", "message"),
    [
        (["alpha-0", "alpha-0-hotel"], r"differ in \['folds'\] besides expert.alpha"),
        (["alpha-0.5", "basis-trajectory"], r"differ in \['cluster.basis'\]"),
        (["alpha-0.5", "alpha-0.5-again"], "two records share a value of expert.alpha"),
        (["alpha-0", "ewta-only"], r"\['ewta-only'\] have no AMEND result"),
    ],
)
def test_a_declared_group_that_is_no_sweep_is_an_error_naming_it(names, message):
    with pytest.raises(ValueError, match=f"index sweeps.s: .*{message}"):
        declared_group(sweep_table(SWEEP_RUNS), "expert.alpha", names, "index sweeps.s")


def _seed_run(seed: int, scale: float, alpha: float = 0.5, folds=AMEND_FOLDS) -> dict:
    folds = {f: {**m, "amend": block(scale)} for f, m in folds.items()}
    return summarise(folds, "backward", {**SETUP, "seed": seed, "expert.alpha": alpha})


def test_seed_table_gives_mean_and_sample_std_over_each_seed_group():
    groups = {
        "all": {
            "seed-0": _seed_run(0, 0.5),
            "seed-1": _seed_run(1, 0.7),
            "seed-2": _seed_run(2, 0.6),
        },
        "hotel": {"h0": _seed_run(0, 0.2, folds=HOTEL), "h1": _seed_run(1, 0.4, folds=HOTEL)},
    }
    table = seed_table(groups, NAMES)
    hotel = table[table["folds"] == "hotel"].set_index("method")
    assert hotel.loc["AMEND", "all"] == "0.50±0.00/0.30±0.14"
    table = table[table["folds"] != "hotel"].set_index("method")
    assert table.index.tolist() == ["Traj++ EWTA", "AMEND", "AMEND − EWTA"]
    amend = table.loc["AMEND"]
    assert amend["seeds"] == "0+1+2" and amend["expert.alpha"] == "0.5"
    # All FDE of AMEND: 0.5, 0.7, 0.6 -> mean 0.6, sample std 0.1; ADE 0.5 in every run
    assert amend["all"] == "0.50±0.00/0.60±0.10"
    # EWTA's All FDE is 1.5 in every seed: the differences -1.0, -0.8, -0.9
    assert table.loc["Traj++ EWTA", "all"] == "0.50±0.00/1.50±0.00"
    assert table.loc["AMEND − EWTA", "all"] == "+0.00±0.00/-0.90±0.10"
    # AMEND's All FDE 1.499 against EWTA's 1.5 in both seeds: -0.001 shows as +0.00
    tiny = seed_table({"g": {f"s{s}": _seed_run(s, 1.499) for s in range(2)}}, NAMES).set_index(
        "method"
    )
    assert tiny.loc["AMEND − EWTA", "all"] == "+0.00±0.00/+0.00±0.00"
    assert "No seed groups" in seeds_page(seed_table({}, NAMES))
    with pytest.raises(ValueError, match=r"index seeds.bad: .*differ in \['expert.alpha'\]"):
        seed_table({"bad": {"a": _seed_run(0, 0.5), "b": _seed_run(1, 0.5, alpha=1.0)}}, NAMES)


def test_single_fold_seed_groups_on_every_fold_give_a_five_fold_mean_over_seeds():
    def run(fold: str, seed: int, all_fde: float) -> dict:
        metrics = {"n_test": 10, "ewta": block(1.0), "amend": block(all_fde)}
        return summarise({fold: metrics}, "backward", {**SETUP, "seed": seed})

    # AMEND's All FDE on fold i is 0.1 * (i + 1) + 0.2 * seed: the seeds' 5-fold means are
    # 0.3 and 0.5 (mean 0.4, sample std 0.14); EWTA's is 1.0 on every fold and seed
    groups = {
        fold: {f"seed-{s}-{fold}": run(fold, s, 0.1 * (i + 1) + 0.2 * s) for s in (0, 1)}
        for i, fold in enumerate(FOLDS)
    }
    table = seed_table(groups, NAMES)
    mean = table[table["folds"] == "5-fold mean"].set_index("method")
    assert mean.index.tolist() == ["Traj++ EWTA", "AMEND", "AMEND − EWTA"]
    assert mean.loc["AMEND", "seeds"] == "0+1" and mean.loc["AMEND", "all"] == "0.50±0.00/0.40±0.14"
    assert mean.loc["AMEND − EWTA", "all"] == "+0.00±0.00/-0.60±0.14"
    assert (table["folds"] != "5-fold mean").sum() == 3 * len(FOLDS)
    partial = seed_table({k: v for k, v in groups.items() if k != "eth"}, NAMES)
    assert "5-fold mean" not in set(partial["folds"])


def test_the_seed_oracle_takes_each_sample_from_its_best_seed():
    difficulty = torch.arange(100.0)  # the last sample is Top 1 %
    fde = torch.stack([torch.full((100,), 2.0), torch.full((100,), 1.0)])  # seed 1 better
    fde[1, 99] = 3.0  # ... except on the hardest sample, where seed 0 is
    seeds = []
    for s in range(2):
        ewta = fde[s] / 2, fde[s]
        oracle = torch.full((100,), 0.25), torch.full((100,), 0.5)
        seeds.append((difficulty, {"ewta": ewta, "amend": ewta, "amend_oracle": oracle}))
    table = seed_oracle_table({"eth": seeds}).set_index("method")
    best = table.loc["seed oracle (best EWTA seed per sample)"]
    assert best["top1"] == "1.00/2.00" and best["all"].endswith("/1.01")  # (99 * 1 + 2) / 100
    assert table.loc["Traj++ EWTA (mean over seeds)", "top1"] == "1.25/2.50"  # (2 + 3) / 2
    assert table.loc["AMEND oracle over its experts (mean over seeds)", "all"] == "0.25/0.50"
    assert "5-fold mean" not in set(table["scope"])
    other = torch.arange(100.0) + 1, seeds[1][1]
    with pytest.raises(ValueError, match="seed group eth: its records hold other test samples"):
        seed_oracle_table({"eth": [seeds[0], other]})
    assert isinstance(seed_oracle_table({}), pd.DataFrame)
