"""amend.data.difficulty: the constant-velocity Kalman score, checked by hand (DESIGN §2)."""

from __future__ import annotations

import numpy as np
import pytest

from amend.data.difficulty import kalman_difficulty

# DESIGN §2: the gains of the 7 updates, which do not depend on the data.
GAINS = (0.99995, 0.6774, 0.5654, 0.5121, 0.4841, 0.4689, 0.4606)
# Rounding the gains to 4 decimals moves a result by at most ~7 * 5e-5 * |innovation|.
TOLERANCE = 1e-3


def _reference(z: list[float], first: int, target: float) -> float:
    """One coordinate filtered by hand from DESIGN §2, with the published gains."""
    observed = z[first:]
    velocity = (observed[-1] - observed[0]) / (len(observed) - 1)
    x = observed[0]
    for gain, measurement in zip(GAINS, observed[1:], strict=False):
        predicted = x + velocity
        x = predicted + gain * (measurement - predicted)
    return x + 12 * velocity - target


def _score(xs: list[list[float]], ys: list[list[float]], first: list[int], target) -> np.ndarray:
    hist = np.stack([np.asarray(xs, float), np.asarray(ys, float)], axis=-1)  # (S, 8, 2)
    return kalman_difficulty(hist, np.asarray(first), np.asarray(target, float))


def test_constant_velocity_is_easy() -> None:
    # (0.3, -0.2) m per step; after 12 more steps the walker is exactly where the filter says
    t = np.arange(8)
    x, y = 1.0 + 0.3 * t, 2.0 - 0.2 * t
    target = [1.0 + 0.3 * 19, 2.0 - 0.2 * 19]
    assert _score([x], [y], [0], [target])[0] == pytest.approx(0.0, abs=1e-9)


def test_a_walker_who_stops_at_the_end_of_the_history() -> None:
    # x = 0..7 in 1 m steps: v = 1, every prediction equals the measurement, so the
    # filter ends at 7 whatever the gains; extrapolation 7 + 12 = 19, true position 7
    x = [0.0, 1, 2, 3, 4, 5, 6, 7]
    assert _score([x], [[0.0] * 8], [0], [[7.0, 0.0]])[0] == pytest.approx(12.0, abs=1e-9)


def test_a_walker_who_stops_mid_history_by_hand() -> None:
    # x = 0, 1, 2, 3, 4, 4, 4, 4 then standing at 4; y = 0. v = 4 / 7 = 0.571429.
    # step  prediction  innovation  gain     filtered
    #  1    0.571429     0.428571   0.99995  0.999979
    #  2    1.571407     0.428593   0.6774   1.861736
    #  3    2.433165     0.566835   0.5654   2.753653
    #  4    3.325082     0.674918   0.5121   3.670707
    #  5    4.242136    -0.242136   0.4841   4.124918
    #  6    4.696347    -0.696347   0.4689   4.369830
    #  7    4.941258    -0.941258   0.4606   4.507715
    # extrapolated 4.507715 + 12 * 0.571429 = 11.364858; difficulty |11.364858 - 4| = 7.3649
    x = [0.0, 1, 2, 3, 4, 4, 4, 4]
    score = _score([x], [[0.0] * 8], [0], [[4.0, 0.0]])[0]
    assert score == pytest.approx(7.3649, abs=TOLERANCE)
    assert score == pytest.approx(abs(_reference(x, 0, 4.0)), abs=TOLERANCE)


def test_coordinates_are_filtered_separately() -> None:
    # the stop of the previous test on x, a straight walk on y (error 0): the norm is x's
    x = [0.0, 1, 2, 3, 4, 4, 4, 4]
    y = [0.5 * i for i in range(8)]
    score = _score([x], [y], [0], [[4.0, 0.5 * 19]])[0]
    assert score == pytest.approx(7.3649, abs=TOLERANCE)


# A zig-zag on x gives every update a sizeable innovation; y turns at the end.
ZIGZAG_X = [0.0, 1.0, 0.5, 2.0, 1.5, 3.0, 2.5, 4.0]
TURN_Y = [0.0, 0.0, 0.0, 0.0, 0.2, 0.6, 1.2, 2.0]
TARGET = (10.0, -1.0)


@pytest.mark.parametrize("first", [6, 5, 4, 3, 2, 1, 0])
def test_each_gain_against_the_published_value(first: int) -> None:
    # first = 6 uses only the first gain, first = 5 the first two, ... first = 0 all seven,
    # so the first failing case names the first wrong gain.
    pad = [0.0] * first  # front padding, as build_split writes it
    xs = pad + ZIGZAG_X[first:]
    ys = pad + TURN_Y[first:]
    dx = _reference(ZIGZAG_X, first, TARGET[0])
    dy = _reference(TURN_Y, first, TARGET[1])
    score = _score([xs], [ys], [first], [TARGET])[0]
    assert score == pytest.approx(np.hypot(dx, dy), abs=TOLERANCE)


def test_a_short_history_by_hand() -> None:
    # first = 5: observed x = 0, 1, 3 (steps 5, 6, 7), padded with zeros; v = 3 / 2 = 1.5
    #  update 1: prediction 1.5, innovation -0.5, x = 1.5 - 0.99995 * 0.5 = 1.000025
    #  update 2: prediction 2.500025, innovation 0.499975, x = 2.500025 + 0.6774 * 0.499975
    #            = 2.838708
    # extrapolated 2.838708 + 12 * 1.5 = 20.838708; true position 21 -> 0.161292
    xs = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 3.0]
    score = _score([xs], [[0.0] * 8], [5], [[21.0, 0.0]])[0]
    assert score == pytest.approx(0.161292, abs=1e-4)


def test_padding_values_are_ignored() -> None:
    # whatever sits before `first` must not change the score
    xs = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 3.0]
    junk = [9.0, -4.0, 7.0, 1.0, 2.0, 0.0, 1.0, 3.0]
    zeros, noisy = _score([xs, junk], [[0.0] * 8] * 2, [5, 5], [[21.0, 0.0]] * 2)
    assert noisy == pytest.approx(zeros, abs=1e-12)


def test_samples_are_scored_independently() -> None:
    stop = [0.0, 1, 2, 3, 4, 4, 4, 4]
    short = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 3.0]
    batch = _score([stop, short], [[0.0] * 8] * 2, [0, 5], [[4.0, 0.0], [21.0, 0.0]])
    assert batch == pytest.approx([7.3649, 0.161292], abs=TOLERANCE)
