"""The fold split has the same bytes whatever SIMD instructions numpy dispatches to: the
stage run under numpy's own dispatch and with it taken down to its X86_V2 baseline (SSE4.2)
writes identical files. On an AVX-512 machine that compares the AVX-512 path with SSE's."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from dvc.repo import Repo

from amend.kernels import PINNED

IGNORED = shutil.ignore_patterns("__pycache__", "*.pyc")
ABOVE_X86_V2 = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"  # numpy 2.4's dispatch targets


@pytest.fixture
def project(tmp_path: Path, repo: Path) -> Path:
    copy = tmp_path / "project"
    for package in ("amend", "stages"):
        shutil.copytree(repo / package, copy / package, ignore=IGNORED)
    for name in ("params.yaml", "dvc.yaml"):
        shutil.copy2(repo / name, copy / name)
    Repo.init(str(copy), no_scm=True)
    return copy


def _digests(project: Path, mirror: Path, out: str, **env: str) -> dict[str, str]:
    clean = {k: v for k, v in os.environ.items() if not k.startswith(("DVC_", "MLFLOW_", "NPY_"))}
    clean = {k: v for k, v in clean.items() if k not in PINNED}  # as from a shell
    clean.update(MLFLOW_TRACKING_URI=f"sqlite:///{project / 'mlflow.db'}", **env)
    args = ["--fold", "hotel", "--raw", str(mirror), "--out", out]
    result = subprocess.run(
        [sys.executable, "-m", "stages.fold_split", *args],
        cwd=project, env=clean, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    files = sorted((project / out).iterdir())
    return {path.name: hashlib.sha256(path.read_bytes()).hexdigest() for path in files}


def test_the_split_is_the_same_bytes_under_every_numpy_dispatch(project: Path, mirror: Path):
    native = _digests(project, mirror, "native")
    baseline = _digests(project, mirror, "baseline", NPY_DISABLE_CPU_FEATURES=ABOVE_X86_V2)
    assert set(native) == {"train.npz", "val.npz", "test.npz", "test_index.csv"}
    assert native == baseline
