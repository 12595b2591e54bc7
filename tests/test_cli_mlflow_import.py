"""amend.cli.mlflow_import: the committed records into a real MLflow store, read back."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml
from mlflow.tracking import MlflowClient

from amend.cli.mlflow_import import RECORD_TAG, import_all
from amend.tracking import flat_metrics

SWEEP = ["alpha-0-univ", "alpha-1-univ"]
LEGACY = "legacy-central-eth-fend"


@pytest.fixture
def root(repo: Path, tmp_path: Path) -> Path:
    """A project with this run's metrics and three of the committed records."""
    root = tmp_path / "project"
    ignore = shutil.ignore_patterns("*.npz")
    shutil.copytree(repo / "metrics" / "folds", root / "metrics" / "folds", ignore=ignore)
    shutil.copy2(repo / "metrics" / "summary.json", root / "metrics" / "summary.json")
    for name in (*SWEEP, LEGACY):
        shutil.copytree(repo / "experiments" / name, root / "experiments" / name, ignore=ignore)
    index = {"sweeps": {"alpha-univ": {"key": "expert.alpha", "records": SWEEP}},
             "legacy": {"eth": {"fend": LEGACY}}}  # fmt: skip
    (root / "experiments" / "index.yaml").write_text(yaml.safe_dump(index))
    return root


def _runs(uri: str, study: str) -> dict:
    client = MlflowClient(tracking_uri=uri)
    experiment = client.get_experiment_by_name(study)
    return {
        run.data.tags[RECORD_TAG]: run for run in client.search_runs([experiment.experiment_id])
    }


def test_every_record_becomes_a_run_with_its_params_and_metrics(root, tmp_path):
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    counts, failed = import_all(uri, root)
    assert counts == {"added": 4, "kept": 0, "updated": 0} and failed == []
    sweep = _runs(uri, "amend: sweep alpha-univ")
    assert set(sweep) == set(SWEEP)
    for name, run in sweep.items():
        summary = json.loads((root / "experiments" / name / "summary.json").read_text())
        assert run.data.params["expert.alpha"] == str(summary["setup"]["expert.alpha"])
        # every mean of the summary and every per-fold block of the record's files
        expected = flat_metrics(summary["mean"])
        for path in (root / "experiments" / name / "folds").glob("*/*.json"):
            blocks = json.loads(path.read_text())
            blocks.pop("n_test")
            expected |= flat_metrics(blocks, f"{path.parent.name}.")
        assert {k: run.data.metrics[k] for k in expected} == expected
        meta = yaml.safe_load((root / "experiments" / name / "record.yaml").read_text())
        assert run.data.tags["mlflow.source.git.commit"] == meta["baseline_commit"]
        assert run.data.metrics["top1.fde"] == summary["mean"]["amend"]["top1"]["fde"]
        assert run.data.metrics["univ.ewta.all.ade"] == summary["mean"]["ewta"]["all"]["ade"]
        router = summary["mean"]["routing_accuracy"]["router"]["fde"]
        assert run.data.metrics["routing_accuracy.router.fde"] == router
        assert (
            run.data.tags["amend.folds"] == "univ"
            and run.data.tags["amend.protocol"] == "leak-free"
        )
    (legacy,) = _runs(uri, "amend: legacy").values()
    assert (
        legacy.data.params["data.derivative"] == "central" and "top1.fde" not in legacy.data.metrics
    )
    (this,) = _runs(uri, "amend: this run").values()
    summary = json.loads((root / "metrics" / "summary.json").read_text())
    assert this.data.metrics["all.fde"] == summary["mean"]["amend"]["all"]["fde"]
    assert this.data.tags["amend.folds"] == "eth+hotel+univ+zara1+zara2"


def test_a_second_import_is_a_no_op_and_a_changed_record_replaces_its_run(root, tmp_path):
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    import_all(uri, root)
    before = {name: run.info.run_id for name, run in _runs(uri, "amend: sweep alpha-univ").items()}
    assert import_all(uri, root) == ({"added": 0, "kept": 4, "updated": 0}, [])
    after = {name: run.info.run_id for name, run in _runs(uri, "amend: sweep alpha-univ").items()}
    assert after == before
    path = root / "experiments" / SWEEP[1] / "summary.json"
    summary = json.loads(path.read_text())
    summary["mean"]["amend"]["top1"]["fde"] = 9.5
    path.write_text(json.dumps(summary))
    assert import_all(uri, root) == ({"added": 0, "kept": 3, "updated": 1}, [])
    runs = _runs(uri, "amend: sweep alpha-univ")
    assert runs[SWEEP[1]].data.metrics["top1.fde"] == 9.5 and len(runs) == 2
    assert runs[SWEEP[0]].info.run_id == before[SWEEP[0]]


def test_a_malformed_record_is_reported_by_name_and_the_rest_import(root, tmp_path):
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    (root / "experiments" / SWEEP[1] / "summary.json").write_text("{not json")
    (root / "experiments" / LEGACY / "record.yaml").unlink()
    counts, failed = import_all(uri, root)
    assert counts["added"] == 2  # this run and the sweep's other record
    assert len(failed) == 2 and any(SWEEP[1] in line for line in failed)
    assert any(f"{LEGACY}: " in line and "no record.yaml" in line for line in failed)
    assert set(_runs(uri, "amend: sweep alpha-univ")) == {SWEEP[0]}
