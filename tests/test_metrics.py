"""amend.metrics against values worked out by hand (DESIGN §2-3)."""

from __future__ import annotations

import pytest
import torch

from amend.metrics import (
    aggregate_folds,
    bootstrap_tails,
    min_ade_fde,
    percentile_interval,
    relative,
    routing_accuracy,
    tail_indices,
    tail_table,
    value_at_risk,
)

NAN = float("nan")


def _two_samples() -> tuple[torch.Tensor, torch.Tensor]:
    """2 samples, K = 2 hypotheses, T_pred = 2 steps; errors are 3-4-5 triangles."""
    gt = torch.tensor([[[0.0, 0.0], [0.0, 0.0]], [[1.0, 1.0], [2.0, 2.0]]])  # (N, T, 2)
    offsets = torch.tensor(
        [
            # sample 0: hyp 0 errors (0, 5) -> ADE 2.5, FDE 5; hyp 1 errors (3, 3) -> 3, 3
            [[[0.0, 0.0], [3.0, 4.0]], [[3.0, 0.0], [0.0, 3.0]]],
            # sample 1: hyp 0 errors (10, 0) -> ADE 5, FDE 0; hyp 1 errors (1, 1) -> 1, 1
            [[[6.0, 8.0], [0.0, 0.0]], [[0.0, 1.0], [0.0, -1.0]]],
        ]
    )  # (N, K, T, 2)
    return gt[:, None] + offsets, gt


def test_min_ade_fde_takes_the_two_minima_independently() -> None:
    pred, gt = _two_samples()
    ade, fde = min_ade_fde(pred, gt)
    # sample 0: min ADE 2.5 from hyp 0, min FDE 3 from hyp 1
    # sample 1: min ADE 1 from hyp 1, min FDE 0 from hyp 0
    torch.testing.assert_close(ade, torch.tensor([2.5, 1.0]))
    torch.testing.assert_close(fde, torch.tensor([3.0, 0.0]))


@pytest.mark.parametrize("which", ["pred", "gt"])
def test_min_ade_fde_rejects_nan(which: str) -> None:
    pred, gt = _two_samples()
    (pred if which == "pred" else gt)[1, ..., 0, 0] = NAN
    with pytest.raises(ValueError, match="NaN"):
        min_ade_fde(pred, gt)


def test_tail_indices_take_the_hardest_last() -> None:
    difficulty = torch.tensor([0.5, 0.1, 0.9, 0.3])
    # ascending: 0.1 (1), 0.3 (3), 0.5 (0), 0.9 (2); int(4 * 50 / 100) = 2 -> [0, 2]
    assert tail_indices(difficulty, 50).tolist() == [0, 2]
    # int(4 * 25 / 100) = 1 -> the single hardest
    assert tail_indices(difficulty, 25).tolist() == [2]


def test_tail_ties_count_the_later_sample_as_harder() -> None:
    difficulty = torch.tensor([0.2, 0.7, 0.7, 0.1])
    # stable ascending: 0.1 (3), 0.2 (0), 0.7 (1), 0.7 (2): the last one is index 2
    assert tail_indices(difficulty, 25).tolist() == [2]
    assert tail_indices(difficulty, 50).tolist() == [1, 2]
    # many ties on either side of the cut: int(10 * 30 / 100) = 3 -> indices 7, 8, 9
    assert tail_indices(torch.ones(10), 30).tolist() == [7, 8, 9]


def test_tail_count_truncates() -> None:
    # int(N * k / 100): 100 -> 1, 199 -> 1 (1.99), 200 -> 2, 34 samples at 3 % -> 1 (1.02)
    assert len(tail_indices(torch.arange(100.0), 1)) == 1
    assert len(tail_indices(torch.arange(199.0), 1)) == 1
    assert len(tail_indices(torch.arange(200.0), 1)) == 2
    assert tail_indices(torch.arange(34.0), 3).tolist() == [33]


def test_empty_tail_is_an_error() -> None:
    # int(99 * 1 / 100) = int(0.99) = 0
    with pytest.raises(ValueError, match="selects none"):
        tail_indices(torch.arange(99.0), 1)


def test_tail_indices_reject_nan() -> None:
    with pytest.raises(ValueError, match="NaN"):
        tail_indices(torch.tensor([0.1, NAN, 0.3]), 50)


def _shuffled(values: list[float]) -> torch.Tensor:
    generator = torch.Generator().manual_seed(0)
    tensor = torch.tensor(values)
    return tensor[torch.randperm(len(values), generator=generator)]


@pytest.mark.parametrize(
    ("n", "expected"),
    [
        # e = 0..N-1 distinct: count(E >= e_i) = N - i must be <= 0.03 N.
        (100, 97.0),  # 100 - i <= 3 -> i = 97: the 98th smallest (= FEND's sort(e)[97])
        (50, 49.0),  # 50 - i <= 1.5 -> i = 49 (FEND's int(48.5) = 48 would differ)
        (150, 146.0),  # 150 - i <= 4.5 -> i = 146
        (34, 33.0),  # 34 - i <= 1.02 -> i = 33: the smallest N with a defined VaR97
    ],
)
def test_value_at_risk_by_the_paper_definition(n: int, expected: float) -> None:
    assert value_at_risk(_shuffled([float(i) for i in range(n)])).item() == expected


def test_value_at_risk_other_level() -> None:
    # VaR90 of 0..9: 10 - i <= 1 -> i = 9; of 0..19: 20 - i <= 2 -> i = 18
    assert value_at_risk(torch.arange(10.0), 0.9).item() == 9.0
    assert value_at_risk(torch.arange(20.0), 0.9).item() == 18.0


def test_value_at_risk_with_ties_below_the_cut() -> None:
    values = [float(i) for i in range(100)]
    values[97] = 96.0  # sorted: ..., 95, 96, 96, 98, 99
    # count(E >= 96) = 4 > 3; count(E >= 98) = 2 <= 3 -> 98
    assert value_at_risk(_shuffled(values)).item() == 98.0
    values = [float(i) for i in range(100)]
    values[98] = 97.0  # sorted: ..., 96, 97, 97, 99
    # count(E >= 96) = 4 > 3; count(E >= 97) = 3 <= 3 -> 97
    assert value_at_risk(_shuffled(values)).item() == 97.0


def test_value_at_risk_with_ties_at_the_top() -> None:
    # 95 distinct values 0..94, then five errors tied at 200.
    # count(E >= 200) = 5 > 3 and no observed value is larger, so no observed e satisfies
    # P(E >= e) <= 0.03. The paper calls VaR97 the 0.97 quantile, which is 200 here (so is
    # FEND's sort(e)[int(0.97 * 100)] = sort(e)[97] = 200); 100 samples are plenty.
    values = [float(i) for i in range(95)] + [200.0] * 5
    assert value_at_risk(_shuffled(values)).item() == 200.0


def test_value_at_risk_of_a_constant_is_the_constant() -> None:
    assert value_at_risk(torch.full((100,), 0.25)).item() == 0.25


def test_value_at_risk_needs_enough_samples() -> None:
    # 33 samples: 0.03 * 33 = 0.99 < 1, so even the maximum has P(E >= max) = 1/33 > 0.03
    with pytest.raises(ValueError):
        value_at_risk(torch.arange(33.0))


def test_value_at_risk_error_states_the_true_minimum() -> None:
    # the smallest N with 0.03 N >= 1 is ceil(33.33) = 34 (34 samples work, see above)
    with pytest.raises(ValueError) as error:
        value_at_risk(torch.arange(33.0))
    assert "at least 34 samples" in str(error.value)


def test_value_at_risk_rejects_nan() -> None:
    values = torch.arange(100.0)
    values[5] = NAN
    with pytest.raises(ValueError, match="NaN"):
        value_at_risk(values)


def _hundred() -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """ade_i = i + 1, fde_i = 2 (i + 1), difficulty decreasing: sample 0 is the hardest."""
    index = torch.arange(100, dtype=torch.float64)
    return index + 1, 2 * (index + 1), 99 - index


def test_tail_table_by_hand() -> None:
    ade, fde, difficulty = _hundred()
    table = tail_table(ade, fde, difficulty)
    assert set(table) == {"all", "top1", "top3", "top5", "var97"}
    assert all(set(row) == {"ade", "fde"} for row in table.values())
    # all: mean of 1..100 = 50.5 (fde 101)
    assert table["all"] == pytest.approx({"ade": 50.5, "fde": 101.0})
    # the hardest are samples 0, 1, 2, ...: top1 = {1}, top3 = {1, 2, 3}, top5 = {1..5}
    assert table["top1"] == pytest.approx({"ade": 1.0, "fde": 2.0})
    assert table["top3"] == pytest.approx({"ade": 2.0, "fde": 4.0})
    assert table["top5"] == pytest.approx({"ade": 3.0, "fde": 6.0})
    # VaR97 ignores difficulty: the 98th smallest of 1..100 is 98 (fde 196)
    assert table["var97"] == pytest.approx({"ade": 98.0, "fde": 196.0})


@pytest.mark.parametrize("which", [0, 1, 2])
def test_tail_table_rejects_nan(which: int) -> None:
    inputs = list(_hundred())
    inputs[which][10] = NAN
    with pytest.raises(ValueError, match="NaN"):
        tail_table(*inputs)


def _table(all_ade: float, all_fde: float) -> dict[str, dict[str, float]]:
    return {
        "all": {"ade": all_ade, "fde": all_fde},
        "top1": {"ade": 0.6, "fde": 1.6},
        "top3": {"ade": 0.5, "fde": 1.2},
        "top5": {"ade": 0.4, "fde": 0.8},
        "var97": {"ade": 0.7, "fde": 1.5},
    }


def test_relative_divides_by_all() -> None:
    result = relative(_table(0.2, 0.4))
    assert set(result) == {"top1", "top3", "top5"}
    # 0.6 / 0.2 = 3, 1.6 / 0.4 = 4; 0.5 / 0.2 = 2.5, 1.2 / 0.4 = 3; 0.4 / 0.2 = 2, 0.8 / 0.4 = 2
    assert result["top1"] == pytest.approx({"ade": 3.0, "fde": 4.0})
    assert result["top3"] == pytest.approx({"ade": 2.5, "fde": 3.0})
    assert result["top5"] == pytest.approx({"ade": 2.0, "fde": 2.0})


def test_relative_rejects_nan() -> None:
    # the module promises that every function rejects NaN instead of returning it
    with pytest.raises(ValueError, match="NaN"):
        relative(_table(NAN, 0.4))


def test_aggregate_folds_plain_and_weighted_means() -> None:
    per_fold = {
        "eth": {"all": {"ade": 1.0, "fde": 2.0}, "top1": {"ade": 4.0, "fde": 8.0}},
        "univ": {"all": {"ade": 3.0, "fde": 6.0}, "top1": {"ade": 2.0, "fde": 4.0}},
    }
    n_test = {"eth": 100, "univ": 300, "hotel": 5}  # folds not in per_fold are ignored
    result = aggregate_folds(per_fold, n_test)
    # mean: (1 + 3) / 2 = 2, (2 + 6) / 2 = 4; top1 (4 + 2) / 2 = 3, (8 + 4) / 2 = 6
    assert result["mean"]["all"] == pytest.approx({"ade": 2.0, "fde": 4.0})
    assert result["mean"]["top1"] == pytest.approx({"ade": 3.0, "fde": 6.0})
    # weighted: (1*100 + 3*300) / 400 = 2.5, (2*100 + 6*300) / 400 = 5
    # top1: (4*100 + 2*300) / 400 = 2.5, (8*100 + 4*300) / 400 = 5
    assert result["weighted"]["all"] == pytest.approx({"ade": 2.5, "fde": 5.0})
    assert result["weighted"]["top1"] == pytest.approx({"ade": 2.5, "fde": 5.0})


def test_aggregate_folds_rejects_nan() -> None:
    per_fold = {"eth": {"all": {"ade": NAN}}, "hotel": {"all": {"ade": 1.0}}}
    with pytest.raises(ValueError, match="NaN"):
        aggregate_folds(per_fold, {"eth": 1, "hotel": 1})


def test_routing_accuracy_counts_ties_as_correct() -> None:
    selected = torch.tensor([0, 1, 2, 1])
    errors = torch.tensor(
        [
            [1.0, 2.0, 3.0],  # picks 0 = best -> correct
            [2.0, 2.0, 5.0],  # picks 1, tied with 0 for best -> correct
            [0.5, 0.4, 0.6],  # picks 2, best is 1 -> wrong
            [1.0, 3.0, 2.0],  # picks 1, best is 0 -> wrong
        ]
    )
    assert routing_accuracy(selected, errors) == pytest.approx(0.5)  # 2 of 4
    assert routing_accuracy(torch.tensor([0, 0, 1, 0]), errors) == pytest.approx(1.0)


def test_routing_accuracy_rejects_nan() -> None:
    errors = torch.tensor([[1.0, NAN], [0.5, 0.2]])
    with pytest.raises(ValueError, match="NaN"):
        routing_accuracy(torch.tensor([0, 1]), errors)


def test_bootstrap_of_constant_errors_is_that_constant_and_identical_methods_pair_to_zero():
    difficulty = torch.rand(200, generator=torch.Generator().manual_seed(0))
    constant = torch.full((200,), 0.5)
    varied = torch.rand(200, generator=torch.Generator().manual_seed(1))
    errors = {"a": (constant, constant), "b": (varied, varied), "c": (varied, varied)}
    replicates = bootstrap_tails(errors, difficulty, n_resamples=50, seed=0)
    assert set(replicates["a"]) == {"all", "top1", "top3", "top5"}
    for row, block in replicates["a"].items():
        assert block["fde"].shape == (50,)
        assert percentile_interval(block["fde"]) == pytest.approx((0.5, 0.5)), row
        assert torch.equal(replicates["b"][row]["ade"], replicates["c"][row]["ade"])  # paired
    again = bootstrap_tails(errors, difficulty, n_resamples=50, seed=0)
    assert torch.equal(again["b"]["top5"]["fde"], replicates["b"]["top5"]["fde"])


def test_bootstrap_tail_is_chosen_again_in_every_resample():
    # error = difficulty: Top 1 % of 100 is the resample's hardest sample, which is the
    # hardest of all (99) when the resample holds it: probability 1 - 0.99^100 = 0.634
    difficulty = torch.arange(100, dtype=torch.float32)
    errors = {"m": (difficulty, difficulty)}
    top1 = bootstrap_tails(errors, difficulty, n_resamples=4000, seed=0)["m"]["top1"]["fde"]
    assert (top1 == 99).float().mean().item() == pytest.approx(1 - 0.99**100, abs=0.03)
    assert top1.max().item() == 99 and top1.min().item() >= 90


def test_bootstrap_interval_of_a_three_sample_tail_is_wide():
    generator = torch.Generator().manual_seed(0)
    difficulty, fde = torch.rand(364, generator=generator), torch.rand(364, generator=generator)
    replicates = bootstrap_tails({"m": (fde, fde)}, difficulty, n_resamples=1000, seed=0)["m"]
    low, high = percentile_interval(replicates["top1"]["fde"])  # int(364 / 100) = 3 samples
    all_low, all_high = percentile_interval(replicates["all"]["fde"])
    assert low < tail_table(fde, fde, difficulty)["top1"]["fde"] < high
    assert high - low > 5 * (all_high - all_low)
    with pytest.raises(ValueError, match="Top 1% of 50 samples selects none"):
        bootstrap_tails({"m": (fde[:50], fde[:50])}, difficulty[:50], n_resamples=10, seed=0)
