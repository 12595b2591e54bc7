import dataclasses

import torch

from amend.config.backbone import BackboneConfig
from amend.data import T_PRED
from amend.losses import ewta_loss
from amend.models.fend import (
    Settings,
    TrajectoryAutoencoder,
    contrastive_weight,
    n_schedule,
)
from amend.models.registry import build_backbone


def test_fend_schedules():
    assert [n_schedule(e, 20) for e in (1, 5, 6, 10, 11, 15, 16, 20, 21, 25)] == [
        20, 20, 10, 10, 5, 5, 2, 2, 1, 1,
    ]  # fmt: skip
    assert [contrastive_weight(e, 16) for e in (1, 15, 16, 19, 20, 25)] == [0, 0, 1, 1, 0.2, 0.2]


def test_autoencoder_codes_ignore_the_padding_before_the_first_observed_step(hotel):
    torch.manual_seed(0)
    model = TrajectoryAutoencoder().eval()
    full = hotel.select(slice(0, 8))  # test samples: all 8 steps observed
    zeroed, padded = full.x_hist.clone(), full.x_hist.clone()
    zeroed[:, :3], padded[:, :3] = 0.0, 5.0  # as if observed from step 3 on
    first = torch.full_like(full.first, 3)
    batch = dataclasses.replace(full, x_hist=zeroed, first=first)
    with torch.no_grad():
        codes = model.codes(batch)
        again = model.codes(dataclasses.replace(batch, x_hist=padded))
        assert not torch.allclose(codes, model.codes(full))  # the first steps count when observed
        loss = model.loss(batch, 1)
    assert codes.shape == (8, 464)
    assert torch.allclose(codes[:, :232].norm(dim=-1), torch.ones(8))  # each half unit-norm
    assert torch.allclose(codes[:, 232:].norm(dim=-1), torch.ones(8))
    assert torch.allclose(codes, again)
    assert loss.shape == (8,) and (loss > 0).all()


def test_hyper_decoder_scales_are_per_sample_and_start_at_one(hotel):
    torch.manual_seed(0)
    model = build_backbone(BackboneConfig(name="fend"))
    batch = hotel.select(slice(0, 6))
    hyper = model.decoder.hyper(model.feature(batch))
    scales = [scale(hyper) for scale in model.decoder.scales]
    assert all(s.shape == (6, 512) for s in scales)
    assert all(torch.equal(s, torch.ones(6, 512)) for s in scales)  # initialised at 1
    torch.nn.init.normal_(model.decoder.scales[0][1].weight)
    moved = model.decoder.scales[0](hyper)
    assert not torch.allclose(moved[0], moved[1])  # generated per sample
    assert model.predict(batch).shape == (6, 20, T_PRED, 2)


def test_fend_adds_its_terms_from_the_contrastive_epoch_with_momentum_prototypes(hotel):
    torch.manual_seed(0)
    model = build_backbone(BackboneConfig(name="fend"))
    train = hotel.select(slice(0, 512))
    labels = torch.stack([torch.arange(512) % 2, torch.arange(512) % 3], dim=1)
    train = dataclasses.replace(train, label=labels)
    batch = train.select(slice(0, 64))
    model.start_epoch(Settings().contrastive_from - 1, train, 256)
    plain = model.loss(batch, 20)
    model.eval()  # no dropout: the EWTA part is then the same in both calls
    model.start_epoch(Settings().contrastive_from - 1, train, 256)
    with torch.no_grad():
        ewta = ewta_loss(model.trajectories(batch), batch.y, 20)
        assert torch.allclose(model.loss(batch, 20), ewta)
        model.start_epoch(Settings().contrastive_from, train, 256)
        assert [p.shape for p, _ in model.prototypes] == [(2, 232), (3, 232)]
        assert all(abs(phi.mean() - 0.1) < 1e-6 for _, phi in model.prototypes)
        assert (model.loss(batch, 20) > ewta).all()  # cross-entropy and SupCon are positive
    assert plain.shape == (64,)
    before = {k: v.clone() for k, v in model.momentum.items()}
    with torch.no_grad():
        for parameter in model.parameters():
            parameter.add_(1.0)
    model.start_epoch(Settings().contrastive_from + 1, train, 256)
    key = "projection.bias"
    assert torch.allclose(model.momentum[key], before[key] + 0.1)  # m = 0.9
    assert torch.allclose(model.state_dict()[key], before[key] + 1.0)  # weights restored
