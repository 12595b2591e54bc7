import torch

from amend.config.backbone import BackboneConfig
from amend.data import T_PRED
from amend.io import load_checkpoint, save_checkpoint
from amend.models.registry import backbone_config, build_backbone, load_backbone
from amend.models.trajectron import Trajectron, _sample


def _model() -> torch.nn.Module:
    torch.manual_seed(0)
    return build_backbone(BackboneConfig(name="trajectron"))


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
    save_checkpoint(path, model.state_dict(), backbone_config(model.config, model.settings))
    loaded = load_backbone(path)
    assert int(loaded.step) == 1
    assert load_checkpoint(path)["config"]["backbone"]["name"] == "trajectron"


def _decode_with_gru_cell(model, x, z, current):
    """The decoder as nn.GRUCell on cat([x, z, action]) at every step: the reference."""
    zx = torch.cat([x, z], dim=-1)
    h, action = model.init_hidden(zx), model.action0(current)
    means, log_sigmas, corrs = [], [], []
    for _ in range(T_PRED):
        h = model.cell(torch.cat([zx, action], dim=-1), h)
        out = model.gaussian(h)
        mean, log_sigma, corr = out[:, :2], out[:, 2:4], torch.tanh(out[:, 4])
        action = _sample(mean, log_sigma, corr)
        means.append(mean)
        log_sigmas.append(log_sigma)
        corrs.append(corr)
    return torch.stack(means, 1), torch.stack(log_sigmas, 1), torch.stack(corrs, 1)


def test_cvae_decoder_computes_what_a_gru_cell_computes(hotel, monkeypatch):
    """The factored gates give nn.GRUCell's rollouts, loss and gradients on the same draws."""
    model = _model().train()
    for parameter in model.parameters():  # away from the initialisation's symmetries
        parameter.data.add_(0.1 * torch.randn_like(parameter))
    batch = hotel.select(slice(0, 64))

    def run(decode) -> tuple[torch.Tensor, ...]:
        monkeypatch.setattr(Trajectron, "decode", decode)
        model.zero_grad()
        model.step.zero_()
        torch.manual_seed(1)  # the dropout masks and the fed-back draws
        loss = model.loss(batch, 20)
        loss.mean().backward()
        torch.manual_seed(2)
        drawn = model.trajectories(batch)
        return loss, drawn, *(p.grad.clone() for p in model.parameters())

    factored = run(Trajectron.decode)
    reference = run(_decode_with_gru_cell)
    for ours, theirs in zip(factored, reference, strict=True):
        torch.testing.assert_close(ours, theirs, rtol=1e-4, atol=1e-5)
    assert factored[0].abs().max() > 1  # a loss, not zeros
