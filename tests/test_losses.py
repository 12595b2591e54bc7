import math

import pytest
import torch

from amend.losses import (
    categorical_kl,
    class_contrastive_loss,
    concentrations,
    difficulty_contrastive_loss,
    ewta_loss,
    free_bits_kl,
    gaussian2d_log_prob,
    integrate_positions,
    mixture_log_prob,
    mutual_information,
    prototypical_loss,
    sigmoid_anneal,
    velocity_covariance,
)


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


def test_sigmoid_annealer_on_hand_worked_values():
    # KL weight 0 -> 100, centre 400, width 400 / 4 = 100 steps
    assert sigmoid_anneal(400, 0.0, 100.0, center=400, divisor=4) == pytest.approx(50.0)
    expected = 100 / (1 + math.exp(-1))  # one width past the centre
    assert sigmoid_anneal(500, 0.0, 100.0, center=400, divisor=4) == pytest.approx(expected)
    assert sigmoid_anneal(0, 0.0, 100.0, center=400, divisor=4) == pytest.approx(1.7986, abs=1e-3)


def test_mixture_log_prob_on_hand_worked_values():
    # one sample, two components, two steps: densities 0.2 / 0.6 and 0.1 / 0.1
    log_probs = torch.tensor([[[0.2, 0.1], [0.6, 0.1]]]).log()  # (B=1, K=2, T=2)
    equal = torch.tensor([[0.5, 0.5]]).log()
    assert torch.allclose(mixture_log_prob(log_probs, equal), torch.tensor([[0.4, 0.1]]).log())
    skewed = torch.tensor([[0.25, 0.75]]).log()
    expected = torch.tensor([[0.25 * 0.2 + 0.75 * 0.6, 0.1]]).log()
    assert torch.allclose(mixture_log_prob(log_probs, skewed), expected)
    # a weight of 1 on one component gives that component's density
    one = torch.tensor([[0.0, -math.inf]])
    assert torch.allclose(mixture_log_prob(log_probs, one), log_probs[:, 0])


def test_gaussian2d_log_prob_on_hand_worked_values():
    mean = torch.tensor([1.0, -1.0])
    # unit covariance at the mean: -log(2 pi)
    assert gaussian2d_log_prob(mean, torch.eye(2), mean) == pytest.approx(-math.log(2 * math.pi))
    # cov [[4, 2], [2, 2]], det 4, inverse [[0.5, -0.5], [-0.5, 1]]; d = (2, 0): d'S^-1 d = 2
    cov = torch.tensor([[4.0, 2.0], [2.0, 2.0]])
    x = mean + torch.tensor([2.0, 0.0])
    expected = -math.log(2 * math.pi) - 0.5 * math.log(4.0) - 0.5 * 2.0
    assert gaussian2d_log_prob(mean, cov, x) == pytest.approx(expected)


def test_single_integrator_accumulates_means_and_covariances():
    # sigma_x = 2, sigma_y = 1, rho = 0.5: cov [[4, 1], [1, 1]] at every step
    log_sigma = torch.tensor([math.log(2.0), 0.0]).expand(3, 2)
    cov = velocity_covariance(log_sigma, torch.full((3,), 0.5))
    assert torch.allclose(cov[0], torch.tensor([[4.0, 1.0], [1.0, 1.0]]))
    velocity = torch.tensor([[1.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    mean, position_cov = integrate_positions(velocity, cov, dt=0.5)
    assert torch.allclose(mean, torch.tensor([[0.5, 0.0], [1.0, 0.0], [1.0, 1.0]]))
    # step t: t independent velocity steps, each dt^2 cov
    for t in range(3):
        assert torch.allclose(position_cov[t], (t + 1) * 0.25 * cov[0])


def test_kl_is_zero_when_q_equals_p_and_matches_a_hand_worked_value():
    logits = torch.randn(5, 25)
    assert torch.allclose(categorical_kl(logits, logits), torch.zeros(5), atol=1e-6)
    q = torch.tensor([[0.5, 0.5]]).log()
    p = torch.tensor([[0.25, 0.75]]).log()
    expected = 0.5 * math.log(0.5 / 0.25) + 0.5 * math.log(0.5 / 0.75)
    assert categorical_kl(q, p).item() == pytest.approx(expected)


def test_free_bits_raise_the_batch_mean_kl_to_its_floor_only():
    assert free_bits_kl(torch.tensor([0.0, 0.1]), 0.07).item() == pytest.approx(0.07)
    assert free_bits_kl(torch.tensor([0.1, 0.3]), 0.07).item() == pytest.approx(0.2)


def test_mutual_information_of_the_batch():
    same = torch.randn(1, 25).expand(8, 25)
    assert mutual_information(same).item() == pytest.approx(0.0, abs=1e-6)
    # two near one-hot rows on different values: H(mean) = log 2, mean H = 0
    apart = torch.tensor([[50.0, 0.0], [0.0, 50.0]])
    assert mutual_information(apart).item() == pytest.approx(math.log(2), abs=1e-6)


def test_class_contrastive_loss_on_hand_worked_values():
    features = torch.tensor([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]], dtype=torch.float64)
    loss = class_contrastive_loss(features, torch.tensor([0, 0, 1]))
    # anchor 0: its positive at logit 1 / 0.1 = 10, the negative at 0; scaled by 0.1 / 0.07
    expected = math.log(1 + math.exp(-10)) / 0.7
    assert loss[0].item() == pytest.approx(expected)
    assert loss[1].item() == pytest.approx(expected)
    assert loss[2].item() == 0.0  # a class of one: no positives


def test_concentrations_on_hand_worked_values():
    prototypes = torch.tensor([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]])
    features = torch.tensor([[1.0, 0], [-1.0, 0], [10.5, 0], [9.5, 0], [20.25, 0], [19.75, 0]])
    labels = torch.tensor([0, 0, 1, 1, 2, 2])
    # mean distances 1, 0.5, 0.25 over log(2 + 10); percentiles 10/90 of (a/4, a/2, a)
    # are 0.3a and 0.9a; clipped (0.3a, 0.5a, 0.9a), rescaled to mean 0.1
    expected = torch.tensor([0.9, 0.5, 0.3]) * 0.1 / (1.7 / 3)
    assert torch.allclose(concentrations(features, labels, prototypes), expected)


def test_prototypical_loss_on_hand_worked_values():
    prototypes = torch.eye(2, dtype=torch.float64)
    phi = torch.tensor([0.1, 0.2], dtype=torch.float64)
    features = torch.tensor([[1.0, 0.0], [1.0, 0.0]], dtype=torch.float64)
    loss = prototypical_loss(features, torch.tensor([0, 1]), prototypes, phi)
    # logits (1 / 0.1, 0 / 0.2) = (10, 0)
    assert loss[0].item() == pytest.approx(math.log(1 + math.exp(-10)))
    assert loss[1].item() == pytest.approx(math.log(math.exp(10) + 1))
