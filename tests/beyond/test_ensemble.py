import dataclasses

import torch

from amend.beyond.ensemble import Distilled, coverage_loss, reduce_hypotheses, to_agent_frame
from amend.config.backbone import BackboneConfig
from amend.data.batches import to_world
from amend.losses import ewta_loss
from amend.models.registry import backbone_settings, build_backbone


def _straight(end: tuple[float, float], steps: int = 12) -> torch.Tensor:
    """(steps, 2) a straight line from the origin to ``end``."""
    return torch.linspace(1 / steps, 1, steps)[:, None] * torch.tensor(end)


def test_two_groups_of_endpoints_reduce_to_their_mean_trajectories():
    pooled = torch.stack([_straight(e) for e in [(0, 0), (0, 0.2), (10, 0), (10, 0.2)]])[None]
    reduced = reduce_hypotheses(pooled, 2, iterations=5)  # (1, 2, 12, 2)
    assert reduced.shape == (1, 2, 12, 2)
    assert torch.allclose(reduced[0, :, -1], torch.tensor([[0.0, 0.1], [10.0, 0.1]]))
    assert torch.allclose(reduced[0, 1], _straight((10, 0.1)))


def test_a_cluster_left_empty_keeps_its_starting_hypothesis():
    pooled = torch.stack([_straight(e) for e in [(0, 0), (0, 0), (5, 5)]])[None]
    reduced = reduce_hypotheses(pooled, 3, iterations=3)
    assert torch.isfinite(reduced).all()
    ends = sorted(map(tuple, reduced[0, :, -1].tolist()))
    assert ends == [(0.0, 0.0), (0.0, 0.0), (5.0, 5.0)]


def test_coverage_is_the_summed_distance_to_the_nearest_student_hypothesis():
    student = torch.zeros(1, 3, 12, 2)
    student[0, 1] += 5.0
    teacher = torch.zeros(1, 2, 12, 2)
    teacher[0, 1, :, 0] = 6.0  # 1 m from student hypothesis 1 in x at each of 12 steps
    teacher[0, 1, :, 1] = 5.0
    assert coverage_loss(student, teacher).tolist() == [(0.0 + 12.0) / 2]


def test_the_agent_frame_is_the_inverse_of_the_world_frame():
    generator = torch.Generator().manual_seed(0)
    angle = torch.rand(4, generator=generator) * 6.28
    rot = torch.stack([torch.stack([angle.cos(), -angle.sin()], -1),
                       torch.stack([angle.sin(), angle.cos()], -1)], -2)  # fmt: skip
    origin = torch.randn(4, 2, generator=generator)
    agent = torch.randn(4, 20, 12, 2, generator=generator)
    assert torch.allclose(
        to_agent_frame(to_world(agent, rot, origin), rot, origin), agent, atol=1e-5
    )


def test_a_student_covering_its_teacher_exactly_has_ewta_loss_alone(hotel):
    cfg = BackboneConfig(dropout=0.0)
    torch.manual_seed(0)
    student = Distilled(cfg, backbone_settings("ewta"), weight=1.0)
    batch = hotel.select(slice(0, 64))
    with torch.no_grad():
        own = dataclasses.replace(batch, label=student.predict(batch))  # world frame
        assert torch.allclose(
            student.loss(own, 3), ewta_loss(student.trajectories(own), own.y, 3), atol=1e-4
        )
        shifted = dataclasses.replace(batch, label=student.predict(batch) + 1.0)
        assert (student.loss(shifted, 3) > student.loss(own, 3)).all()
    plain = build_backbone(cfg)
    assert student.state_dict().keys() == plain.state_dict().keys()  # loads as the backbone
