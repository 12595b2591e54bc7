"""The fold split has the same bytes whatever SIMD instructions numpy dispatches to: the
stage run under numpy's own dispatch and with it taken down to its X86_V2 baseline (SSE4.2)
writes identical files. On an AVX-512 machine that compares the AVX-512 path with SSE's."""

from __future__ import annotations

import hashlib
import subprocess
import sys
from pathlib import Path

import pytest

from tests.pipeline import shell_environ

ABOVE_X86_V2 = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"  # numpy 2.4's dispatch targets


@pytest.fixture
def project(stage_project: Path) -> Path:
    return stage_project


def _digests(project: Path, mirror: Path, out: str, **env: str) -> dict[str, str]:
    clean = shell_environ()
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
