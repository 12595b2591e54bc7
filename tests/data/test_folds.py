"""amend.data.folds on hand-made raw files (values by hand) and on the real hotel fold."""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from amend.config.data import DataConfig
from amend.data.folds import build_split, model_inputs, scene_states
from amend.data.raw import SCENES, DataError, split_files

SCENE = "biwi_hotel"  # any scene name: it only sets the `scene` index
NAN = np.nan


def _walk(track: int, positions: list[tuple[float, float]], start: int = 0) -> list:
    """Rows of one track at consecutive frames (raw frame numbers step by 10)."""
    return [(10 * (start + i), track, x, y) for i, (x, y) in enumerate(positions)]


def _line(n: int, step: tuple[float, float], start=(0.0, 0.0)) -> list[tuple[float, float]]:
    """n positions start + i * step, rounded so that the file holds short decimals."""
    return [
        (round(start[0] + i * step[0], 10), round(start[1] + i * step[1], 10)) for i in range(n)
    ]


# -- scene_states: frames, means, derivatives, gaps ------------------------------------------

# Track 1: raw frames 100..130, x = 1, 2, 4, 8, y = 0. Track 2: raw frames 125, 135 at
# (0, 3), (0, 5). Frames // 10 = 10..13 and 12, 13; minus the minimum 10 -> 0..3 and 2, 3.
# Means over all 6 rows: x = 15 / 6 = 2.5, y = 8 / 6 = 4 / 3.
BASIC_ROWS = [
    (100, 1, 1.0, 0.0),
    (110, 1, 2.0, 0.0),
    (120, 1, 4.0, 0.0),
    (130, 1, 8.0, 0.0),
    (125, 2, 0.0, 3.0),
    (135, 2, 0.0, 5.0),
]


def test_frames_are_divided_by_ten_and_shifted_and_means_subtracted(
    tracks_file: Callable[..., Path],
) -> None:
    grid, track, span, _ = scene_states(tracks_file(BASIC_ROWS), "backward")
    # columns: 7 (history padding) + 4 frames + 12 (future padding) = 23
    assert grid.shape == (2, 23, 6)
    assert track.tolist() == [1, 2]
    assert span.tolist() == [[0, 3], [2, 3]]
    # frame f sits at column f + 7
    np.testing.assert_allclose(grid[0, 7:11, 0], [1 - 2.5, 2 - 2.5, 4 - 2.5, 8 - 2.5])
    np.testing.assert_allclose(grid[0, 7:11, 1], [-4 / 3] * 4)
    np.testing.assert_allclose(grid[1, 9:11, :2], [[-2.5, 3 - 4 / 3], [-2.5, 5 - 4 / 3]])
    assert np.isnan(grid[0, :7]).all() and np.isnan(grid[0, 11:]).all()
    assert np.isnan(grid[1, :9]).all() and np.isnan(grid[1, 11:]).all()


def test_backward_derivatives(tracks_file: Callable[..., Path]) -> None:
    grid, _, _, _ = scene_states(tracks_file(BASIC_ROWS), "backward")
    # x = 1, 2, 4, 8: differences 1, 2, 4 over 0.4 s -> 2.5, 5, 10; the first copies 2.5
    np.testing.assert_allclose(grid[0, 7:11, 2], [2.5, 2.5, 5.0, 10.0])
    # on velocity: differences 0, 2.5, 5 / 0.4 -> 0, 6.25, 12.5; the first copies 0
    np.testing.assert_allclose(grid[0, 7:11, 4], [0.0, 0.0, 6.25, 12.5])
    np.testing.assert_allclose(grid[0, 7:11, [3, 5]], 0.0)
    # track 2: y = 3, 5 -> vy = 5, 5; acceleration 0, 0
    np.testing.assert_allclose(grid[1, 9:11, 2:], [[0, 5, 0, 0], [0, 5, 0, 0]])


def test_central_derivatives_are_the_legacy_gradient(tracks_file: Callable[..., Path]) -> None:
    grid, _, _, _ = scene_states(tracks_file(BASIC_ROWS), "central")
    # np.gradient([1, 2, 4, 8], 0.4): edges (2-1)/0.4 = 2.5, (8-4)/0.4 = 10; interior
    # (4-1)/0.8 = 3.75, (8-2)/0.8 = 7.5
    np.testing.assert_allclose(grid[0, 7:11, 2], [2.5, 3.75, 7.5, 10.0])
    # again on [2.5, 3.75, 7.5, 10]: (3.75-2.5)/0.4 = 3.125, (7.5-2.5)/0.8 = 6.25,
    # (10-3.75)/0.8 = 7.8125, (10-7.5)/0.4 = 6.25
    np.testing.assert_allclose(grid[0, 7:11, 4], [3.125, 6.25, 7.8125, 6.25])
    # a two-point track has no interior: both steps are (5-3)/0.4 = 5
    np.testing.assert_allclose(grid[1, 9:11, 3], [5.0, 5.0])


# Track 3 skips frame 3 (raw 30): pieces 0..2 and 4..5. Track 7 skips frame 2: pieces 0..1
# and the single point 3, which is dropped.
GAP_ROWS = [
    *_walk(3, [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]),
    *_walk(3, [(10.0, 0.0), (12.0, 0.0)], start=4),
    *_walk(7, [(0.0, 1.0), (0.0, 1.0)]),
    (30, 7, 0.0, 1.0),
]


def test_a_gap_splits_the_track_without_interpolation(
    tracks_file: Callable[..., Path], caplog: pytest.LogCaptureFixture
) -> None:
    path = tracks_file(GAP_ROWS)
    with caplog.at_level(logging.WARNING, logger="amend.data.folds"):
        grid, track, span, _ = scene_states(path, "backward")
    assert track.tolist() == [3, 3, 7]
    assert span.tolist() == [[0, 2], [4, 5], [0, 1]]
    # the second piece's velocity is its own (12 - 10) / 0.4 = 5, never (10 - 2) / 0.4 = 20
    np.testing.assert_allclose(grid[1, 4 + 7 : 6 + 7, 2], [5.0, 5.0])
    assert np.isnan(grid[:2, 3 + 7]).all()  # frame 3 stays absent
    assert grid.shape[0] == 3  # track 7's one-point piece at frame 3 is no segment
    assert np.isnan(grid[2, 2 + 7 :]).all()
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 2
    assert any(str(path) in w and "track 3" in w for w in warnings)
    assert any(str(path) in w and "track 7" in w for w in warnings)


DUPLICATE_ROWS = [(100, 1, 1.0, 0.0), (110, 1, 2.0, 0.0), (110, 1, 2.5, 0.0), (100, 2, 0.0, 0.0)]


def test_a_duplicate_row_is_a_data_error(tracks_file: Callable[..., Path]) -> None:
    path = tracks_file(DUPLICATE_ROWS)
    with pytest.raises(DataError) as error:
        scene_states(path, "backward")
    assert str(path) in str(error.value)
    assert "track 1" in str(error.value)


def test_a_duplicate_row_error_names_the_raw_frame(tracks_file: Callable[..., Path]) -> None:
    # the duplicated rows say frame 110 in the file; after // 10 and the shift by the
    # file's first frame (100) it is frame 1, and 1 * 10 = 10 matches no line of the file
    with pytest.raises(DataError) as error:
        scene_states(tracks_file(DUPLICATE_ROWS), "backward")
    assert "frame 110" in str(error.value)


# -- sample windows -----------------------------------------------------------------------


@pytest.mark.parametrize(("n_frames", "n_samples"), [(20, 1), (21, 2), (25, 6)])
def test_full_history_windows(
    tracks_file: Callable[..., Path], n_frames: int, n_samples: int
) -> None:
    # 8 observed + 12 future = 20 frames per sample; every extra frame adds one
    path = tracks_file(_walk(1, _line(n_frames, (0.4, 0.0))))
    samples = build_split([(SCENE, path)], DataConfig(), 8)
    assert samples["frame"].tolist() == list(range(7, 7 + n_samples))
    assert samples["first"].tolist() == [0] * n_samples
    assert samples["scene"].tolist() == [SCENES.index(SCENE)] * n_samples
    assert samples["track"].tolist() == [1] * n_samples


def test_short_histories_are_front_padded(tracks_file: Callable[..., Path]) -> None:
    path = tracks_file(_walk(1, _line(20, (0.4, 0.0))))
    samples = build_split([(SCENE, path)], DataConfig(), 2)
    # t from 1 (2 observed points) to 19 - 12 = 7; first = 7 - t
    assert samples["frame"].tolist() == [1, 2, 3, 4, 5, 6, 7]
    assert samples["first"].tolist() == [6, 5, 4, 3, 2, 1, 0]
    hist = samples["hist_m"]  # (7, 8, 6)
    assert (hist[0, :6] == 0).all()
    # t = 1: frames 0 and 1 at x = 0 and 0.4 before the mean (x mean = 0.4 * 9.5 = 3.8)
    np.testing.assert_allclose(hist[0, 6:, 0], [0.0 - 3.8, 0.4 - 3.8], atol=1e-6)
    np.testing.assert_allclose(hist[0, 6:, 2], [1.0, 1.0], atol=1e-6)
    assert (samples["x_hist"][0, :6] == 0).all()
    # the future is always complete: t + 1 .. t + 12
    np.testing.assert_allclose(samples["fut_m"][0, :, 0], 0.4 * np.arange(2, 14) - 3.8, atol=1e-5)


def test_a_file_without_any_window_adds_no_samples(tracks_file: Callable[..., Path]) -> None:
    # 19 frames are one short of a full window; the other file holds exactly one sample
    short = tracks_file(_walk(1, _line(19, (0.4, 0.0))), name="short.txt")
    full = tracks_file(_walk(1, _line(20, (0.4, 0.0))), name="full.txt")
    samples = build_split([("biwi_eth", full), (SCENE, short)], DataConfig(), 8)
    assert samples["frame"].tolist() == [7]
    assert samples["scene"].tolist() == [SCENES.index("biwi_eth")]


# -- neighbours ---------------------------------------------------------------------------

# Agent A (track 1) walks +x at 0.4 m per step (1 m/s) over frames 0..19: its only sample
# is t = 7, where it stands at (2.8, 0). Others stand still:
#   B (2) at (2.8, 2.95), frames 4..7: 2.95 m away at t, inside the 3 m radius
#   C (3) at (2.8, -3.05), frames 0..7: 3.05 m away, just outside
#   D (4) at (2.8, 1.0), frames 0..5: close but absent at t
#   E (5) at (3.8, 0.0), frames 0..7: 1 m ahead, inside
NEIGHBOUR_ROWS = [
    *_walk(1, _line(20, (0.4, 0.0))),
    *_walk(2, [(2.8, 2.95)] * 4, start=4),
    *_walk(3, [(2.8, -3.05)] * 8),
    *_walk(4, [(2.8, 1.0)] * 6),
    *_walk(5, [(3.8, 0.0)] * 8),
]


@pytest.fixture
def neighbour_samples(tracks_file: Callable[..., Path]) -> dict:
    return build_split([(SCENE, tracks_file(NEIGHBOUR_ROWS))], DataConfig(), 8)


def test_neighbours_within_the_radius_at_t(neighbour_samples: dict) -> None:
    s = neighbour_samples
    assert s["frame"].tolist() == [7] and s["track"].tolist() == [1]
    assert s["nbr_sample"].tolist() == [0, 0]  # B and E; C outside, D absent
    assert s["n_nbr"].tolist() == [2]
    current = s["hist_m"][0, -1, :2]
    # segments are ordered by track id: B before E
    np.testing.assert_allclose(s["nbr_hist_m"][0, -1, :2] - current, [0.0, 2.95], atol=1e-5)
    np.testing.assert_allclose(s["nbr_hist_m"][1, -1, :2] - current, [1.0, 0.0], atol=1e-5)


def test_neighbour_histories_are_zero_padded_with_a_mask(neighbour_samples: dict) -> None:
    s = neighbour_samples
    # B is present at frames 4..7 only, i.e. window steps 4..7; E at every step
    assert s["nbr_mask"].tolist() == [[False] * 4 + [True] * 4, [True] * 8]
    assert (s["nbr_hist_m"][0, :4] == 0).all()
    np.testing.assert_allclose(s["nbr_hist_m"][0, 4:, 2:], 0.0, atol=1e-6)  # standing still
    np.testing.assert_allclose(
        s["nbr_hist_m"][0, 4:, :2] - s["nbr_hist_m"][0, -1, :2], 0.0, atol=1e-6
    )


def test_x_nbr_is_the_sum_of_standardised_relative_states(neighbour_samples: dict) -> None:
    # relative to A's current state (pos (2.8, 0), vel (1, 0), acc 0), / (3, 3, 2, 2, 1, 1):
    #   B: pos (0, 2.95) / 3, vel (0 - 1, 0) / 2 = (-0.5, 0), acc 0 (steps 4..7 only)
    #   E: pos (1, 0) / 3, vel (-0.5, 0), acc 0 (all steps)
    # sum, steps 0..3: (1/3, 0, -0.5, 0, 0, 0); steps 4..7: (1/3, 2.95/3, -1, 0, 0, 0)
    # A's velocity (1, 0) is turned to +y: a 90 degree counter-clockwise rotation,
    # (x, y) -> (-y, x): steps 0..3 -> (0, 1/3, 0, -0.5, 0, 0),
    # steps 4..7 -> (-2.95/3, 1/3, 0, -1, 0, 0)
    expected = np.array([[0, 1 / 3, 0, -0.5, 0, 0]] * 4 + [[-2.95 / 3, 1 / 3, 0, -1, 0, 0]] * 4)
    np.testing.assert_allclose(neighbour_samples["x_nbr"][0], expected, atol=1e-5)


def test_x_nbr_without_rotation(neighbour_samples: dict) -> None:
    inputs = model_inputs(neighbour_samples, DataConfig(rotate_heading=False))
    expected = np.array([[1 / 3, 0, -0.5, 0, 0, 0]] * 4 + [[1 / 3, 2.95 / 3, -1, 0, 0, 0]] * 4)
    np.testing.assert_allclose(inputs["x_nbr"][0], expected, atol=1e-5)
    np.testing.assert_array_equal(inputs["rot"][0], np.eye(2))


def test_heading_rotation_points_the_agent_along_plus_y(neighbour_samples: dict) -> None:
    s = neighbour_samples
    assert s["heading_fixed"].tolist() == [True]
    np.testing.assert_allclose(s["rot"][0], [[0, -1], [1, 0]], atol=1e-6)
    # A at step i is k = 7 - i steps behind: relative (-0.4 k, 0) / 3 -> rotated (0, -0.4 k / 3)
    k = 7 - np.arange(8)
    expected = np.zeros((8, 6))
    expected[:, 1] = -0.4 * k / 3
    expected[:, 3] = 1.0 / 2  # velocity (1, 0) m/s -> (0, 1) -> / 2
    np.testing.assert_allclose(s["x_hist"][0], expected, atol=1e-5)
    # future j steps ahead: (0.4 j, 0) -> (0, 0.4 j) in the agent frame
    j = np.arange(1, 13)
    np.testing.assert_allclose(s["y"][0], np.stack([0 * j, 0.4 * j], 1), atol=1e-5)


def test_y_maps_back_to_the_world_future(neighbour_samples: dict) -> None:
    s = neighbour_samples
    world = np.einsum("sji,stj->sti", s["rot"], s["y"]) + s["origin"][:, None]  # rot.T @ y
    np.testing.assert_allclose(world, s["fut_m"], atol=1e-5)


def test_a_diagonal_heading(tracks_file: Callable[..., Path]) -> None:
    # (-0.3, -0.4) m per step = (-0.75, -1.0) m/s, speed 1.25 m/s
    path = tracks_file(_walk(1, _line(20, (-0.3, -0.4), start=(5.0, 5.0))))
    s = build_split([(SCENE, path)], DataConfig(), 8)
    x_hist = s["x_hist"][0]
    np.testing.assert_allclose(x_hist[-1, 2:4], [0.0, 1.25 / 2], atol=1e-5)
    # 7 steps back: (2.1, 2.8) relative, 3.5 m behind -> (0, -3.5) / 3
    np.testing.assert_allclose(x_hist[0, :2], [0.0, -3.5 / 3], atol=1e-5)
    # 12 steps ahead: 0.5 * 12 = 6 m along +y
    np.testing.assert_allclose(s["y"][0, -1], [0.0, 6.0], atol=1e-5)


def test_slow_agents_are_not_rotated(tracks_file: Callable[..., Path]) -> None:
    # 0.02 m per step = 0.05 m/s < heading_min_speed_mps = 0.1
    path = tracks_file(_walk(1, _line(20, (0.02, 0.0))))
    s = build_split([(SCENE, path)], DataConfig(), 8)
    assert s["heading_fixed"].tolist() == [False]
    np.testing.assert_array_equal(s["rot"][0], np.eye(2))
    np.testing.assert_allclose(s["x_hist"][0, -1, 2:4], [0.05 / 2, 0.0], atol=1e-6)


def test_standardisation_without_rotation(tracks_file: Callable[..., Path]) -> None:
    # x_f = 0.08 f^2: backward velocity (x_f - x_{f-1}) / 0.4 = 0.4 f - 0.2 (f >= 1), and
    # v_0 = v_1 = 0.2; acceleration 0.4 / 0.4 = 1 (f >= 2), a_1 = (0.2 - 0.2) / 0.4 = 0, a_0 = 0
    path = tracks_file(_walk(1, [(round(0.08 * f * f, 10), 0.0) for f in range(20)]))
    s = build_split([(SCENE, path)], DataConfig(rotate_heading=False), 8)
    f = np.arange(8)  # t = 7
    expected = np.zeros((8, 6))
    expected[:, 0] = 0.08 * (f**2 - 49) / 3  # relative to x_7, / 3
    expected[:, 2] = np.where(f == 0, 0.2, 0.4 * f - 0.2) / 2
    expected[:, 4] = np.where(f >= 2, 1.0, 0.0) / 1
    np.testing.assert_allclose(s["x_hist"][0], expected, atol=1e-5)
    np.testing.assert_allclose(s["origin"][0], s["hist_m"][0, -1, :2])
    np.testing.assert_array_equal(s["rot"][0], np.eye(2))


def test_legacy_heading_uses_the_leaking_velocity(tracks_file: Callable[..., Path]) -> None:
    # +x at 0.4 m per step up to t = 7, then +y: backward v_7 = (1, 0), but central
    # v_7 = (p_8 - p_6) / 0.8 = ((2.8, 0.4) - (2.4, 0)) / 0.8 = (0.5, 0.5)
    positions = _line(8, (0.4, 0.0)) + _line(12, (0.0, 0.4), start=(2.8, 0.4))
    path = tracks_file(_walk(1, positions))
    backward = build_split([(SCENE, path)], DataConfig(derivative="backward"), 8)
    central = build_split([(SCENE, path)], DataConfig(derivative="central"), 8)
    np.testing.assert_allclose(backward["hist_m"][0, -1, 2:4], [1.0, 0.0], atol=1e-5)
    np.testing.assert_allclose(central["hist_m"][0, -1, 2:4], [0.5, 0.5], atol=1e-5)
    # central heading 45 degrees: rotated by +45 degrees, |v| = 0.7071 along +y, / 2
    c = np.cos(np.pi / 4)
    np.testing.assert_allclose(central["rot"][0], [[c, -c], [c, c]], atol=1e-6)
    np.testing.assert_allclose(central["x_hist"][0, -1, 2:4], [0.0, c / 2], atol=1e-5)
    np.testing.assert_allclose(backward["rot"][0], [[0, -1], [1, 0]], atol=1e-6)


# -- the real hotel fold ------------------------------------------------------------------


@pytest.fixture(scope="module")
def hotel_test(mirror: Path) -> dict:
    files = [(scene, mirror / name) for scene, name in split_files("hotel", "test")]
    return build_split(files, DataConfig(), 8)


def test_hotel_test_has_full_histories_and_finite_arrays(hotel_test: dict) -> None:
    s = hotel_test
    n = len(s["frame"])
    assert n > 0
    assert (s["first"] == 0).all()
    for key, value in s.items():
        assert len(value) == (len(s["nbr_sample"]) if key.startswith("nbr") else n), key
        if value.dtype.kind == "f":
            assert np.isfinite(value).all(), key
    assert (s["difficulty"] >= 0).all()
    assert (s["scene"] == SCENES.index("biwi_hotel")).all()


def test_hotel_test_samples_are_unique(hotel_test: dict) -> None:
    keys = np.stack([hotel_test["scene"], hotel_test["frame"], hotel_test["track"]], 1)
    assert len(np.unique(keys, axis=0)) == len(keys)


def test_hotel_test_geometry(hotel_test: dict) -> None:
    s = hotel_test
    np.testing.assert_allclose(s["x_hist"][:, -1, :2], 0.0, atol=1e-6)  # relative to itself
    rot = s["rot"].astype(np.float64)
    np.testing.assert_allclose(
        rot @ rot.transpose(0, 2, 1), np.broadcast_to(np.eye(2), rot.shape), atol=1e-5
    )
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-5)
    fixed = s["heading_fixed"]
    velocity = s["x_hist"][:, -1, 2:4]
    np.testing.assert_allclose(velocity[fixed, 0], 0.0, atol=1e-5)
    assert (velocity[fixed, 1] > 0).all()
    world = np.einsum("sji,stj->sti", rot, s["y"]) + s["origin"][:, None]
    np.testing.assert_allclose(world, s["fut_m"], atol=1e-4)
    # every neighbour is present at t and within 3 m of its agent
    assert s["nbr_mask"][:, -1].all()
    gap = s["nbr_hist_m"][:, -1, :2] - s["hist_m"][s["nbr_sample"], -1, :2]
    assert (np.linalg.norm(gap, axis=-1) <= 3.0 + 1e-5).all()
    assert np.array_equal(np.bincount(s["nbr_sample"], minlength=len(s["frame"])), s["n_nbr"])
