import dataclasses

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from amend.config.backbone import BackboneConfig
from amend.io import save_checkpoint
from amend.models.registry import build_backbone
from amend.moe.router import Router, accuracy_validation, load_router, route_scores
from amend.moe.routing import cluster_route, random_route, routed_predict
from amend.train import predict


def test_cluster_route_is_the_nearest_centroid():
    centroids = np.array([[0.0, 0.0], [4.0, 0.0]])
    latent = torch.tensor([[1.0, 0.0], [3.5, 1.0], [2.0, 0.0]])
    assert cluster_route(latent, centroids).tolist() == [0, 1, 0]  # a tie: lower index


def test_random_route_is_seeded_and_in_range():
    first = random_route(1000, 3, seed=7)
    assert torch.equal(first, random_route(1000, 3, seed=7))
    assert set(first.tolist()) == {0, 1, 2}


def _experts(n: int) -> list:
    experts = []
    for seed in range(n):
        torch.manual_seed(seed)
        experts.append(build_backbone(BackboneConfig()))
    return experts


def test_routed_prediction_runs_the_selected_expert_only(hotel):
    data = hotel.select(slice(0, 50))
    experts = _experts(3)
    selected = random_route(len(data), 3, seed=0)
    routed = routed_predict(experts, data, selected, batch_size=16)
    everyone = torch.stack([predict(e, data, 64) for e in experts], 1)  # (N, C, K, T, 2)
    expected = everyone[torch.arange(len(data)), selected]
    torch.testing.assert_close(routed, expected)
    with pytest.raises(ValueError, match="indices < 3"):
        routed_predict(experts, data, torch.full((50,), 3), batch_size=16)


def test_router_starts_from_the_pretrained_encoder(hotel, tmp_path):
    backbone = _experts(1)[0]
    router = Router(backbone.encoder, n_experts=3)
    for key, value in backbone.encoder.state_dict().items():
        assert torch.equal(router.encoder.state_dict()[key], value)
    assert router.encoder is not backbone.encoder  # a copy: training leaves it alone

    data = dataclasses.replace(hotel.select(slice(0, 20)), label=torch.arange(20) % 3)
    router.eval()
    logits = router(data)
    assert logits.shape == (20, 3)
    expected = F.cross_entropy(logits, data.label, reduction="none")
    torch.testing.assert_close(router.loss(data, n=1), expected)

    path = tmp_path / "router.pt"
    save_checkpoint(path, router.state_dict(), {"n_experts": 3})
    loaded = load_router(path, backbone.encoder)
    torch.testing.assert_close(route_scores(loaded, data, 8), route_scores(router, data, 8))


def test_router_validation_is_accuracy(hotel):
    router = Router(_experts(1)[0].encoder, n_experts=2)
    data = hotel.select(slice(0, 40))
    chosen = route_scores(router, data, 64).argmax(1)
    labels = chosen.clone()
    labels[:10] = 1 - labels[:10]  # 10 of 40 wrong
    result = accuracy_validation(dataclasses.replace(data, label=labels), 64)(router)
    assert result == pytest.approx({"val_accuracy": 0.75, "val_score": 0.25})
