import torch

from amend.losses import ewta_loss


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
