import dataclasses
import math

import torch

from amend.config.backbone import BackboneConfig
from amend.losses import ewta_loss
from amend.models.contrastive import Settings
from amend.models.registry import build_backbone


def test_contrastive_predicts_as_its_ewta_part_and_adds_the_weighted_term(hotel):
    torch.manual_seed(0)
    model = build_backbone(BackboneConfig(name="contrastive")).eval()
    batch = hotel.select(slice(0, 64))
    ewta = build_backbone(BackboneConfig()).eval()
    ewta.load_state_dict(
        {k: v for k, v in model.state_dict().items() if not k.startswith("projection.")}
    )
    with torch.no_grad():
        assert torch.equal(model.predict(batch), ewta.predict(batch))
        extra = model.loss(batch, 20) - ewta_loss(model.trajectories(batch), batch.y, 20)
    assert extra.shape == (64,)
    assert (extra >= 0).all() and (extra > 0).any()  # some anchors have positives
    # -log of a softmax share: at most the logit range (2 / 0.1) plus log(63 others), × 0.1 / 0.07
    assert extra.max() <= Settings().weight * (0.1 / 0.07) * (2 / 0.1 + math.log(63)) + 1e-3


def test_an_anchor_without_positives_adds_0_and_still_counts_in_the_batch_mean(hotel):
    torch.manual_seed(0)
    model = build_backbone(BackboneConfig(name="contrastive")).eval()
    batch = hotel.select(slice(0, 64))
    difficulty = batch.difficulty.clone()
    difficulty[0] = difficulty.max() + 10.0  # no other sample within 0.1: no positives
    batch = dataclasses.replace(batch, difficulty=difficulty)
    with torch.no_grad():
        loss = model.loss(batch, 20)
        extra = loss - ewta_loss(model.trajectories(batch), batch.y, 20)
    assert extra[0].item() == 0.0 and (extra[1:] > 0).any()
    # a term per anchor, so the training loop's batch mean divides by all 64 anchors: the
    # one without positives lowers the mean of the term rather than dropping out of it
    assert extra.shape == (64,) and extra.mean() < extra[1:].mean()


def test_contrastive_gradient_reaches_the_projection(hotel):
    model = build_backbone(BackboneConfig(name="contrastive"))
    model.loss(hotel.select(slice(0, 128)), 20).mean().backward()
    assert model.projection.weight.grad.abs().sum() > 0
