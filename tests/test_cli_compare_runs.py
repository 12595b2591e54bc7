"""amend.cli.compare_runs: a revision's fold metrics against the workspace's, with the
spread over seeds beside each change."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from amend.cli.compare_runs import compare, seed_spread
from amend.records import load_record


def _block(fde: float) -> dict:
    return {row: {"ade": fde / 2, "fde": fde} for row in ("top1", "top3", "top5", "all", "var97")}


def test_the_spread_is_the_std_over_the_folds_seed_records(repo: Path) -> None:
    spread = seed_spread(repo / "experiments", "univ")
    names = yaml.safe_load((repo / "experiments/index.yaml").read_text())["seeds"]["univ"]
    tops = [load_record(repo / "experiments" / n)["summary"]["mean"]["ewta"]["top1"]["fde"]
            for n in names]  # fmt: skip
    assert spread["ewta"]["top1"] == pytest.approx(np.std(tops, ddof=1))
    assert "routing_accuracy" not in spread
    assert "contrastive" not in spread  # the seed records hold one baseline run, copied


def test_each_change_is_set_against_the_spread(tmp_path: Path, monkeypatch) -> None:
    folds = tmp_path / "metrics/folds/univ"
    folds.mkdir(parents=True)
    monkeypatch.chdir(tmp_path)
    (folds / "ewta.json").write_text(json.dumps({"n_test": 9, "ewta": _block(1.0)}))
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t.invalid"]
    for args in (["init", "-q"], ["add", "-A"], ["commit", "-q", "-m", "before"]):
        subprocess.run([*git, *args], check=True)
    (folds / "ewta.json").write_text(json.dumps({"n_test": 9, "ewta": _block(1.25)}))
    experiments = tmp_path / "experiments"
    experiments.mkdir()
    (experiments / "index.yaml").write_text("seeds: {}\n")
    rows = {r["row"]: r for r in compare("HEAD", ["univ"], experiments)}
    assert set(rows) == {"top1", "top3", "top5", "all"}
    assert (rows["top1"]["before"], rows["top1"]["after"], rows["top1"]["change"]) == (
        "1.000", "1.250", "+0.250",
    )  # fmt: skip
    assert rows["top1"][""] == ""  # no seed runs: no spread to exceed
