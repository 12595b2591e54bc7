import pytest
import torch

from amend.config import BackboneConfig, TrainConfig
from amend.models.registry import build_backbone
from amend.train import fit, next_n, trajectory_validation

TINY = TrainConfig(max_steps=18, batch_size=128, ewta_patience=1, stop_patience=1)  # 3 epochs


def test_next_n_goes_from_20_down_to_1():
    sequence = [20]
    while sequence[-1] > 1:
        sequence.append(next_n(sequence[-1]))
    # floor(20*0.8)=16, floor(12.8)=12, floor(9.6)=9, floor(7.2)=7, 5, 4, 3, 2, 1
    assert sequence == [20, 16, 12, 9, 7, 5, 4, 3, 2, 1]
    assert next_n(1) == 1


def _fit(hotel, seed, cfg=TINY, weights=None):
    torch.manual_seed(123)  # the init is the caller's; fit seeds order, dropout, rotation
    model = build_backbone(BackboneConfig())
    train, val = hotel.select(slice(0, 768)), hotel.select(slice(768, 1024))
    validate = trajectory_validation(val, 512)
    return fit(
        model, train, cfg, validate=validate, seed=seed, n_start=20, augment_deg=15, weights=weights
    )


def test_same_seed_same_result(hotel):
    first, second = _fit(hotel, 0), _fit(hotel, 0)
    assert [e.row() | {"seconds": 0} for e in first.history] == [
        e.row() | {"seconds": 0} for e in second.history
    ]
    for key, value in first.state_dict.items():
        assert torch.equal(value, second.state_dict[key])


def test_schedule_follows_validation(hotel):
    cfg = TrainConfig(max_steps=36, batch_size=256, ewta_patience=1, stop_patience=2, lr=3e-3)
    result = _fit(hotel, 1, cfg)
    # replay the rule on the recorded validation scores
    n, best, stale = 20, float("inf"), 0
    for epoch in result.history:
        assert epoch.n == n
        score = epoch.val["val_ade"] + epoch.val["val_fde"]
        if score < best:
            best, stale = score, 0
            continue
        stale += 1
        if n > 1 and stale >= cfg.ewta_patience:
            n, stale = next_n(n), 0
    best_epoch = min(result.history, key=lambda e: e.val["val_score"]).epoch
    assert result.best_epoch == best_epoch
    assert result.history[-1].n <= result.history[0].n


def test_lr_decays_per_iteration(hotel):
    cfg = TrainConfig(max_steps=6, batch_size=256, lr_decay=0.9, stop_patience=5)
    result = _fit(hotel, 0, cfg)
    # 768 training samples / 256 = 3 iterations per epoch
    assert abs(result.history[1].lr - 1e-3 * 0.9**3) < 1e-12


def test_budget_is_in_steps(hotel):
    # 768 samples / 256 = 3 steps per epoch; 7 steps round up to 3 whole epochs
    cfg = TrainConfig(max_steps=7, batch_size=256, stop_patience=50, ewta_patience=50)
    assert len(_fit(hotel, 0, cfg).history) == 3


def test_weighted_validation_is_the_weighted_mean(hotel):
    from amend.train import evaluate

    torch.manual_seed(0)
    model = build_backbone(BackboneConfig())
    val = hotel.select(slice(0, 64))
    ade, fde = evaluate(model, val, 64)
    weights = torch.zeros(64)
    weights[:16] = 2.0  # only the first 16 samples count
    result = trajectory_validation(val, 32, weights)(model)
    assert result["val_ade"] == pytest.approx(ade[:16].mean().item(), rel=1e-6)
    assert result["val_fde"] == pytest.approx(fde[:16].mean().item(), rel=1e-6)
    assert result["val_score"] == pytest.approx(result["val_ade"] + result["val_fde"])
    plain = trajectory_validation(val, 64)(model)
    assert plain["val_ade"] == pytest.approx(ade.mean().item(), rel=1e-6)
