from pathlib import Path

import pytest
import torch

from amend.config import FOLDS
from amend.report import (
    flat_metrics,
    interval_scopes,
    interval_table,
    legacy_errors,
    legacy_fig2_source,
    legacy_folds,
    legacy_intervals_markdown,
    legacy_table1_markdown,
    legacy_table2_markdown,
    legacy_table3_markdown,
    merge_errors,
    merge_fold,
    protocols_markdown,
    protocols_table,
    seed_table,
    seeds_markdown,
    summarise,
    sweep_groups,
    sweep_table,
    sweeps_markdown,
    table1,
    table1_markdown,
    table2,
    table3,
    table3_markdown,
    training_minutes,
)


def _block(all_fde: float) -> dict:
    rows = {"all": 1.0, "top1": 4.0, "top3": 3.0, "top5": 2.0, "var97": 2.5}
    return {row: {"ade": v / 2, "fde": v * all_fde} for row, v in rows.items()}


PER_FOLD = {
    "eth": {"n_test": 100, "ewta": _block(1.0)},
    "univ": {"n_test": 300, "ewta": _block(2.0)},
}


def test_summary_plain_and_weighted_means():
    summary = summarise(PER_FOLD, "backward")
    # All FDE: eth 1.0, univ 2.0 -> plain (1 + 2) / 2 = 1.5, weighted (100 + 600) / 400 = 1.75
    assert summary["mean"]["ewta"]["all"]["fde"] == pytest.approx(1.5)
    assert summary["weighted"]["ewta"]["all"]["fde"] == pytest.approx(1.75)
    assert summary["mean"]["ewta"]["top1"]["ade"] == pytest.approx(2.0)  # 4 / 2 in both
    assert summary["n_test"] == {"eth": 100, "univ": 300}
    assert summary["protocol"] == {"derivative": "backward", "leaking": False}


def test_table1_cells_and_relative_columns():
    table = table1(PER_FOLD, summarise(PER_FOLD, "backward"))
    eth = table[(table.scope == "eth") & (table.method == "Traj++ EWTA")].iloc[0]
    assert eth["top1"] == "2.00/4.00"
    assert eth["rel_top1"] == "4.0/4.0"  # Top 1 % / All = 2.0 / 0.5 and 4.0 / 1.0
    paper = table[(table.scope == "paper (5-fold)") & (table.method == "Traj++ EWTA")].iloc[0]
    assert paper["all"] == "0.18/0.32"
    traj = table[(table.scope == "paper (5-fold)") & (table.method == "Traj++ (CVAE)")].iloc[0]
    assert traj["top5"] == "–"  # the paper has no Top 5 % for Traj++


def test_legacy_tables_say_they_leak():
    summary = summarise(PER_FOLD, "central")
    text = table1_markdown(table1(PER_FOLD, summary), summary)
    assert "LEGACY" in text and "LEAK" in text
    clean = summarise(PER_FOLD, "backward")
    assert "LEAK" not in table1_markdown(table1(PER_FOLD, clean), clean)


def test_legacy_table_assembles_folds_of_leaking_experiments_the_last_by_name_winning():
    def run(derivative: str, per_fold: dict) -> dict:
        return {"summary": summarise(per_fold, derivative), "folds": per_fold}

    eth_again = {"eth": {"n_test": 100, "ewta": _block(3.0)}}
    runs = {
        "legacy-central-eth": run("central", eth_again),
        "legacy-central": run("central", PER_FOLD),
        "alpha-0": run("backward", {"hotel": {"n_test": 50, "ewta": _block(9.0)}}),
    }
    legacy = legacy_folds(runs)
    per_fold, sources = legacy.per_fold, legacy.sources
    assert sources == {"eth": {"ewta": "legacy-central-eth"}, "univ": {"ewta": "legacy-central"}}
    assert per_fold["eth"] == eth_again["eth"] and per_fold["univ"] == PER_FOLD["univ"]
    text = legacy_table1_markdown(legacy)
    assert "LEAKING" in text and "eth from `legacy-central-eth`" in text
    assert "| 5-fold mean | Traj++ EWTA | 2.00/10.00 |" in text  # Top 1 % FDE (12 + 8) / 2
    leak_free = legacy_folds({"alpha-0": runs["alpha-0"]})
    assert "No leaking experiment" in legacy_table1_markdown(leak_free)


def test_legacy_fold_merges_the_methods_of_its_parts():
    def run(per_fold: dict) -> dict:
        return {"summary": summarise(per_fold, "central"), "folds": per_fold}

    runs = {  # the backbone on both folds; then eth's CVAE alone, eth's EWTA again with it
        "legacy-central": run(PER_FOLD),
        "legacy-central-eth-trajectron": run({"eth": {"n_test": 100, "trajectron": _block(5.0)}}),
        "legacy-central-eth": run({"eth": {"n_test": 100, "ewta": _block(3.0)}}),
    }
    legacy = legacy_folds(runs)
    per_fold, sources = legacy.per_fold, legacy.sources
    assert per_fold["eth"] == {"n_test": 100, "ewta": _block(3.0), "trajectron": _block(5.0)}
    assert sources["eth"] == {
        "ewta": "legacy-central-eth",
        "trajectron": "legacy-central-eth-trajectron",
    }
    text = legacy_table1_markdown(legacy)
    assert (
        "eth: ewta from `legacy-central-eth`, trajectron from `legacy-central-eth-trajectron`"
        in text
    )
    assert "univ from `legacy-central`" in text
    assert "| 5-fold mean | Traj++ (CVAE) |" not in text  # univ has no CVAE
    runs["legacy-central-eth-x"] = run({"eth": {"n_test": 99, "fend": _block(1.0)}})
    with pytest.raises(ValueError, match="legacy-central-eth-x: eth has 99 test samples"):
        legacy_folds(runs)


def test_flat_metrics_names():
    assert flat_metrics({"ewta": {"all": {"ade": 1}}}, "mean.") == {"mean.ewta.all.ade": 1.0}


def test_merge_fold_joins_stage_files_and_checks_them():
    ewta = {"n_test": 100, "ewta": _block(1.0)}
    amend = {"n_test": 100, "amend": _block(0.5), "routing_accuracy": {"router": {"ade": 0.4}}}
    merged = merge_fold({"eth/ewta.json": ewta, "eth/amend.json": amend})
    assert set(merged) == {"n_test", "ewta", "amend", "routing_accuracy"}
    archived = "reports/experiments/x/folds/eth/amend.json"  # errors name the file read
    with pytest.raises(ValueError, match=f"^{archived}: n_test 99 differs"):
        merge_fold({"eth/ewta.json": ewta, archived: {**amend, "n_test": 99}})
    with pytest.raises(ValueError, match=r"^eth/x.json: methods \['ewta'\] twice"):
        merge_fold({"eth/ewta.json": ewta, "eth/x.json": {"n_test": 100, "ewta": _block(1.0)}})


AMEND_FOLDS = {
    fold: {
        **metrics,
        "amend": _block(0.5),
        "amend_router": _block(0.5),
        "amend_cluster": _block(0.75),
        "routing_accuracy": {
            "router": {"ade": 0.5, "fde": 0.25},
            "cluster": {"ade": 0.25, "fde": 0.5},
        },
    }
    for fold, metrics in PER_FOLD.items()
}
SETUP = {"cluster.basis": "latent", "cluster.n_clusters": 3, "expert.alpha": 0.5}


def test_table1_holds_the_headline_rows_only():
    table = table1(AMEND_FOLDS, summarise(AMEND_FOLDS, "backward", SETUP))
    assert set(table[table.scope == "eth"].method) == {"Traj++ EWTA", "AMEND"}


def test_table2_names_the_source_of_every_row():
    summary = summarise(AMEND_FOLDS, "backward", SETUP)
    archived = summarise(AMEND_FOLDS, "backward", {**SETUP, "cluster.basis": "trajectory"})
    table = table2({"this run": summary, "experiment basis-trajectory": archived})
    amend = table[table.rows == "AMEND"]
    assert amend.source.tolist() == ["this run", "experiment basis-trajectory"]
    assert amend["cluster.basis"].tolist() == ["latent", "trajectory"]
    cluster = table[table.rows == "AMEND, cluster-based routing (eq. 3)"].iloc[0]
    assert cluster.source == "this run" and cluster["all"] == "0.50/0.75"
    assert "paper (5-fold)" in set(table.source)


def test_table2_takes_routing_rows_from_an_archived_run_when_this_run_has_no_amend_mean():
    partial = summarise({"eth": PER_FOLD["eth"], "univ": AMEND_FOLDS["univ"]}, "backward", SETUP)
    other = summarise(AMEND_FOLDS, "backward", {**SETUP, "expert.alpha": 1.0})
    same = summarise({"univ": AMEND_FOLDS["univ"]}, "backward", SETUP)
    runs = {"this run": partial, "experiment alpha-1": other, "experiment univ": same}
    table = table2(runs)
    routing = table[table.rows.str.startswith("AMEND, ")]
    assert set(routing.source) == {"experiment univ"}  # this run's setup, on its own folds
    assert routing["folds"].iloc[0] == "univ"
    assert table[table.rows == "AMEND"].source.tolist() == ["experiment alpha-1", "experiment univ"]


def test_table3_routing_accuracy_per_fold_and_mean():
    summary = summarise(AMEND_FOLDS, "backward", SETUP)
    table = table3(AMEND_FOLDS, summary)
    assert table[table.scope == "eth"].iloc[0]["router"] == "0.50/0.25"
    assert table[table.scope == "5-fold mean"].iloc[0]["cluster"] == "0.25/0.50"
    assert table[table.scope == "paper (average)"].iloc[0]["random"] == "0.33/0.33"
    assert "Table III" in table3_markdown(table, summary)


def test_legacy_table3_and_fig2_come_from_the_leaking_experiments_with_amend():
    def run(derivative: str, per_fold: dict) -> dict:
        return {"summary": summarise(per_fold, derivative), "folds": per_fold}

    runs = {  # EWTA on both folds, then AMEND on univ only; a leak-free AMEND on eth
        "legacy-central": run("central", PER_FOLD),
        "legacy-central-univ": run("central", {"univ": AMEND_FOLDS["univ"]}),
        "alpha-0": run("backward", {"eth": AMEND_FOLDS["eth"]}),
    }
    text = legacy_table3_markdown(legacy_folds(runs))
    assert "Table III: routing accuracy" in text and "LEAKING" in text
    assert "univ from `legacy-central-univ`" in text and "eth from" not in text
    assert "| univ | 0.50/0.25 | 0.25/0.50 |" in text
    assert "5-fold mean" not in text  # eth has no legacy AMEND
    assert legacy_fig2_source(legacy_folds(runs), "hotel") == ("univ", "legacy-central-univ")
    runs["legacy-central-eth"] = run("central", {"eth": AMEND_FOLDS["eth"]})
    legacy = legacy_folds(runs)
    assert legacy_fig2_source(legacy, "univ") == ("univ", "legacy-central-univ")  # preferred
    assert legacy_fig2_source(legacy, "hotel") == ("eth", "legacy-central-eth")  # FOLDS order
    assert "| 5-fold mean | 0.50/0.25 |" in legacy_table3_markdown(legacy)
    leak_free = {"alpha-0": runs["alpha-0"]}
    assert "No leaking experiment with AMEND" in legacy_table3_markdown(legacy_folds(leak_free))
    assert legacy_fig2_source(legacy_folds(leak_free), "hotel") is None


def test_legacy_table2_averages_amend_and_its_routing_over_the_leaking_folds_with_amend():
    def run(derivative: str, per_fold: dict, setup: dict) -> dict:
        return {"summary": summarise(per_fold, derivative, setup), "folds": per_fold}

    univ = {"univ": {**AMEND_FOLDS["univ"], "amend": _block(1.5)}}
    runs = {  # EWTA on both folds; AMEND on eth and univ, at α 0.5 and 1.0
        "legacy-central": run("central", PER_FOLD, {}),
        "legacy-central-eth": run("central", {"eth": AMEND_FOLDS["eth"]}, SETUP),
        "legacy-central-univ": run("central", univ, {**SETUP, "expert.alpha": 1.0}),
        "alpha-0": run("backward", AMEND_FOLDS, SETUP),  # leak-free: not in the table
    }
    text = legacy_table2_markdown(legacy_folds(runs), runs)
    assert "Table II: AMEND variants" in text and "LEAKING" in text
    assert "eth from `legacy-central-eth`, univ from `legacy-central-univ`" in text
    # AMEND's All FDE 0.5 on eth and 1.5 on univ; cluster-based routing 0.75 on both
    assert "| legacy experiments | AMEND | LEGACY (leaks) | eth+univ | 0 | latent | 3 | – |" in text
    assert "| AMEND, cluster-based routing (eq. 3) |" in text and "| 0.50/0.75 |" in text
    assert "| 0.50/1.00 |" in text  # AMEND's All: (0.5 + 1.5) / 2
    assert "paper (5-fold)" in text and "alpha-0" not in text
    only_ewta = {"legacy-central": runs["legacy-central"]}
    assert "No leaking experiment with AMEND" in legacy_table2_markdown(
        legacy_folds(only_ewta), only_ewta
    )


def test_protocols_table_puts_the_paper_legacy_and_this_run_side_by_side():
    def run(per_fold: dict) -> dict:
        return {"summary": summarise(per_fold, "central"), "folds": per_fold}

    leaking = {"eth": {"n_test": 100, "ewta": _block(3.0)}, "univ": PER_FOLD["univ"]}
    legacy = legacy_folds({"legacy-central": run(leaking)})
    this = summarise(AMEND_FOLDS, "backward", SETUP)
    table = protocols_table(this, legacy).set_index(["method", "source"])
    # EWTA's All FDE: (3 + 2) / 2 leaking, (1 + 2) / 2 here; the paper's 0.32
    assert table.loc[("Traj++ EWTA", "legacy experiments, LEGACY (leaks)"), "all"] == "0.50/2.50"
    assert table.loc[("Traj++ EWTA", "this run, leak-free"), "all"] == "0.50/1.50"
    assert table.loc[("Traj++ EWTA", "paper"), "all"] == "0.18/0.32"
    assert table.loc[("FEND", "paper"), "top1"] == "0.38/0.74"  # the published FEND
    assert ("AMEND", "legacy experiments, LEGACY (leaks)") not in table.index  # none leaking
    assert table.loc[("AMEND", "this run, leak-free"), "all"] == "0.50/0.50"
    methods = list(dict.fromkeys(table.index.get_level_values("method")))
    # Table I's order; the CVAE, CFTP and FEND from the paper alone
    assert methods == ["Traj++ (CVAE)", "Traj++ EWTA", "Contrastive (CFTP)", "FEND", "AMEND"]
    alone = protocols_markdown(protocols_table(this, legacy_folds({})))
    assert "| Traj++ EWTA | this run, leak-free |" in alone and "legacy experiments" not in alone


def test_a_method_missing_from_a_fold_has_no_fold_mean():
    partial = {"eth": PER_FOLD["eth"], "univ": AMEND_FOLDS["univ"]}
    summary = summarise(partial, "backward")
    assert set(summary["mean"]) == {"ewta"}
    assert set(table1(partial, summary)[lambda t: t.scope == "univ"].method) == {
        "Traj++ EWTA",
        "AMEND",
    }


HOTEL = {"hotel": AMEND_FOLDS["eth"]}


def _sweep_run(alpha: float, val_top5_fde: float, folds=AMEND_FOLDS, basis="latent") -> dict:
    summary = summarise(folds, "backward", {**SETUP, "expert.alpha": alpha, "cluster.basis": basis})
    val = {fold: {"amend": {"top5": {"ade": 0.1, "fde": val_top5_fde}}} for fold in folds}
    return {"summary": summary, "val": val}


def test_sweeps_group_runs_that_differ_in_alpha_only_and_mark_the_lowest_validation_score():
    runs = {
        "alpha-1": _sweep_run(1.0, 0.7),
        "alpha-0": _sweep_run(0.0, 0.9),
        "alpha-0.5": _sweep_run(0.5, 0.4),
        "seed-0": _sweep_run(0.5, 0.4),  # the same setup under another name: counted once
        "basis-trajectory": _sweep_run(0.5, 0.1, basis="trajectory"),  # no sweep of its own
        "alpha-0-hotel": _sweep_run(0.0, 0.2, folds=HOTEL),  # other folds: another sweep
        "ewta-only": {"summary": summarise(PER_FOLD, "backward"), "val": {}},  # no AMEND
    }
    table = sweep_table(runs)
    assert "ewta-only" not in set(table.experiment)
    assert table.set_index("experiment").val_top5["alpha-0.5"] == pytest.approx(0.5)
    (alpha,) = sweep_groups(table, "expert.alpha")
    assert alpha.experiment.tolist() == ["alpha-0", "alpha-0.5", "alpha-1"]
    assert alpha["folds"].iloc[0] == "eth+univ"
    # test All FDE of AMEND: _block(0.5) gives 0.5 on both folds
    assert alpha["all_fde"].tolist() == pytest.approx([0.5, 0.5, 0.5])
    assert sweep_groups(table, "cluster.n_clusters") == []
    text = sweeps_markdown(table)
    assert "| 0.500 ◀ |" in text and text.count("◀") == 2  # the legend and the one mark
    assert "No archived experiments vary it yet." in text  # the C section


def test_seed_table_gives_mean_and_sample_std_over_runs_that_differ_in_seed_only():
    def run(seed: int, scale: float, alpha: float = 0.5, folds=AMEND_FOLDS) -> dict:
        folds = {f: {**m, "amend": _block(scale)} for f, m in folds.items()}
        return summarise(folds, "backward", {**SETUP, "seed": seed, "expert.alpha": alpha})

    runs = {
        "this run": run(0, 0.5),
        "experiment seed-1": run(1, 0.7),
        "experiment seed-2": run(2, 0.6),
        "experiment alpha-0.5": run(0, 0.5),  # this run's setup again: counted once
        "experiment alpha-0.5-hotel": run(0, 0.1, folds=HOTEL),  # older code, seed 0 …
        "experiment seed-0-hotel": run(0, 0.2, folds=HOTEL),  # … and the seed sweep's own
        "experiment seed-1-hotel": run(1, 0.4, folds=HOTEL),
        "experiment alpha-1": run(0, 0.9, alpha=1.0),  # another setup: no seed group
    }
    table = seed_table(runs)
    # hotel's seed 0 is seed-0-hotel's (All FDE 0.2), not the older alpha-0.5-hotel's (0.1)
    hotel = table[table["folds"] == "hotel"].set_index("method")
    assert hotel.loc["AMEND", "all"] == "0.50±0.00/0.30±0.14"
    table = table[table["folds"] != "hotel"].set_index("method")
    assert table.index.tolist() == ["Traj++ EWTA", "AMEND", "AMEND − EWTA"]
    amend = table.loc["AMEND"]
    assert amend["seeds"] == "0+1+2" and amend["expert.alpha"] == "0.5"
    # All FDE of AMEND: 0.5, 0.7, 0.6 -> mean 0.6, sample std 0.1; ADE 0.5 in every run
    assert amend["all"] == "0.50±0.00/0.60±0.10"
    # EWTA's All FDE is 1.5 in every seed (eth 1.0, univ 2.0), ADE 0.5 like AMEND's: the
    # differences -1.0, -0.8, -0.9 -> mean -0.9, std 0.1; ADE +0.00 in every seed
    assert table.loc["Traj++ EWTA", "all"] == "0.50±0.00/1.50±0.00"
    assert table.loc["AMEND − EWTA", "all"] == "+0.00±0.00/-0.90±0.10"
    # AMEND's All FDE 1.499 against EWTA's 1.5 in both seeds: -0.001 shows as +0.00
    tiny = seed_table({f"seed-{s}": run(s, 1.499) for s in range(2)}).set_index("method")
    assert tiny.loc["AMEND − EWTA", "all"] == "+0.00±0.00/+0.00±0.00"
    assert seed_table({"this run": run(0, 0.5)}).empty
    assert "No runs differ in seed only yet." in seeds_markdown(seed_table({"r": run(0, 0.5)}))


def test_single_fold_seed_runs_on_every_fold_give_a_five_fold_mean_over_seeds():
    def run(fold: str, seed: int, all_fde: float) -> dict:
        metrics = {"n_test": 10, "ewta": _block(1.0), "amend": _block(all_fde)}
        return summarise({fold: metrics}, "backward", {**SETUP, "seed": seed})

    # AMEND's All FDE on fold i is 0.1 * (i + 1) + 0.2 * seed: the seeds' 5-fold means are
    # 0.3 and 0.5 (mean 0.4, sample std 0.14); EWTA's is 1.0 on every fold and seed
    runs = {
        f"seed-{seed}-{fold}": run(fold, seed, 0.1 * (i + 1) + 0.2 * seed)
        for i, fold in enumerate(FOLDS)
        for seed in (0, 1)
    }
    table = seed_table(runs)
    mean = table[table["folds"] == "5-fold mean"].set_index("method")
    assert mean.index.tolist() == ["Traj++ EWTA", "AMEND", "AMEND − EWTA"]
    assert mean.loc["AMEND", "seeds"] == "0+1" and mean.loc["AMEND", "expert.alpha"] == "0.5"
    assert mean.loc["AMEND", "all"] == "0.50±0.00/0.40±0.14"
    assert mean.loc["Traj++ EWTA", "all"] == "0.50±0.00/1.00±0.00"
    assert mean.loc["AMEND − EWTA", "all"] == "+0.00±0.00/-0.60±0.14"
    assert (table["folds"] != "5-fold mean").sum() == 3 * len(FOLDS)  # the per-fold rows
    # a fold without its seed runs: no 5-fold row
    partial = seed_table({k: v for k, v in runs.items() if not k.endswith("-eth")})
    assert "5-fold mean" not in set(partial["folds"])


def _errors(n: int, seed: int, scale: float) -> tuple[torch.Tensor, torch.Tensor]:
    fde = torch.rand(n, generator=torch.Generator().manual_seed(seed)) * scale
    return fde / 2, fde


def test_interval_table_per_fold_mean_of_folds_and_paired_differences():
    per_fold = {}
    for i, (fold, n) in enumerate((("eth", 364), ("hotel", 1197))):
        difficulty = torch.rand(n, generator=torch.Generator().manual_seed(10 + i))
        ewta = _errors(n, i, 1.0)
        per_fold[fold] = difficulty, {"ewta": ewta, "amend": ewta, "fend": _errors(n, 5 + i, 2.0)}
    table = interval_table(interval_scopes(per_fold, seed=0), "fde")
    assert list(table["scope"].unique()) == ["eth", "hotel", "mean of folds"]
    eth = table[table["scope"] == "eth"].drop(columns="scope").set_index("method")
    assert list(eth.index) == [
        "Traj++ EWTA", "FEND (re-implemented)", "AMEND",
        "FEND (re-implemented) − Traj++ EWTA", "AMEND − Traj++ EWTA",
    ]  # fmt: skip
    # AMEND's errors are EWTA's: the paired difference is exactly 0 in every resample
    assert set(eth.loc["AMEND − Traj++ EWTA"]) == {"+0.00 [+0.00, +0.00]"}
    difficulty, (_, fde) = per_fold["eth"][0], per_fold["eth"][1]["ewta"]
    estimate, interval = eth.loc["Traj++ EWTA", "all"].split(" ", 1)
    assert float(estimate) == pytest.approx(fde.mean().item(), abs=0.005)
    low, high = (float(v) for v in interval.strip("[]").split(", "))
    assert low < float(estimate) < high
    # eth's Top 1 % (3 samples) has a wider interval than hotel's (11 samples)
    widths = {}
    for fold in ("eth", "hotel"):
        cell = table[(table["scope"] == fold) & (table["method"] == "Traj++ EWTA")]["top1"].item()
        low, high = (float(v) for v in cell.split(" ", 1)[1].strip("[]").split(", "))
        widths[fold] = high - low
    assert widths["eth"] > widths["hotel"]
    mean = table[(table["scope"] == "mean of folds") & (table["method"] == "Traj++ EWTA")]
    folds = [float(table[(table["scope"] == f) & (table["method"] == "Traj++ EWTA")]["all"]
                   .item().split()[0]) for f in ("eth", "hotel")]  # fmt: skip
    assert float(mean["all"].item().split()[0]) == pytest.approx(sum(folds) / 2, abs=0.01)


def test_merge_errors_rejects_files_of_other_test_samples():
    errors, difficulty = {"ewta": _errors(10, 0, 1.0)}, torch.arange(10.0)
    files = {"ewta.npz": (difficulty, errors), "fend.npz": (difficulty, {"fend": errors["ewta"]})}
    merged_difficulty, merged = merge_errors(files)
    assert torch.equal(merged_difficulty, difficulty) and set(merged) == {"ewta", "fend"}
    other = difficulty + 1, errors
    with pytest.raises(ValueError, match=r"^fend.npz: other test samples"):
        merge_errors({"ewta.npz": (difficulty, errors), "fend.npz": other})


def test_legacy_errors_take_each_method_from_the_last_leaking_experiment_by_name():
    difficulty = torch.arange(20.0)
    first, again, cvae = _errors(20, 0, 1.0), _errors(20, 1, 1.0), _errors(20, 2, 3.0)
    files = {  # "legacy-central-eth/..." sorts before "legacy-central/..." as a path
        "legacy-central-eth": {"eth": {"e/eth/ewta.npz": (difficulty, {"ewta": again})}},
        "legacy-central": {"eth": {"c/eth/ewta.npz": (difficulty, {"ewta": first})}},
        "legacy-central-eth-trajectron": {
            "eth": {"t/eth/trajectron.npz": (difficulty, {"trajectron": cvae})}
        },
    }
    errors, sources = legacy_errors(files)
    assert torch.equal(errors["eth"][0], difficulty)
    assert errors["eth"][1]["ewta"] is again and errors["eth"][1]["trajectron"] is cvae
    assert sources == {
        "eth": {"ewta": "legacy-central-eth", "trajectron": "legacy-central-eth-trajectron"}
    }
    files["legacy-central-x"] = {"eth": {"x/eth/fend.npz": (difficulty + 1, {"fend": cvae})}}
    with pytest.raises(ValueError, match="^x/eth/fend.npz: other test samples"):
        legacy_errors(files)


def test_legacy_intervals_show_a_mean_of_folds_only_with_every_fold():
    from amend.config import FOLDS

    def run(per_fold: dict) -> dict:
        return {"summary": summarise(per_fold, "central"), "folds": per_fold}

    metrics = {fold: {"n_test": 200, "ewta": _block(1.0)} for fold in FOLDS}
    files = {
        "legacy-central": {
            fold: {f"{fold}/ewta.npz": (torch.rand(200), {"ewta": _errors(200, i, 1.0)})}
            for i, fold in enumerate(FOLDS)
        }
    }
    legacy = legacy_folds({"legacy-central": run(metrics)})
    text = legacy_intervals_markdown(legacy, files, seed=0)
    assert "LEAKING" in text and "eth from `legacy-central`" in text
    assert "| mean of folds | Traj++ EWTA |" in text
    del files["legacy-central"]["zara2"]
    text = legacy_intervals_markdown(legacy, files, seed=0)
    assert "| zara1 | Traj++ EWTA |" in text and "mean of folds" not in text
    assert "No leaking experiment with per-sample errors" in legacy_intervals_markdown(
        legacy, {}, seed=0
    )


def test_training_minutes_take_the_longest_expert_and_sum_the_amend_part():
    import pandas as pd

    def curve(*seconds):
        return pd.DataFrame({"epoch": range(1, len(seconds) + 1), "seconds": seconds})

    curves = {
        ("pretrain", "hotel"): [curve(60, 60)],
        ("experts", "hotel"): [curve(30, 30), curve(60, 60, 60), curve(90)],
        ("router", "hotel"): [curve(6, 6)],
        ("pretrain", "eth"): [curve(120)],
        ("experts", "eth"): [],  # not run on eth yet
        ("baseline@trajectron", "eth"): [curve(300)],
    }
    table = training_minutes(curves)
    assert list(table.columns) == ["eth", "hotel", "sum of folds"]  # FOLDS order
    assert table.loc["experts", "hotel"] == 3.0  # side by side: the longest expert
    assert table.loc["AMEND part", "hotel"] == pytest.approx(2 + 3 + 0.2)
    assert pd.isna(table.loc["AMEND part", "eth"])  # no experts there
    assert table.loc["pretrain", "sum of folds"] == 4.0
    assert table.loc["baseline@trajectron", "eth"] == 5.0


def test_an_archived_run_reads_only_the_folds_it_ran(tmp_path):
    from amend.io import write_json
    from stages.report import archived_run

    summary = summarise({"eth": PER_FOLD["eth"]}, "backward")
    write_json(tmp_path / "summary.json", summary)
    for fold, metrics in PER_FOLD.items():  # univ: the workspace's, beside the archive's eth
        write_json(tmp_path / "folds" / fold / "ewta.json", metrics)
        write_json(tmp_path / "val" / f"{fold}.json", {"amend": {"top5": {"ade": 0, "fde": 0}}})
    run = archived_run(tmp_path / "summary.json")
    assert set(run["folds"]) == set(run["val"]) == {"eth"}
    assert run["folds"]["eth"] == PER_FOLD["eth"] and run["summary"] == summary


def test_fig2_says_when_the_run_has_no_matrix_of_its_fold(tmp_path):
    from stages.report import fig2

    matrices = Path(__file__).parents[1] / "reports" / "expert_cluster"
    radar = fig2(matrices, "hotel")
    assert radar.axes[0].get_title().endswith("hotel test set")
    missing = fig2(tmp_path, "hotel")
    assert [t.get_text() for t in missing.texts] == ["No AMEND evaluation of hotel in this run"]
    assert not missing.axes
