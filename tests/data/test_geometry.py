"""amend.data.geometry: the heading rotation from the velocity's unit vector, no trigonometry."""

import numpy as np

from amend.data.geometry import heading_rotation, norm, rotate


def test_the_heading_points_along_plus_y() -> None:
    velocity = np.array([[1.0, 0.0], [0.0, -2.0], [3.0, 4.0], [3.0, 4.0], [0.0, 0.0]])
    active = np.array([True, True, True, False, True])
    rot = heading_rotation(velocity, active)
    assert np.array_equal(rot[0], [[0.0, -1.0], [1.0, 0.0]])  # +x turned by +90°
    turned = rotate(rot, velocity[:, None])[:, 0]
    np.testing.assert_allclose(turned[:3], [[0.0, 1.0], [0.0, 2.0], [0.0, 5.0]], atol=1e-15)
    assert np.array_equal(rot[3], np.eye(2)) and np.array_equal(rot[4], np.eye(2))


def test_it_equals_the_rotation_by_the_angle_to_plus_y() -> None:
    velocity = np.random.default_rng(0).normal(size=(100, 2))
    rot = heading_rotation(velocity, np.ones(100, dtype=bool))
    angle = np.pi / 2 - np.arctan2(velocity[:, 1], velocity[:, 0])
    c, s = np.cos(angle), np.sin(angle)
    np.testing.assert_allclose(
        rot, np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2), atol=1e-15
    )
    np.testing.assert_allclose(norm(velocity), np.hypot(velocity[:, 0], velocity[:, 1]), rtol=1e-15)
