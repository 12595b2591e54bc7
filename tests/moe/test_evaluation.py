import numpy as np
import pytest
import torch

from amend.config.backbone import BackboneConfig
from amend.models.registry import build_backbone
from amend.moe.evaluation import evaluate_amend, selections
from amend.moe.router import Router


def test_selections_and_metrics_agree_with_the_expert_errors(hotel):
    data = hotel.select(slice(0, 300))
    experts = []
    for seed in range(3):
        torch.manual_seed(seed)
        experts.append(build_backbone(BackboneConfig()))
    router = Router(experts[0].encoder, 3)
    centroids = np.random.default_rng(0).standard_normal((3, 64))
    chosen = selections(experts[0], router, centroids, data, seed=0, batch_size=128)
    assert set(chosen) == {"router", "cluster", "random"}
    assert all(c.shape == (300,) and c.min() >= 0 and c.max() < 3 for c in chosen.values())

    metrics, errors, ade, fde = evaluate_amend(experts, chosen, data, batch_size=128)
    assert ade.shape == fde.shape == (300, 3)
    assert set(errors) == {f"amend_{name}" for name in (*chosen, "oracle")}
    for name, (block_ade, block_fde) in errors.items():  # the blocks are the errors' means
        assert metrics[name]["all"]["ade"] == pytest.approx(block_ade.mean().item())
        assert metrics[name]["all"]["fde"] == pytest.approx(block_fde.mean().item())
    for name, selected in chosen.items():
        # the routed predictions (selected expert only) match the all-expert errors
        expected = fde[torch.arange(300), selected].mean().item()
        assert metrics[f"amend_{name}"]["all"]["fde"] == pytest.approx(expected, rel=1e-5)
        assert metrics["amend_oracle"]["all"]["fde"] <= metrics[f"amend_{name}"]["all"]["fde"]
        hits = (fde[torch.arange(300), selected] <= fde.min(1).values).float().mean().item()
        assert metrics["routing_accuracy"][name]["fde"] == pytest.approx(hits)
