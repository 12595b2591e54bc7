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
from amend.config import DataConfig
from amend.data import T_HIST
from amend.data.folds import build_split
from amend.data.raw import split_files
from amend.io import load_errors, save_arrays
from amend.metrics import min_ade_fde, tail_table
from amend.scoring import PredictionError, split_keys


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


def _predictions(folds: Path, seed: int = 0) -> dict[str, np.ndarray]:
    """20 noisy copies of the ground truth, rows in a shuffled order."""
    split = _split(folds)
    rng = np.random.default_rng(seed)
    future = split["fut_m"]
    pred = future[:, None] + rng.normal(0, 0.3, (len(future), 20, *future.shape[1:]))
    scenes, frames, tracks = zip(*split_keys(split), strict=True)
    order = rng.permutation(len(future))
    return {
        "scene": np.array(scenes)[order],
        "frame": np.array(frames)[order],
        "track": np.array(tracks)[order],
        "pred": pred[order].astype(np.float32),
    }


def _write(tmp_path: Path, arrays: dict[str, np.ndarray], name: str = "mine.npz") -> Path:
    path = tmp_path / name
    np.savez(path, **arrays)
    return path


def test_a_file_is_scored_on_the_test_order_and_tail(folds, tmp_path):
    arrays = _predictions(folds)
    payload, (difficulty, errors) = score(_write(tmp_path, arrays), "hotel", "mine", folds)
    split = _split(folds)
    unshuffled = np.empty_like(arrays["pred"])
    rows = {key: i for i, key in enumerate(split_keys(split))}
    for i, key in enumerate(zip(arrays["scene"], arrays["frame"], arrays["track"], strict=True)):
        unshuffled[rows[(str(key[0]), int(key[1]), int(key[2]))]] = arrays["pred"][i]
    future = torch.from_numpy(split["fut_m"])
    ade, fde = min_ade_fde(torch.from_numpy(unshuffled), future)
    expected = tail_table(ade, fde, torch.from_numpy(split["difficulty"]))
    assert payload == {"n_test": len(future), "mine": expected}
    assert torch.equal(errors["mine"][1], fde)
    text = report(payload, (difficulty, errors), "hotel", "mine", tmp_path)  # no EWTA there
    assert "# mine on hotel's test split (1197 samples)" in text and "rel_top1" in text
    assert "| hotel   | mine" in text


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
