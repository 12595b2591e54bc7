import torch

from amend.config import BackboneConfig
from amend.data import T_PRED
from amend.io import load_checkpoint, save_checkpoint
from amend.models.registry import build_backbone, load_backbone


def _model() -> torch.nn.Module:
    torch.manual_seed(0)
    return build_backbone(BackboneConfig(name="trajectron_cvae"))


def test_cvae_draws_distinct_trajectories_of_the_interface_shape(hotel):
    model = _model().eval()
    batch = hotel.select(slice(0, 16))
    with torch.no_grad():
        predicted = model.predict(batch)
    assert predicted.shape == (16, 20, T_PRED, 2)
    assert torch.isfinite(predicted).all()
    # 20 stochastic draws per sample, all different, around the current position
    assert (predicted[:, 1:] != predicted[:, :1]).any(dim=(2, 3)).all()
    assert model.encode(batch).shape == (16, 64)


def test_cvae_loss_trains_and_counts_steps_only_in_training(hotel):
    model = _model().train()
    batch = hotel.select(slice(0, 256))
    optimiser = torch.optim.Adam(model.parameters(), lr=1e-3)
    losses = []
    for _ in range(30):
        loss = model.loss(batch, 20)
        assert loss.shape == (256,) and torch.isfinite(loss).all()
        optimiser.zero_grad()
        loss.mean().backward()
        optimiser.step()
        losses.append(loss.mean().item())
    assert int(model.step) == 30
    assert losses[-1] < losses[0]  # the negative ELBO falls on a fixed batch
    model.eval()
    with torch.no_grad():
        model.loss(batch, 20)
    assert int(model.step) == 30


def test_cvae_checkpoint_keeps_the_annealing_step(hotel, tmp_path):
    model = _model()
    model.loss(hotel.select(slice(0, 64)), 1)
    path = tmp_path / "cvae.pt"
    save_checkpoint(path, model.state_dict(), BackboneConfig(name="trajectron_cvae").model_dump())
    loaded = load_backbone(path)
    assert int(loaded.step) == 1
    assert load_checkpoint(path)["config"]["name"] == "trajectron_cvae"
