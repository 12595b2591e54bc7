import pytest

from amend.report.common import merge_fold, setup_of, summarise
from amend.report.long import long_table
from amend.report.run import Run, legacy_run
from amend.report.tables import (
    protocols_page,
    protocols_table,
    table1,
    table1_page,
    table2,
    table3,
    table3_page,
)
from tests.report.fixtures import AMEND_FOLDS, NAMES, PER_FOLD, SETUP, block, record


def _run(per_fold: dict, derivative: str = "backward", setup: dict | None = None) -> Run:
    return Run(per_fold, summarise(per_fold, derivative, setup))


def test_summary_plain_and_weighted_means():
    summary = summarise(PER_FOLD, "backward")
    # All FDE: eth 1.0, univ 2.0 -> plain (1 + 2) / 2 = 1.5, weighted (100 + 600) / 400 = 1.75
    assert summary["mean"]["ewta"]["all"]["fde"] == pytest.approx(1.5)
    assert summary["weighted"]["ewta"]["all"]["fde"] == pytest.approx(1.75)
    assert summary["mean"]["ewta"]["top1"]["ade"] == pytest.approx(2.0)  # 4 / 2 in both
    assert summary["n_test"] == {"eth": 100, "univ": 300}
    assert summary["protocol"] == {"derivative": "backward", "leaking": False}


def test_the_long_table_holds_numbers_one_per_cell():
    long = long_table(PER_FOLD, summarise(PER_FOLD, "backward")).set_index(["scope", "column"])
    assert list(long.columns) == ["method", "protocol", "ade", "fde", "n"]
    assert long.loc[("univ", "top1"), "fde"] == 8.0 and long.loc[("univ", "top1"), "n"] == 300
    assert long.loc[("5-fold weighted", "all"), "fde"] == pytest.approx(1.75)
    assert long.loc[("5-fold mean", "all"), "n"] == 400
    assert set(long["protocol"]) == {"leak-free"}


def test_table1_cells_and_relative_columns():
    table = table1(_run(PER_FOLD), NAMES)
    eth = table[(table.scope == "eth") & (table.method == "Traj++ EWTA")].iloc[0]
    assert eth["top1"] == "2.00/4.00"
    assert eth["rel_top1"] == "4.0/4.0"  # Top 1 % / All = 2.0 / 0.5 and 4.0 / 1.0
    paper = table[(table.scope == "paper (5-fold)") & (table.method == "Traj++ EWTA")].iloc[0]
    assert paper["all"] == "0.18/0.32"
    traj = table[(table.scope == "paper (5-fold)") & (table.method == "Traj++ (CVAE)")].iloc[0]
    assert traj["top5"] == "–"  # the paper has no Top 5 % for Traj++
    assert set(table[table.scope == "eth"].method) == {"Traj++ EWTA"}


def test_table1_page_computes_its_facts_and_says_when_it_leaks():
    text = table1_page(_run(PER_FOLD, "central"), NAMES)
    assert "LEGACY" in text and "LEAK" in text
    assert "(univ holds 75%)" in text  # 300 of 400 test samples
    assert "eth's Top 1% holds only 1 samples" in text
    assert "LEAK" not in table1_page(_run(PER_FOLD), NAMES)


def test_table1_holds_the_headline_rows_only():
    table = table1(_run(AMEND_FOLDS, setup=SETUP), NAMES)
    assert set(table[table.scope == "eth"].method) == {"Traj++ EWTA", "AMEND"}


def test_merge_fold_joins_stage_files_and_checks_them():
    ewta = {"n_test": 100, "ewta": block(1.0)}
    amend = {"n_test": 100, "amend": block(0.5), "routing_accuracy": {"router": {"ade": 0.4}}}
    merged = merge_fold({"eth/ewta.json": ewta, "eth/amend.json": amend})
    assert set(merged) == {"n_test", "ewta", "amend", "routing_accuracy"}
    recorded = "experiments/x/folds/eth/amend.json"  # errors name the file read
    with pytest.raises(ValueError, match=f"^{recorded}: n_test 99 differs"):
        merge_fold({"eth/ewta.json": ewta, recorded: {**amend, "n_test": 99}})
    with pytest.raises(ValueError, match=r"^eth/x.json: methods \['ewta'\] twice"):
        merge_fold({"eth/ewta.json": ewta, "eth/x.json": {"n_test": 100, "ewta": block(1.0)}})


def test_table2_names_the_source_of_every_row():
    summary = summarise(AMEND_FOLDS, "backward", SETUP)
    recorded = summarise(AMEND_FOLDS, "backward", {**SETUP, "cluster.basis": "trajectory"})
    flat = {"seed": 1, "backbone.name": "transformer", "backbone.dropout": 0.25, **SETUP}
    other = summarise(AMEND_FOLDS, "backward", setup_of({**flat, "train.max_steps": 9}))
    assert other["setup"] == {
        key: value for key, value in flat.items() if key != "backbone.dropout"
    }
    table = table2(
        {"this run": summary, "experiment basis-trajectory": recorded, "experiment t": other}, NAMES
    )
    amend = table[table.rows == "AMEND"]
    assert amend.source.tolist() == ["this run", "experiment basis-trajectory", "experiment t"]
    assert amend["cluster.basis"].tolist() == ["latent", "trajectory", "latent"]
    assert amend["backbone.name"].tolist() == ["ewta", "ewta", "transformer"]  # ewta: default
    cluster = table[table.rows == "AMEND, cluster-based routing (eq. 3)"].iloc[0]
    assert cluster.source == "this run" and cluster["all"] == "0.50/0.75"
    assert "paper (5-fold)" in set(table.source)


def test_table2_takes_routing_rows_from_a_record_when_this_run_has_no_amend_mean():
    partial = summarise({"eth": PER_FOLD["eth"], "univ": AMEND_FOLDS["univ"]}, "backward", SETUP)
    other = summarise(AMEND_FOLDS, "backward", {**SETUP, "expert.alpha": 1.0})
    same = summarise({"univ": AMEND_FOLDS["univ"]}, "backward", SETUP)
    table = table2(
        {"this run": partial, "experiment alpha-1": other, "experiment univ": same}, NAMES
    )
    routing = table[table.rows.str.startswith("AMEND, ")]
    assert set(routing.source) == {"experiment univ"}  # this run's setup, on its own folds
    assert routing["folds"].iloc[0] == "univ"
    assert table[table.rows == "AMEND"].source.tolist() == ["experiment alpha-1", "experiment univ"]


def test_table3_routing_accuracy_per_fold_and_mean():
    run = _run(AMEND_FOLDS, setup=SETUP)
    table = table3(run)
    assert table[table.scope == "eth"].iloc[0]["router"] == "0.50/0.25"
    assert table[table.scope == "5-fold mean"].iloc[0]["cluster"] == "0.25/0.50"
    assert table[table.scope == "paper (average)"].iloc[0]["random"] == "0.33/0.33"
    assert "Table III" in table3_page(run)


def test_protocols_table_puts_the_paper_legacy_and_this_run_side_by_side():
    leaking = {"eth": {"n_test": 100, "ewta": block(3.0)}, "univ": PER_FOLD["univ"]}
    legacy = legacy_run(
        {"legacy": record("central", leaking, name="legacy")},
        {"eth": {"ewta": "legacy"}, "univ": {"ewta": "legacy"}},
        "hotel",
    )
    this = _run(AMEND_FOLDS, setup=SETUP)
    table = protocols_table(this, legacy, NAMES).set_index(["method", "source"])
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
    alone = protocols_page(this, Run({}, None), NAMES)
    assert "| Traj++ EWTA" in alone and "legacy experiments" not in alone


def test_a_method_missing_from_a_fold_has_no_fold_mean():
    partial = {"eth": PER_FOLD["eth"], "univ": AMEND_FOLDS["univ"]}
    run = _run(partial)
    assert set(run.summary["mean"]) == {"ewta"}
    assert set(table1(run, NAMES)[lambda t: t.scope == "univ"].method) == {"Traj++ EWTA", "AMEND"}


def test_a_scored_file_is_a_row_of_table1_under_its_name():
    per_fold = {fold: {**m, "mine": block(3.0)} for fold, m in PER_FOLD.items()}
    table = table1(_run(per_fold), NAMES)
    mine = table[(table.scope == "5-fold mean") & (table.method == "mine")].iloc[0]
    assert mine["all"] == "0.50/3.00"
    assert table[table.scope == "eth"].method.tolist() == ["Traj++ EWTA", "mine"]
