import math

import numpy as np
import torch

from amend.config.backbone import BackboneConfig
from amend.config.data import DataConfig
from amend.data import DT_S, T_HIST, T_PRED
from amend.data.batches import batches, to_world
from amend.data.folds import model_inputs
from amend.io import load_checkpoint, save_checkpoint
from amend.models.registry import build_backbone


def test_interface_shapes(hotel):
    model = build_backbone(BackboneConfig())
    batch = hotel.select(slice(0, 7))
    assert model.encode(batch).shape == (7, 64)
    assert model.feature(batch).shape == (7, 232)
    assert model.predict(batch).shape == (7, 20, T_PRED, 2)
    assert model.loss(batch, 20).shape == (7,)


def test_forward_backward_on_real_samples(hotel):
    model = build_backbone(BackboneConfig())
    model.loss(hotel.select(slice(0, 256)), 5).mean().backward()
    grads = [p.grad for p in model.parameters()]
    assert all(g is not None and torch.isfinite(g).all() for g in grads)
    assert sum(g.abs().sum() for g in grads) > 0


def test_constant_velocity_hypothesis_maps_back_to_the_world():
    # One agent walking straight at 1.2 m/s along world direction 30 degrees, so heading
    # normalisation rotates it by 60 degrees; a constant-velocity hypothesis in the agent
    # frame must land on the true future positions in the world frame.
    heading = math.radians(30)
    v = 1.2 * np.array([math.cos(heading), math.sin(heading)])
    steps = np.arange(-(T_HIST - 1), T_PRED + 1)[:, None] * DT_S * v + np.array([4.0, -2.0])
    hist = np.concatenate([steps[:T_HIST], np.tile(v, (T_HIST, 1)), np.zeros((T_HIST, 2))], 1)
    samples = {
        "hist_m": hist[None],
        "first": np.array([0]),
        "fut_m": steps[T_HIST:][None],
        "nbr_sample": np.zeros(0, dtype=np.int64),
        "nbr_hist_m": np.zeros((0, T_HIST, 6)),
        "nbr_mask": np.zeros((0, T_HIST), dtype=bool),
    }
    inputs = model_inputs(samples, DataConfig())
    rot, origin = torch.from_numpy(inputs["rot"]), torch.from_numpy(inputs["origin"])
    # agent frame: the velocity points along +y
    speed = 1.2 * DT_S * torch.arange(1, T_PRED + 1.0)
    cv = torch.stack([torch.zeros(T_PRED), speed], -1)[None, None]  # (1, 1, T_pred, 2)
    world = to_world(cv, rot, origin)[0, 0]
    assert torch.allclose(world, torch.from_numpy(samples["fut_m"][0]).float(), atol=1e-5)
    assert np.allclose(inputs["y"][0], cv[0, 0].numpy(), atol=1e-5)


def test_weight_zero_samples_do_not_move_the_parameters(hotel):
    model = build_backbone(BackboneConfig()).eval()  # eval: no dropout randomness
    batch = hotel.select(slice(0, 8))
    other = hotel.select(torch.tensor([0, 1, 2, 3, 100, 200, 300, 400]))  # last 4 differ
    weights = torch.tensor([1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0])

    def grads(b):
        model.zero_grad()
        (model.loss(b, 3) * weights).mean().backward()
        return [p.grad.clone() for p in model.parameters()]

    for a, b in zip(grads(batch), grads(other), strict=True):
        assert torch.equal(a, b)


def test_checkpoint_round_trip(hotel, tmp_path):
    model = build_backbone(BackboneConfig(dropout=0.1)).eval()
    path = tmp_path / "model.pt"
    save_checkpoint(path, model.state_dict(), BackboneConfig(dropout=0.1).model_dump())
    checkpoint = load_checkpoint(path)
    rebuilt = build_backbone(BackboneConfig(**checkpoint["config"])).eval()
    rebuilt.load_state_dict(checkpoint["state_dict"])
    batch = next(batches(hotel, 64))
    assert torch.equal(model.predict(batch), rebuilt.predict(batch))


def test_masked_lstm_equals_the_lstm_run_on_each_valid_suffix():
    from amend.models.encoder import MaskedLSTM

    torch.manual_seed(0)
    lstm = MaskedLSTM(6, 32)
    x, first = torch.randn(5, 8, 6), torch.tensor([0, 1, 3, 6, 7])
    with torch.no_grad():
        out = lstm(x, first)
        for b in range(5):
            _, (h, _) = lstm.lstm(x[b : b + 1, first[b] :])  # the valid steps alone
            assert torch.allclose(out[b], h[0, 0], atol=1e-6), b
        # what comes before the first valid step does not matter
        changed = x.clone()
        changed[4, :7] = 100.0
        assert torch.allclose(lstm(changed, first)[4], out[4], atol=1e-6)
        assert not torch.allclose(lstm(changed, torch.zeros_like(first))[4], out[4])
