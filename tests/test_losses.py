import math

import pytest
import torch

from amend.losses import difficulty_contrastive_loss, ewta_loss


def _offset_hypotheses(k: int = 20, t: int = 12) -> tuple[torch.Tensor, torch.Tensor]:
    """Hypothesis j is the ground truth shifted by (j + 1) m in x at every step."""
    gt = torch.randn(1, t, 2)
    offsets = torch.arange(1.0, k + 1).view(1, k, 1, 1) * torch.tensor([1.0, 0.0])
    return (gt[:, None] + offsets).requires_grad_(), gt


def test_ewta_loss_keeps_the_n_best_per_step():
    pred, gt = _offset_hypotheses()
    # errors per step are 1, 2, ..., 20 m; 12 steps
    assert torch.isclose(ewta_loss(pred, gt, 20), torch.tensor([210.0 * 12]))  # 1+..+20 = 210
    assert torch.isclose(ewta_loss(pred, gt, 5), torch.tensor([15.0 * 12]))  # 1+..+5 = 15
    assert torch.isclose(ewta_loss(pred, gt, 1), torch.tensor([12.0]))


def test_ewta_loss_n1_has_gradient_only_on_the_winner():
    pred, gt = _offset_hypotheses()
    ewta_loss(pred, gt, 1).sum().backward()
    grad = pred.grad[0]  # (K, T, 2)
    # d|p - g| / dp_x = +1 for the winner (offset +1 m in x) at every step, 0 elsewhere
    assert torch.allclose(grad[0, :, 0], torch.ones(12))
    assert torch.all(grad[1:] == 0)


def test_ewta_loss_per_step_winners_may_differ():
    gt = torch.zeros(1, 2, 2)
    pred = torch.tensor([[[[1.0, 0.0], [5.0, 0.0]], [[3.0, 0.0], [2.0, 0.0]]]])  # (1, 2, 2, 2)
    # step 1: errors 1, 3 -> 1; step 2: errors 5, 2 -> 2
    assert torch.isclose(ewta_loss(pred, gt, 1), torch.tensor([3.0]))


# three orthogonal features: every kept logit is 0, so log softmax = −log(#kept)
ORTHOGONAL = torch.eye(3)
LOG2 = math.log(2) / 0.7  # (temperature / base temperature) = 0.1 / 0.07


def test_contrastive_loss_on_hand_worked_values():
    # d: 0 and 0.05 are positives of each other (gap < 0.1), 5.0 a negative of both (> 2)
    loss = difficulty_contrastive_loss(ORTHOGONAL, torch.tensor([0.0, 0.05, 5.0]))
    # anchors 0 and 1: one positive, one negative -> −(1/0.7) log(1/2); anchor 2: none
    assert loss.tolist() == pytest.approx([LOG2, LOG2, 0.0])
    # two positives and one negative: log softmax −log 3 for each positive
    four = torch.eye(4)
    loss = difficulty_contrastive_loss(four, torch.tensor([0.0, 0.05, 0.09, 5.0]))
    assert loss[0].item() == pytest.approx(math.log(3) / 0.7)
    # an aligned positive pulls the loss towards 0
    aligned = torch.tensor([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]], dtype=torch.float64)
    loss = difficulty_contrastive_loss(aligned, torch.tensor([0.0, 0.05, 5.0]))
    assert loss[0].item() == pytest.approx(math.log1p(math.exp(-10)) / 0.7)


def test_contrastive_loss_leaves_neutral_pairs_out():
    d = torch.tensor([0.0, 0.05, 5.0, 1.0])  # sample 3 is neutral to 0 and 1 (gap 0.95-1)
    for feature in (torch.tensor([1.0, 0, 0, 0]), torch.tensor([0, 0, 0, 1.0])):
        features = torch.cat([torch.eye(4)[:3, :], feature[None]])
        loss = difficulty_contrastive_loss(features, d)
        assert loss[:2].tolist() == pytest.approx([LOG2, LOG2])  # as without sample 3
        assert loss[3].item() == 0.0  # its only kept pair is the negative, no positive


def test_contrastive_loss_is_invariant_to_batch_order_and_finite_without_kept_pairs():
    torch.manual_seed(0)
    features = torch.nn.functional.normalize(torch.randn(16, 8), dim=-1).requires_grad_()
    d = torch.rand(16) * 3
    d[0] = 100.0  # far from all: negatives only
    order = torch.randperm(16)
    loss = difficulty_contrastive_loss(features, d)
    assert torch.allclose(difficulty_contrastive_loss(features[order], d[order]), loss[order])
    alone = difficulty_contrastive_loss(features[:1], d[:1])  # nothing kept at all
    assert alone.tolist() == [0.0]
    (loss.sum() + alone.sum()).backward()
    assert torch.isfinite(features.grad).all()
