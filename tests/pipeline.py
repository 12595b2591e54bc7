"""The project in a temporary copy, reproduced by real ``dvc repro`` on a tiny configuration
(session fixtures: the pipeline and grid tests share one run of the whole DAG)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import get_args

import pytest
import yaml

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")

from dvc.repo import Repo  # noqa: E402
from mlflow.tracking import MlflowClient  # noqa: E402

from amend.config.beyond import Student  # noqa: E402
from amend.kernels import PINNED  # noqa: E402

VENV_BIN = Path(sys.executable).parent
DVC = str(VENV_BIN / "dvc")
STUDENTS = get_args(Student)  # every distill student
COPIED = ["amend", "stages", "dvc.yaml", "params.yaml", ".dvcignore", ".gitignore"]
COPIED += ["metrics/inference_cost.json"]
COPIED_IF_PRESENT = [".dvc/config", "data/.gitignore", "experiments"]
IGNORED = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")


def copy_project(repo: Path, dest: Path) -> None:
    dest.mkdir()
    for name in COPIED:
        source = repo / name
        if source.is_dir():
            shutil.copytree(source, dest / name, ignore=IGNORED)
        else:
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, dest / name)
    for name in COPIED_IF_PRESENT:
        source = repo / name
        if source.is_dir():
            shutil.copytree(source, dest / name, ignore=IGNORED)
        elif source.exists():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, dest / name)


def shell_environ() -> dict[str, str]:
    """This process's environment as a stage run from a shell sees it: without the DVC,
    MLflow, amend and numpy settings of the tests, and without the kernel pins that
    importing amend set here (amend.kernels)."""
    return {
        key: value
        for key, value in os.environ.items()
        if not key.startswith(("DVC_", "MLFLOW_", "AMEND_", "NPY_")) and key not in PINNED
    }


@pytest.fixture
def stage_project(tmp_path: Path, repo: Path) -> Path:
    """The code, params.yaml and dvc.yaml in a temporary DVC project, to run stages from
    (a stage reads the params that dvc.yaml declares)."""
    copy = tmp_path / "project"
    for package in ("amend", "stages"):
        shutil.copytree(repo / package, copy / package, ignore=IGNORED)
    for name in ("params.yaml", "dvc.yaml"):
        shutil.copy2(repo / name, copy / name)
    Repo.init(str(copy), no_scm=True)
    return copy


def execute(
    args: list[str], cwd: Path, env: dict[str, str], timeout: int = 300
) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def check(result: subprocess.CompletedProcess) -> subprocess.CompletedProcess:
    assert result.returncode == 0, f"{result.args} failed:\n{result.stdout}\n{result.stderr}"
    return result


@pytest.fixture(scope="session")
def project(tmp_path_factory: pytest.TempPathFactory, repo: Path, mirror: Path) -> dict:
    """A committed copy of the project and the environment its stages run in."""
    root = tmp_path_factory.mktemp("pipeline")
    copy = root / "project"
    copy_project(repo, copy)
    env = shell_environ()
    env.update(
        PATH=f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}",
        AMEND_DATA_MIRROR=str(mirror),
        MLFLOW_TRACKING_URI=f"sqlite:///{root / 'mlflow.db'}",
        DVC_NO_ANALYTICS="true",
        MLFLOW_DISABLE_TELEMETRY="true",
    )
    git = ["git", "-c", "user.name=amend-tests", "-c", "user.email=tests@amend.invalid"]
    check(execute([*git, "init", "-q"], copy, env))
    check(execute([*git, "add", "-A"], copy, env))
    check(execute([*git, "commit", "-q", "-m", "copy"], copy, env))
    return {"root": copy, "env": env, "uri": env["MLFLOW_TRACKING_URI"]}


def table_page(path: Path) -> str:
    """A report page with its table cells' padding removed: ``| a | b |``."""
    return re.sub(r" *\| *", " | ", path.read_text())


def mlflow_runs(uri: str) -> list:
    client = MlflowClient(tracking_uri=uri)
    ids = [e.experiment_id for e in client.search_experiments()]
    return client.search_runs(ids) if ids else []


@pytest.fixture(scope="session")
def reproduced(project: dict) -> dict:
    """The copy after ``dvc repro fold-split@univ`` (fetch, then the univ fold)."""
    check(execute([DVC, "repro", "fold-split@univ"], project["root"], project["env"]))
    return project


@pytest.fixture(scope="session")
def amend_run(reproduced: dict) -> dict:
    """The whole DAG (``dvc repro``) on univ, the fold of the smallest training split (13933
    samples, a third of the others'): one epoch per training, C = 2, Table IV's stages
    (edits params: tests last)."""
    root, env = reproduced["root"], reproduced["env"]
    params = yaml.safe_load((root / "params.yaml").read_text())
    params["folds"] = ["univ"]
    params["train"].update(max_steps=1, batch_size=1024)  # one epoch of 14 steps
    params["cluster"].update(n_clusters=2, n_init=1)
    # the Trajectron++ CVAE's one epoch was 40 % of this run's time; the baseline stage runs
    # for the contrastive method, the CVAE has its own tests (tests/models/)
    params["baselines"]["methods"] = ["contrastive"]
    params["fend"].update(granularities=[2, 3], n_init=1, epochs=1, autoencoder_samples=512)
    params["fend"]["autoencoder_train"] = {"max_steps": 1, "batch_size": 256}
    params["beyond"]["folds"] = ["univ"]  # Table IV's stages and the router diagnostics
    # the percentile form, whichever the study keeps: the weighted student needs its weights
    params["beyond"]["weighted"] |= {"form": "percentile", "betas": [0.0, 3.0]}
    params["beyond"]["seed_ensemble"]["members"] = 2
    params["beyond"]["distill"]["students"] = list(STUDENTS)  # all, whichever the study keeps
    (root / "params.yaml").write_text(yaml.safe_dump(params))
    result = check(execute([DVC, "repro"], root, env, timeout=1500))
    return {**reproduced, "params": params, "stdout": result.stdout}
