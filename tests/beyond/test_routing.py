import math

import torch

from amend.beyond.routing import routed, soft_targets


def test_soft_targets_share_a_sample_between_experts_within_tau():
    targets = soft_targets(torch.tensor([[0.0, 0.1, 5.0]]), temperature_m=0.1)
    expected = torch.tensor([1.0, math.exp(-1), math.exp(-50)])
    assert torch.allclose(targets[0], expected / expected.sum())
    assert torch.allclose(targets.sum(1), torch.ones(1))


def test_routed_errors_are_the_chosen_experts():
    errors = torch.tensor([[1.0, 2.0], [3.0, 4.0]])
    assert routed(errors, torch.tensor([1, 0])).tolist() == [2.0, 3.0]
