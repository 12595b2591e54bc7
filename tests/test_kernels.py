"""amend.kernels: torch's CPU kernels pinned to AVX2 before torch loads, in one place."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from amend import kernels
from tests.pipeline import shell_environ

PROBE = "import amend, os, torch; print(torch.backends.cpu.get_cpu_capability(), os.environ.get('MKL_CBWR'))"  # noqa: E501


def _python(code: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", code], env={**shell_environ(), **env}, capture_output=True,
        text=True,
    )  # fmt: skip


def test_avx2_is_read_from_the_cpu_flags(tmp_path: Path) -> None:
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text("model name\t: Some CPU\nflags\t\t: fpu sse2 avx fma avx2\n")
    assert kernels.has_avx2(cpuinfo)
    cpuinfo.write_text("model name\t: Some CPU\nflags\t\t: fpu sse2 avx\n")
    assert not kernels.has_avx2(cpuinfo)
    assert not kernels.has_avx2(tmp_path / "absent")


@pytest.mark.skipif(not kernels.has_avx2(), reason="this CPU has no AVX2: nothing is pinned")
def test_importing_amend_pins_the_kernels_before_torch_loads() -> None:
    result = _python(PROBE)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["AVX2", "AVX2,STRICT"]


def test_native_leaves_the_cpu_its_own_kernels() -> None:
    result = _python(PROBE, AMEND_KERNELS="native")
    assert result.returncode == 0, result.stderr
    assert result.stdout.split()[1] == "None"  # MKL_CBWR unset


@pytest.mark.skipif(not kernels.has_avx2(), reason="this CPU has no AVX2: nothing is pinned")
def test_torch_loaded_first_is_an_error_naming_the_fix() -> None:
    result = _python("import torch, amend")
    assert result.returncode != 0
    assert "torch was imported before amend" in result.stderr
    assert "ATEN_CPU_CAPABILITY=avx2" in result.stderr


def test_an_unknown_switch_is_an_error() -> None:
    result = _python("import amend", AMEND_KERNELS="fast")
    assert result.returncode != 0
    assert "AMEND_KERNELS=fast: expected pinned or native" in result.stderr


def test_the_machine_names_the_cpu_and_the_kernels() -> None:
    machine = kernels.machine()
    assert machine["kernels"] == kernels.setting()
    assert machine["cpu"] and machine["torch"]


REPO = Path(__file__).resolve().parents[1]
TORCH_FIRST = sorted(
    p.stem for p in (REPO / "stages").glob("*.py") if "\nimport torch\n" in p.read_text()
)


@pytest.mark.skipif(not kernels.has_avx2(), reason="this CPU has no AVX2: nothing is pinned")
@pytest.mark.parametrize("script", TORCH_FIRST)
def test_a_stage_that_imports_torch_itself_runs_pinned_from_a_shell(script: str) -> None:
    """``python -m stages.<script>`` imports the package ``stages`` first, which imports
    amend: the pin holds although the script's own first import is torch."""
    code = (
        f"import runpy, sys; sys.argv = ['{script}', '--help']; "
        f"runpy.run_module('stages.{script}', run_name='__main__')"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True,
        env=shell_environ(),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "usage:" in result.stdout
