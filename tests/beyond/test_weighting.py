import pytest
import torch

from amend.beyond.select import best, tail_score
from amend.beyond.weighting import (
    Focal,
    difficulty_percentile,
    difficulty_weights,
    top_weights,
    train_weighted,
)
from amend.config.backbone import BackboneConfig
from amend.config.params import load_params
from amend.config.train import TrainConfig
from amend.metrics import tail_indices
from amend.models.ewta import EWTA
from amend.models.registry import backbone_settings, build_backbone
from amend.train import fit, trajectory_validation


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


def test_a_diverged_candidate_never_wins_and_all_diverged_is_an_error():
    nan = float("nan")
    assert best({0.0: nan, 1.0: 0.5, 3.0: 0.4}) == 3.0  # min() alone would keep the first NaN
    assert best({1.0: 0.5, 3.0: nan}) == 1.0
    with pytest.raises(ValueError, match="no candidate has a finite validation score"):
        best({1.0: nan, 3.0: float("inf")})


def test_the_top_form_boosts_the_hardest_percent_and_at_least_one():
    difficulty = torch.tensor([5.0, 1.0, 9.0, 3.0, 7.0, 2.0, 8.0, 4.0, 6.0, 0.0])
    assert top_weights(difficulty, 20.0, 3.0).tolist() == [1, 1, 4, 1, 1, 1, 4, 1, 1, 1]
    assert top_weights(difficulty, 1.0, 3.0).tolist() == [1, 1, 4, 1, 1, 1, 1, 1, 1, 1]
    assert top_weights(difficulty, 20.0, 0.0).tolist() == [1.0] * 10  # no boost: plain EWTA
    many = torch.rand(37796, generator=torch.Generator().manual_seed(0))
    boosted = torch.nonzero(top_weights(many, 1.0, 3.0) > 1).flatten()
    assert torch.equal(boosted.sort().values, tail_indices(many, 1).sort().values)  # 377


def test_the_focal_form_weighs_each_sample_by_its_own_loss_share(hotel):
    torch.manual_seed(0)
    focal = Focal(BackboneConfig(), backbone_settings("ewta"), gamma=1.0).eval()  # no dropout
    batch = hotel.select(slice(0, 32))
    plain = EWTA.loss(focal, batch, 20)
    loss = focal.loss(batch, 20)
    assert torch.allclose(loss, plain * plain / plain.mean())  # (loss / mean)^1 × loss
    focal.gamma = 0.0
    assert torch.equal(focal.loss(batch, 20), plain)  # γ = 0 is EWTA
    focal.gamma = 2.0
    focal.loss(batch, 20).mean().backward()  # the factor is detached: EWTA's gradient, scaled
    assert all(p.grad is None or torch.isfinite(p.grad).all() for p in focal.parameters())


@pytest.mark.parametrize("form", ["percentile", "focal"])
def test_a_zero_value_trains_the_pretrained_backbone_bit_for_bit(form, hotel, repo):
    # why the weighted stage takes models/pretrain/<fold>.pt for the grid's 0
    params = load_params(repo / "params.yaml")
    tiny = TrainConfig(max_steps=6, batch_size=128, ewta_patience=1, stop_patience=2)
    weighted = params.beyond.weighted.model_copy(update={"form": form})
    beyond = params.beyond.model_copy(update={"weighted": weighted})
    params = params.model_copy(update={"train": tiny, "beyond": beyond})
    train, val = hotel.select(slice(0, 256)), hotel.select(slice(256, 384))
    zero, _ = train_weighted(train, val, params, 0.0)
    torch.manual_seed(params.seed)  # as pretrain: seeded, built, fitted by train_and_test
    plain = build_backbone(params.backbone, params.backbones["ewta"])
    validate = trajectory_validation(val, tiny.eval_batch_size)
    kwargs = {"seed": params.seed, "n_start": plain.n_start, "validate": validate}
    result = fit(plain, train, tiny, augment_deg=params.data.augment_rotation_deg, **kwargs)
    assert len(result.history) == 3  # 2 steps per epoch, 3 epochs
    state = zero.state_dict()
    assert state.keys() == result.state_dict.keys()
    assert all(torch.equal(state[k], v) for k, v in result.state_dict.items())
