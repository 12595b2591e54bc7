"""The Transformer backbone: the interface AMEND uses, its masking, and that it trains."""

import dataclasses

import torch

from amend.config.backbone import BackboneConfig
from amend.config.train import TrainConfig
from amend.data import T_PRED
from amend.io import save_checkpoint
from amend.models.registry import backbone_config, build_backbone, load_backbone
from amend.moe.router import Router
from amend.train import fit, trajectory_validation


def _model(**settings):
    torch.manual_seed(0)
    return build_backbone(BackboneConfig(name="transformer"), settings)


def test_interface_shapes_and_the_router_on_its_encoder(hotel):
    model = _model(latent_dim=32, heads=2)
    batch = hotel.select(slice(0, 7))
    assert model.encode(batch).shape == (7, 32)
    assert model.predict(batch).shape == (7, 20, T_PRED, 2)
    assert model.loss(batch, 20).shape == (7,)
    assert Router(model.encoder, 3)(batch).shape == (7, 3)  # AMEND's router reuses it


def test_steps_before_the_first_observation_are_not_seen(hotel):
    model = _model().eval()
    batch = hotel.select(slice(0, 16))
    batch = dataclasses.replace(batch, first=torch.full_like(batch.first, 3))  # 5 observed
    unseen = torch.arange(batch.x_hist.shape[1]) < batch.first[:, None]  # (B, T_obs)
    noise = torch.randn_like(batch.x_hist) * unseen[..., None]
    moved = dataclasses.replace(batch, x_hist=batch.x_hist + noise, x_nbr=batch.x_nbr + noise)
    with torch.no_grad():
        assert torch.allclose(model.encode(batch), model.encode(moved), atol=1e-5)
        assert not torch.allclose(model.encode(batch), model.encode(dataclasses.replace(
            batch, x_hist=batch.x_hist + torch.randn_like(batch.x_hist))), atol=1e-3)  # fmt: skip


def test_it_trains_with_the_shared_loop_and_reloads(hotel, tmp_path):
    model = _model()
    train, val = hotel.select(slice(0, 768)), hotel.select(slice(768, 1024))
    cfg = TrainConfig(max_steps=12, batch_size=128, ewta_patience=1, stop_patience=1)
    validate = trajectory_validation(val, 4096)
    before = validate(model)["val_fde"]
    result = fit(model, train, cfg, validate=validate, seed=0, n_start=model.n_start)
    model.load_state_dict(result.state_dict)
    assert validate(model)["val_fde"] < before
    save_checkpoint(
        tmp_path / "m.pt", model.state_dict(), backbone_config(model.config, model.settings)
    )
    loaded = load_backbone(tmp_path / "m.pt").eval()
    batch = val.select(slice(0, 8))
    with torch.no_grad():
        assert torch.equal(loaded.predict(batch), model.eval().predict(batch))
