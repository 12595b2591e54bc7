"""amend.scoring and amend.cli.score: anyone's predictions on our test split, refused when
they are not what the format says."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from amend.cli.score import report, score
from amend.config.data import DataConfig
from amend.data import T_HIST, T_PRED
from amend.data.folds import build_split
from amend.data.raw import split_files
from amend.io import load_errors, save_arrays
from amend.metrics import min_ade_fde, tail_table
from amend.scoring import PredictionError, split_keys
from tests.report.fixtures import NAMES


@pytest.fixture(scope="module")
def folds(mirror: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``data/folds`` holding hotel's real test split, as ``fold-split`` writes it."""
    root = tmp_path_factory.mktemp("folds")
    files = [(scene, mirror / name) for scene, name in split_files("hotel", "test")]
    save_arrays(root / "hotel" / "test.npz", build_split(files, DataConfig(), T_HIST))
    return root


def _split(folds: Path) -> dict[str, np.ndarray]:
    with np.load(folds / "hotel" / "test.npz") as arrays:
        return dict(arrays)


def _centred(folds: Path, seed: int = 0) -> np.ndarray:
    """20 noisy copies of the ground truth, float32, in the split's order and centred frame."""
    future = _split(folds)["fut_m"]
    noise = np.random.default_rng(seed).normal(0, 0.3, (len(future), 20, *future.shape[1:]))
    return (future[:, None] + noise).astype(np.float32)


def _predictions(folds: Path, seed: int = 0) -> dict[str, np.ndarray]:
    """``_centred`` in the raw files' world frame as amend.cli.predict writes it (+ offset_m,
    float64), rows in a shuffled order."""
    split = _split(folds)
    pred = _centred(folds, seed) + split["offset_m"][:, None, None]
    scenes, frames, tracks = zip(*split_keys(split), strict=True)
    order = np.random.default_rng(seed).permutation(len(pred))
    return {
        "scene": np.array(scenes)[order],
        "frame": np.array(frames)[order],
        "track": np.array(tracks)[order],
        "pred": pred[order],
    }


def _write(tmp_path: Path, arrays: dict[str, np.ndarray], name: str = "mine.npz") -> Path:
    path = tmp_path / name
    np.savez(path, **arrays)
    return path


def test_a_file_is_scored_on_the_test_order_and_tail(folds, tmp_path):
    payload, (difficulty, errors) = score(
        _write(tmp_path, _predictions(folds)), "hotel", "mine", folds
    )
    split = _split(folds)
    # back in the centred frame the very float32 positions: the pipeline's own numbers
    future = torch.from_numpy(split["fut_m"])
    ade, fde = min_ade_fde(torch.from_numpy(_centred(folds)), future)
    expected = tail_table(ade, fde, torch.from_numpy(split["difficulty"]))
    assert payload == {"n_test": len(future), "mine": expected}
    assert torch.equal(errors["mine"][1], fde)
    text = report(payload, (difficulty, errors), "hotel", "mine", tmp_path, NAMES)  # no EWTA
    assert "# mine on hotel's test split (1197 samples)" in text and "rel_top1" in text
    assert "| hotel   | mine" in text


def _raw_fan(mirror: Path, split: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """A constant-velocity fan (N, 20, T_PRED, 2) of the split's samples and their true
    futures (N, T_PRED, 2), both straight from biwi_hotel.txt's coordinates, never centred."""
    rows = np.loadtxt(mirror / "all_data/biwi_hotel.txt")  # frame, track, x, y
    position = {(f, t): xy for f, t, xy in zip(rows[:, 0], rows[:, 1], rows[:, 2:], strict=True)}
    # a key's frame counts 0.4 s steps (10 raw frames) from the file's first frame
    steps = split["frame"][:, None] + np.arange(-1, T_PRED + 1)  # t - 1, t, t + 1 .. t + 12
    raw_frames = (steps + rows[:, 0].min() // 10) * 10
    xy = np.array(
        [
            [position[(f, t)] for f in frames]
            for frames, t in zip(raw_frames, split["track"], strict=True)
        ]
    )  # (N, 2 + T_PRED, 2)
    current, velocity = xy[:, 1], xy[:, 1] - xy[:, 0]  # velocity: metres per step
    angle = np.linspace(-0.5, 0.5, 20)  # the fan: the last velocity turned by ±0.5 rad
    turn = np.stack([np.cos(angle), -np.sin(angle), np.sin(angle), np.cos(angle)], -1)
    fan = np.einsum("kij,nj->nki", turn.reshape(20, 2, 2), velocity)  # (N, 20, 2)
    steps_ahead = np.arange(1, T_PRED + 1)[:, None]  # (T_PRED, 1)
    return current[:, None, None] + steps_ahead * fan[:, :, None], xy[:, 2:]


def test_a_fan_in_the_raw_files_coordinates_scores_as_worked_out_from_them(folds, mirror, tmp_path):
    split = _split(folds)
    pred, truth = _raw_fan(mirror, split)
    scenes, frames, tracks = zip(*split_keys(split), strict=True)
    arrays = {"scene": np.array(scenes), "frame": frames, "track": tracks, "pred": pred}
    payload, _ = score(_write(tmp_path, arrays), "hotel", "mine", folds)
    error = np.linalg.norm(pred - truth[:, None], axis=-1)  # (N, 20, T_PRED)
    ade, fde = error.mean(-1).min(-1), error[..., -1].min(-1)
    hardest = np.argsort(split["difficulty"], kind="stable")  # the later of a tie is harder
    for row, percent in (("all", 100), ("top1", 1), ("top3", 3), ("top5", 5)):
        tail = hardest[len(ade) - int(len(ade) * percent / 100) :]
        worked_out = {"ade": ade[tail].mean(), "fde": fde[tail].mean()}
        assert payload["mine"][row] == pytest.approx(worked_out, abs=1e-5), row


def test_a_file_in_the_centred_frame_is_refused_naming_the_mean_to_add_back(
    folds, mirror, tmp_path
):
    split = _split(folds)
    centred = _raw_fan(mirror, split)[0] - split["offset_m"][:, None, None]  # as fold-split's
    scenes, frames, tracks = zip(*split_keys(split), strict=True)
    arrays = {"scene": np.array(scenes), "frame": frames, "track": tracks, "pred": centred}
    path = _write(tmp_path, arrays)
    mean = r"\(x, y\) = \(1\.394, -2\.979\)"  # biwi_hotel.txt's mean position, 3.29 m long
    message = rf"a median 3\.29 .*centred on the file's mean position {mean} .*: add it back"
    with pytest.raises(PredictionError, match=message) as error:
        score(path, "hotel", "mine", folds)
    assert str(path) in str(error.value)


HYPOTHESIS_3 = np.arange(20)[None, :, None, None] == 3


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: {k: v[1:] for k, v in a.items()}, "1 test samples missing"),
        (lambda a: {**a, "frame": np.where(np.arange(len(a["frame"])) == 0, -7, a["frame"])},
         r"1 test samples missing .*; 1 keys not in fold hotel's test split"),
        (lambda a: {k: np.concatenate([v, v[:2]]) for k, v in a.items()}, "2 keys twice"),
        (lambda a: {**a, "pred": a["pred"][:, :19]}, "19 hypotheses, fewer than 20"),
        (lambda a: {**a, "pred": a["pred"][:, :, :8]}, r"pred has shape \(1197, 20, 8, 2\)"),
        (lambda a: {**a, "pred": np.where(HYPOTHESIS_3, np.nan, a["pred"])},
         "NaN or infinite values in 1197 samples"),
        (lambda a: {**a, "pred": a["pred"] * 50}, "looks normalised, relative to the agent"),
        (lambda a: {**a, "pred": a["pred"] - a["pred"][:, :1, :1]}, "looks normalised"),
        (lambda a: {**a, "scene": np.full(len(a["scene"]), "biwi_eth")},
         r"scenes \['biwi_eth'\] \(test scenes of \['eth'\]\), not of fold hotel"),
        (lambda a: {k: v for k, v in a.items() if k != "track"}, r"no array \['track'\]"),
        (lambda a: {**a, "extra": a["frame"]}, r"unexpected arrays \['extra'\]"),
    ],
)  # fmt: skip
def test_a_bad_file_is_refused_naming_what_is_wrong(folds, tmp_path, change, message):
    path = _write(tmp_path, change(_predictions(folds)))
    with pytest.raises(PredictionError, match=message) as error:
        score(path, "hotel", "mine", folds)
    assert str(path) in str(error.value)


def test_the_command_writes_nothing_for_a_bad_file_and_the_schema_for_a_good_one(
    folds, tmp_path, repo
):
    command = [sys.executable, "-m", "amend.cli.score", "--fold", "hotel", "--folds", str(folds)]
    out = tmp_path / "out" / "mine.json"
    bad = _write(tmp_path, {**_predictions(folds), "pred": _predictions(folds)["pred"] * 50})
    refused = subprocess.run(
        [*command, str(bad), "--out", str(out)], capture_output=True, text=True
    )
    assert refused.returncode != 0 and "Traceback" not in refused.stderr
    assert refused.stderr.startswith("error: ") and not out.parent.exists()
    good = _write(tmp_path, _predictions(folds), "good.npz")
    reference = ["--reference", str(repo / "metrics" / "folds")]
    done = subprocess.run([*command, str(good), "--out", str(out), *reference],
                          capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    payload = json.loads(out.read_text())
    assert set(payload) == {"n_test", "good"} and set(payload["good"]) == {
        "all", "top1", "top3", "top5", "var97"
    }  # fmt: skip
    difficulty, errors = load_errors(out.with_suffix(".npz"))
    assert set(errors) == {"good"} and len(difficulty) == payload["n_test"]
    # the committed EWTA run is of the same test samples: its paired rows are printed
    assert "good − Traj++ EWTA" in done.stdout
