import pytest

from amend.report import flat_metrics, summarise, table1, table1_markdown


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
    traj = table[(table.scope == "paper (5-fold)") & (table.method == "Traj++")].iloc[0]
    assert traj["top5"] == "–"  # the paper has no Top 5 % for Traj++


def test_legacy_tables_say_they_leak():
    summary = summarise(PER_FOLD, "central")
    text = table1_markdown(table1(PER_FOLD, summary), summary)
    assert "LEGACY" in text and "LEAK" in text
    clean = summarise(PER_FOLD, "backward")
    assert "LEAK" not in table1_markdown(table1(PER_FOLD, clean), clean)


def test_flat_metrics_names():
    assert flat_metrics({"ewta": {"all": {"ade": 1}}}, "mean.") == {"mean.ewta.all.ade": 1.0}
