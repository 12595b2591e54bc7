import pytest
import torch

from amend.beyond.select import best, tail_score
from amend.beyond.weighting import difficulty_percentile, difficulty_weights
from amend.metrics import tail_indices


def test_the_hardest_sample_weighs_one_plus_beta_the_easiest_one():
    difficulty = torch.tensor([3.0, 1.0, 2.0])
    assert difficulty_percentile(difficulty).tolist() == [1.0, 0.0, 0.5]
    assert difficulty_weights(difficulty, 2.0).tolist() == [3.0, 1.0, 2.0]
    assert difficulty_weights(difficulty, 0.0).tolist() == [1.0, 1.0, 1.0]  # plain EWTA


def test_tied_difficulties_rank_in_sample_order_as_the_tail_does():
    difficulty = torch.tensor([1.0, 1.0, 0.0, 1.0])
    assert difficulty_percentile(difficulty).tolist() == pytest.approx([1 / 3, 2 / 3, 0.0, 1.0])
    assert tail_indices(difficulty, 25).tolist() == [3]  # the last of the ties is the hardest


def test_the_choice_is_the_lowest_validation_tail_score_first_listed_on_ties():
    difficulty = torch.arange(100.0)
    ade, fde = torch.zeros(100), torch.zeros(100)
    ade[95:], fde[95:] = 1.0, 2.0  # the Top 5 %: the 5 hardest samples
    assert tail_score(ade, fde, difficulty) == pytest.approx(3.0)
    assert best({1.0: 0.5, 3.0: 0.4, 5.0: 0.4}) == 3.0
