import torch

from amend.config import BackboneConfig
from amend.models.registry import build_backbone
from amend.moe.experts import expert_weights, new_expert


def test_eq1_weights():
    labels = torch.tensor([0, 1, 2, 1])
    assert expert_weights(labels, 1, 0.5).tolist() == [0.5, 1.5, 0.5, 1.5]
    assert expert_weights(labels, 1, 0.0).tolist() == [1.0, 1.0, 1.0, 1.0]  # all alike
    assert expert_weights(labels, 1, 1.0).tolist() == [0.0, 2.0, 0.0, 2.0]  # disjoint


def test_expert_init_from_scratch_or_pretrained():
    torch.manual_seed(0)
    pretrained = build_backbone(BackboneConfig()).state_dict()
    copied = new_expert(BackboneConfig(), "pretrained", pretrained).state_dict()
    assert all(torch.equal(copied[k], v) for k, v in pretrained.items())
    scratch = new_expert(BackboneConfig(), "scratch", pretrained).state_dict()
    assert not all(torch.equal(scratch[k], v) for k, v in pretrained.items())
