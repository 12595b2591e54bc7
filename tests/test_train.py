import pytest
import torch

from amend.config.backbone import BackboneConfig
from amend.config.train import TrainConfig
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


def _fit(hotel, seed, cfg=TINY, weights=None, name="ewta", **options):
    torch.manual_seed(123)  # the init is the caller's; fit seeds order, dropout, rotation
    model = build_backbone(BackboneConfig(name=name))
    train, val = hotel.select(slice(0, 768)), hotel.select(slice(768, 1024))
    validate = trajectory_validation(val, 512)
    return fit(
        model,
        train,
        cfg,
        validate=validate,
        seed=seed,
        n_start=20,
        augment_deg=15,
        weights=weights,
        **options,
    )


def _same(first, second):
    assert [e.row() | {"seconds": 0} for e in first.history] == [
        e.row() | {"seconds": 0} for e in second.history
    ]
    assert first.best_epoch == second.best_epoch
    for key, value in first.state_dict.items():
        assert torch.equal(value, second.state_dict[key])


def test_same_seed_same_result(hotel):
    _same(_fit(hotel, 0), _fit(hotel, 0))


class Interrupt(Exception):
    pass


def _interrupt_after(epoch):
    def on_epoch(record):
        if record.epoch == epoch:
            raise Interrupt

    return on_epoch


RESUMABLE = TrainConfig(max_steps=24, batch_size=128, ewta_patience=1, stop_patience=9)  # 4 epochs


@pytest.mark.parametrize("name", ["ewta", "trajectron"])
def test_an_interrupted_training_resumes_to_the_same_result(hotel, tmp_path, name):
    whole = _fit(hotel, 0, RESUMABLE, name=name, checkpoints=tmp_path / "whole")
    assert len(whole.history) == 4 and not list((tmp_path / "whole").iterdir())
    with pytest.raises(Interrupt):
        _fit(hotel, 0, RESUMABLE, name=name, checkpoints=tmp_path, on_epoch=_interrupt_after(2))
    assert len(list(tmp_path.glob("*.pt"))) == 1
    seen = []
    resumed = _fit(hotel, 0, RESUMABLE, name=name, checkpoints=tmp_path, on_epoch=seen.append)
    _same(whole, resumed)
    assert [e.epoch for e in seen] == [1, 2, 3, 4]  # the saved epochs first
    assert [e.seconds for e in seen[:2]] == [e.seconds for e in resumed.history[:2]]
    assert not list(tmp_path.glob("*.pt"))


def test_a_training_with_another_start_does_not_resume(hotel, tmp_path):
    with pytest.raises(Interrupt):
        _fit(hotel, 0, RESUMABLE, checkpoints=tmp_path, on_epoch=_interrupt_after(2))
    saved = list(tmp_path.glob("*.pt"))
    other = _fit(hotel, 1, RESUMABLE, checkpoints=tmp_path)
    _same(other, _fit(hotel, 1, RESUMABLE))
    assert list(tmp_path.glob("*.pt")) == saved  # seed 0's state is left for its own resume


def test_checkpoints_refuse_an_epoch_start(hotel, tmp_path):
    with pytest.raises(ValueError, match="epoch_start"):
        _fit(hotel, 0, checkpoints=tmp_path, epoch_start=lambda epoch: None)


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
