"""Real ``dvc repro`` in a temporary copy of the project, with MLflow in a temporary store."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from amend.data.raw import SCENES

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")

from mlflow.tracking import MlflowClient  # noqa: E402

VENV_BIN = Path(sys.executable).parent
DVC = str(VENV_BIN / "dvc")
COPIED = ["amend", "stages", "dvc.yaml", "params.yaml", ".dvcignore", ".gitignore"]
COPIED_IF_PRESENT = [".dvc/config", "data/.gitignore"]
IGNORED = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")


def _copy_project(repo: Path, dest: Path) -> None:
    dest.mkdir()
    for name in COPIED:
        source = repo / name
        if source.is_dir():
            shutil.copytree(source, dest / name, ignore=IGNORED)
        else:
            shutil.copy2(source, dest / name)
    for name in COPIED_IF_PRESENT:
        if (repo / name).exists():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(repo / name, dest / name)


def _run(args: list[str], cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def _check(result: subprocess.CompletedProcess) -> subprocess.CompletedProcess:
    assert result.returncode == 0, f"{result.args} failed:\n{result.stdout}\n{result.stderr}"
    return result


@pytest.fixture(scope="module")
def project(tmp_path_factory: pytest.TempPathFactory, repo: Path, mirror: Path) -> dict:
    """A committed copy of the project and the environment its stages run in."""
    root = tmp_path_factory.mktemp("pipeline")
    copy = root / "project"
    _copy_project(repo, copy)
    env = {
        key: value
        for key, value in os.environ.items()
        if not key.startswith(("DVC_", "MLFLOW_", "AMEND_"))
    }
    env.update(
        PATH=f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}",
        AMEND_DATA_MIRROR=str(mirror),
        MLFLOW_TRACKING_URI=f"sqlite:///{root / 'mlflow.db'}",
        DVC_NO_ANALYTICS="true",
        MLFLOW_DISABLE_TELEMETRY="true",
    )
    git = ["git", "-c", "user.name=amend-tests", "-c", "user.email=tests@amend.invalid"]
    _check(_run([*git, "init", "-q"], copy, env))
    _check(_run([*git, "add", "-A"], copy, env))
    _check(_run([*git, "commit", "-q", "-m", "copy"], copy, env))
    return {"root": copy, "env": env, "uri": env["MLFLOW_TRACKING_URI"]}


def _runs(uri: str) -> list:
    client = MlflowClient(tracking_uri=uri)
    ids = [e.experiment_id for e in client.search_experiments()]
    return client.search_runs(ids) if ids else []


@pytest.fixture(scope="module")
def reproduced(project: dict) -> dict:
    """The copy after ``dvc repro fold-split@hotel`` (fetch, then the hotel fold)."""
    _check(_run([DVC, "repro", "fold-split@hotel"], project["root"], project["env"]))
    return project


@pytest.mark.slow
def test_fold_split_outputs(reproduced: dict) -> None:
    root = reproduced["root"]
    raw = [p for p in (root / "data" / "raw").rglob("*") if p.is_file()]
    assert len(raw) == 24
    out = root / "data" / "folds" / "hotel"
    for name in ("train.npz", "val.npz", "test.npz", "test_index.csv"):
        assert (out / name).is_file(), name

    with np.load(out / "test.npz", allow_pickle=False) as test:
        scene, frame, track = test["scene"], test["frame"], test["track"]
        difficulty = test["difficulty"]
    index = pd.read_csv(out / "test_index.csv")
    assert list(index.columns) == ["scene", "frame", "track", "difficulty"]
    assert len(index) == len(frame) > 0
    # same samples in the same order as test.npz
    assert index["scene"].tolist() == [SCENES[i] for i in scene]
    assert index["frame"].tolist() == frame.tolist()
    assert index["track"].tolist() == track.tolist()
    np.testing.assert_allclose(index["difficulty"], difficulty, rtol=1e-6, atol=1e-7)


@pytest.mark.slow
def test_fold_split_runs_are_tracked(reproduced: dict) -> None:
    runs = _runs(reproduced["uri"])
    parents = [r for r in runs if r.data.tags.get("amend.role") == "pipeline"]
    assert len(parents) == 1
    children = {r.info.run_name: r for r in runs if r is not parents[0]}
    assert set(children) == {"fetch", "fold-split@hotel"}
    for child in children.values():
        assert child.data.tags["mlflow.parentRunId"] == parents[0].info.run_id
        assert child.info.status == "FINISHED"
    split = children["fold-split@hotel"]
    with np.load(reproduced["root"] / "data/folds/hotel/test.npz", allow_pickle=False) as test:
        n_test = len(test["frame"])
    assert split.data.metrics["test.n_samples"] == n_test
    assert split.data.tags["amend.fold"] == "hotel"
    assert split.data.params["data.radius_m"] == "3.0"
    assert children["fetch"].data.metrics["n_files"] == 24


@pytest.mark.slow
def test_a_second_repro_runs_nothing(reproduced: dict) -> None:
    root, env, uri = reproduced["root"], reproduced["env"], reproduced["uri"]
    before = len(_runs(uri))
    again = _check(_run([DVC, "repro", "fold-split@hotel"], root, env))
    assert "Running stage" not in again.stdout
    status = _check(_run([DVC, "status", "--with-deps", "fold-split@hotel"], root, env))
    assert "up to date" in status.stdout
    assert len(_runs(uri)) == before


@pytest.mark.slow
def test_invalid_params_stop_the_stage_before_any_output(reproduced: dict) -> None:
    root, env, uri = reproduced["root"], reproduced["env"], reproduced["uri"]
    params_path = root / "params.yaml"
    original = params_path.read_text()
    params = yaml.safe_load(original)
    params["expert"] = {"alpha": 2.0}
    params_path.write_text(yaml.safe_dump(params))
    before = len(_runs(uri))
    try:
        out = root / "data" / "folds" / "hotel-invalid"
        args = ["--fold", "hotel", "--raw", "data/raw", "--out", str(out)]
        result = _run([str(VENV_BIN / "python"), "-m", "stages.fold_split", *args], root, env)
        assert result.returncode != 0
        assert "expert.alpha" in result.stderr
        assert not out.exists()
        forced = _run([DVC, "repro", "-f", "-s", "fold-split@hotel"], root, env)
        assert forced.returncode != 0
        assert "expert.alpha" in forced.stdout + forced.stderr
        assert len(_runs(uri)) == before  # refused before any MLflow run was opened
    finally:
        params_path.write_text(original)
        # `repro -f` removed the old outputs before running; put them back from the cache
        _check(_run([DVC, "checkout", "fold-split@hotel"], root, env))
    status = _check(_run([DVC, "status", "--with-deps", "fold-split@hotel"], root, env))
    assert "up to date" in status.stdout


def _imported_modules(script: Path) -> set[str]:
    tree = ast.parse(script.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
    return names


def _covered(path: str, deps: list[str]) -> bool:
    return any(path == dep or path.startswith(dep.rstrip("/") + "/") for dep in deps)


def test_stages_depend_on_the_code_that_writes_their_outputs(repo: Path) -> None:
    # STYLE: "every dependency ... declared in dvc.yaml". A stage that writes its outputs
    # through amend/io.py must re-run when io.py changes (e.g. compressed .npz), or
    # `dvc repro` keeps outputs the current code would not produce.
    stages = yaml.safe_load((repo / "dvc.yaml").read_text())["stages"]
    missing = []
    for name, stage in stages.items():
        body = stage.get("do", stage)
        module = body["cmd"].split("-m ", 1)[1].split()[0]  # python -m stages.<name> ...
        script = repo / (module.replace(".", "/") + ".py")
        deps = [str(dep) for dep in body.get("deps", [])]
        for imported in _imported_modules(script):
            if imported == "amend.io" and not _covered("amend/io.py", deps):
                missing.append(f"{name}: amend/io.py")
    assert not missing, f"stages writing through amend.io without depending on it: {missing}"


@pytest.mark.slow
def test_pretrain_and_report_through_dvc(reproduced: dict) -> None:
    """One epoch of pretrain@hotel and the report, in the copy (last: it edits params)."""
    import json

    import torch

    from amend.config import BackboneConfig
    from amend.models.registry import build_backbone

    root, env, uri = reproduced["root"], reproduced["env"], reproduced["uri"]
    params = yaml.safe_load((root / "params.yaml").read_text())
    params["folds"] = ["hotel"]
    params["train"]["max_steps"] = 1  # one epoch
    (root / "params.yaml").write_text(yaml.safe_dump(params))
    result = _check(_run([DVC, "repro", "report"], root, env))
    assert "Running stage 'fold-split@hotel'" not in result.stdout  # cached, params unrelated

    fold = json.loads((root / "metrics/folds/hotel.json").read_text())
    with np.load(root / "data/folds/hotel/test.npz", allow_pickle=False) as test:
        assert fold["n_test"] == len(test["frame"])
    block = fold["ewta"]
    assert set(block) == {"all", "top1", "top3", "top5", "var97"}
    assert all(0 < block[row][m] < 20 for row in block for m in ("ade", "fde"))
    assert block["top1"]["fde"] > block["all"]["fde"]  # the tail is harder than the average
    summary = json.loads((root / "metrics/summary.json").read_text())
    assert summary["mean"]["ewta"] == summary["weighted"]["ewta"] == block  # one fold
    assert summary["protocol"] == {"derivative": "backward", "leaking": False}
    assert "Traj++ EWTA" in (root / "reports/table1.md").read_text()
    assert len(pd.read_csv(root / "plots/pretrain/hotel.csv")) == 1

    checkpoint = torch.load(root / "models/pretrain/hotel.pt", weights_only=True)
    build_backbone(BackboneConfig(**checkpoint["config"])).load_state_dict(checkpoint["state_dict"])

    runs = {r.info.run_name: r for r in _runs(uri)}
    client = MlflowClient(tracking_uri=uri)
    pretrain = runs["pretrain@hotel"]
    assert [m.step for m in client.get_metric_history(pretrain.info.run_id, "val_fde")] == [1]
    assert pretrain.data.params["train.max_steps"] == "1"
    parent = client.get_run(runs["report"].data.tags["mlflow.parentRunId"])
    assert parent.data.tags["amend.role"] == "pipeline"
    assert parent.data.params["expert.alpha"] == str(params["expert"]["alpha"])
    assert parent.data.metrics["mean.ewta.all.fde"] == pytest.approx(block["all"]["fde"])
