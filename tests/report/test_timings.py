import pytest

from amend.report.timings import training_minutes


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
