"""How a stage fails, run as DVC runs it: a bad params.yaml value or data file as one
line naming it, anything else with its traceback (``stages.common``'s excepthook)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from amend.data.raw import split_files
from tests.pipeline import shell_environ

PYTHON = sys.executable


@pytest.fixture
def project(stage_project: Path) -> Path:
    return stage_project


def _run(project: Path, *args: str) -> subprocess.CompletedProcess:
    env = shell_environ()
    env.update(
        MLFLOW_TRACKING_URI=f"sqlite:///{project.parent / 'mlflow.db'}",
        MLFLOW_DISABLE_TELEMETRY="true",
    )
    return subprocess.run(
        [PYTHON, *args], cwd=project, env=env, capture_output=True, text=True, timeout=120
    )


def _fold_split(project: Path, fold: str = "univ") -> subprocess.CompletedProcess:
    out = project / "data" / "folds" / fold
    return _run(
        project, "-m", "stages.fold_split", "--fold", fold, "--raw", "raw", "--out", str(out)
    )


def _error_lines(result: subprocess.CompletedProcess) -> list[str]:
    return [line for line in result.stderr.splitlines() if line.startswith("error: ")]


def test_an_invalid_param_is_one_message_naming_the_key(project: Path) -> None:
    params = yaml.safe_load((project / "params.yaml").read_text())
    params["data"]["radius_m"] = 0
    (project / "params.yaml").write_text(yaml.safe_dump(params))
    result = _fold_split(project)
    assert result.returncode != 0
    assert result.stderr.startswith("error: params.yaml: invalid parameters")
    assert "data.radius_m" in result.stderr
    assert "Traceback" not in result.stderr
    assert not (project / "data").exists()


def test_a_fold_that_is_none_is_one_message(project: Path) -> None:
    result = _fold_split(project, fold="atlantis")
    assert result.returncode != 0
    assert _error_lines(result) == [
        "error: --fold atlantis: not one of the folds ['eth', 'hotel', 'univ', 'zara1', 'zara2']"
    ]
    assert "Traceback" not in result.stderr


def test_a_stage_that_dvc_yaml_lacks_is_one_message(project: Path) -> None:
    params = yaml.safe_load((project / "params.yaml").read_text())
    (project / "params.yaml").write_text(yaml.safe_dump({**params, "folds": ["eth"]}))
    result = _fold_split(project, fold="univ")
    assert result.returncode != 0
    assert _error_lines(result)[0].startswith("error: stage fold-split@univ: its params in")
    assert "Traceback" not in result.stderr


def test_a_malformed_raw_file_is_one_line_naming_the_file(project: Path) -> None:
    # the first file fold-split reads for univ's training split
    first = Path("raw") / split_files("univ", "train")[0][1]
    (project / first).parent.mkdir(parents=True)
    (project / first).write_text("10\t1\t3.5\t2.0\n20\t1\tnan\t2.1\n")
    result = _fold_split(project)
    assert result.returncode != 0
    assert _error_lines(result) == [
        f"error: {first}:2: expected four finite numbers 'frame track x y', "
        "got '20\\t1\\tnan\\t2.1'"
    ]
    assert "Traceback" not in result.stderr


def _script(project: Path, raised: str) -> subprocess.CompletedProcess:
    """A stage that parses its arguments as every stage does, then raises ``raised``
    (named as the stage ``fetch``, which declares no params)."""
    script = project / "fetch.py"
    script.write_text(
        "from amend.errors import InputError\n"
        "from stages.common import parse_args\n\n"
        "parse_args(__doc__, 'out')\n"
        f"raise {raised}\n"
    )
    return _run(project, str(script), "--out", "out")


def test_a_later_input_check_just_raises_input_error(project: Path) -> None:
    result = _script(project, "InputError('cluster.n_clusters: more than the samples')")
    assert result.returncode == 1
    assert result.stderr == "error: cluster.n_clusters: more than the samples\n"


def test_an_unexpected_error_keeps_its_traceback(project: Path) -> None:
    result = _script(project, "RuntimeError('a bug')")
    assert result.returncode == 1
    assert result.stderr.startswith("Traceback (most recent call last):")
    assert result.stderr.rstrip().endswith("RuntimeError: a bug")
