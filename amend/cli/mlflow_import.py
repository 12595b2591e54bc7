"""Fill an MLflow store from the committed experiment records and this workspace's run.

    python -m amend.cli.mlflow_import [--uri URI] [--root .]

URI: ``MLFLOW_TRACKING_URI``, else ``sqlite:///<root>/mlflow.db`` (the stages' store).
One MLflow experiment per study of ``experiments/index.yaml``: ``amend: this run``, each
sweep (``amend: sweep <id>``), each seed group (``amend: seeds <id>``), ``amend: table2``
and ``amend: legacy``; in each, one run per record with its params flat
(``expert.alpha``, ``cluster.n_clusters``, ...), AMEND's mean over its folds as
``top1.fde``, ``all.fde``, ... (every method also as ``<method>.top1.fde`` and per fold as
``<fold>.<method>.top1.fde``; routing accuracy as ``routing_accuracy.<selection>.fde``),
tags (protocol, folds, seed, record, code commit) and the record's files as artifacts.

A run is keyed by its study and record (tags ``amend.study``, ``amend.record``) and
carries a hash of the record's files: importing again adds and changes nothing, and a
record whose files changed gets its run replaced. A record that cannot be read is
reported by name, the others still import, and the command exits non-zero.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from pathlib import Path

from amend.records import RecordError, load_index, load_record
from amend.report.common import merge_fold
from amend.tracking import default_uri, flat_metrics

STUDY_TAG, RECORD_TAG, HASH_TAG = "amend.study", "amend.record", "amend.record_hash"
THIS_RUN = "this run"
HEADLINE = "amend"  # the method whose means are logged without a prefix
SETUP_PARAMS = ("seed", "cluster.basis", "cluster.n_clusters", "cluster.n_init",
                "expert.alpha", "expert.init", "route.method")  # fmt: skip


def studies(root: Path) -> dict[str, list[str]]:
    """{MLflow experiment name: record names} of the index, and this run's."""
    index = load_index(root / "experiments")
    found = {f"amend: {THIS_RUN}": [THIS_RUN], "amend: table2": list(index.table2)}
    found |= {f"amend: sweep {gid}": list(s.records) for gid, s in index.sweeps.items()}
    found |= {f"amend: seeds {gid}": list(names) for gid, names in index.seeds.items()}
    legacy = [name for methods in index.legacy.values() for name in methods.values()]
    found["amend: legacy"] = list(dict.fromkeys(legacy))
    return {study: names for study, names in found.items() if names}


def files_of(root: Path, name: str) -> list[Path]:
    """The files a record's run is made from (its artifacts), in a stable order."""
    if name == THIS_RUN:
        return sorted((root / "metrics" / "folds").glob("*/*.json"))
    folder = root / "experiments" / name
    return sorted(p for p in folder.rglob("*") if p.is_file() and p.suffix in (".json", ".yaml"))


def contents(root: Path, name: str) -> dict:
    """A record as the run logs it: {"summary", "folds": {fold: metrics}, "meta"}."""
    if name == THIS_RUN:
        per_fold = {}
        for fold in sorted({p.parent.name for p in files_of(root, name)}):
            files = sorted((root / "metrics" / "folds" / fold).glob("*.json"))
            per_fold[fold] = merge_fold({str(f): json.loads(f.read_text()) for f in files})
        summary = json.loads((root / "metrics" / "summary.json").read_text())
        return {"summary": summary, "folds": per_fold, "meta": {"name": THIS_RUN}}
    record = load_record(root / "experiments" / name)
    folds = {fold: merge_fold(files) for fold, files in record["folds"].items()}
    return {"summary": record["summary"], "folds": folds, "meta": record["meta"]}


def run_values(record: dict) -> tuple[dict[str, str], dict[str, float], dict[str, str]]:
    """(params, metrics, tags) of a record's run."""
    summary, meta = record["summary"], record["meta"]
    setup = {"seed": 0, **summary.get("setup", {})}
    params = {key: json.dumps(v) if isinstance(v, list) else str(v)
              for key, v in (meta.get("params") or {}).items()}  # fmt: skip
    params |= {key: str(setup[key]) for key in SETUP_PARAMS if key in setup}  # as summarised
    params["data.derivative"] = summary["protocol"]["derivative"]
    metrics = flat_metrics(summary["mean"])
    metrics |= {
        key.split(".", 1)[1]: v for key, v in metrics.items() if key.startswith(f"{HEADLINE}.")
    }
    metrics |= flat_metrics({fold: m for fold, m in record["folds"].items()})
    metrics = {key: value for key, value in metrics.items() if not key.endswith("n_test")}
    folds = "+".join(summary["n_test"])
    tags = {
        "amend.protocol": "legacy" if summary["protocol"]["leaking"] else "leak-free",
        "amend.folds": folds,
        "amend.seed": params.get("seed", "0"),
        "mlflow.source.git.commit": str(meta.get("baseline_commit") or ""),
        "amend.dvc_exp_rev": str(meta.get("dvc_exp_rev") or ""),
    }
    return params, metrics, tags


def digest(root: Path, name: str) -> str:
    hashed = hashlib.sha256()
    for path in files_of(root, name) + (
        [root / "metrics" / "summary.json"] if name == THIS_RUN else []
    ):
        hashed.update(str(path.relative_to(root)).encode())
        hashed.update(path.read_bytes())
    return hashed.hexdigest()[:16]


def import_record(client, experiment_id: str, study: str, root: Path, name: str) -> str:
    """Create, keep or replace the run of ``name`` in ``study``: 'added', 'kept', 'updated'."""
    from mlflow.entities import Metric, Param, RunTag

    key = f"tags.`{STUDY_TAG}` = '{study}' and tags.`{RECORD_TAG}` = '{name}'"
    found = client.search_runs([experiment_id], key)
    current = digest(root, name)
    if found and found[0].data.tags.get(HASH_TAG) == current and len(found) == 1:
        return "kept"
    record = contents(root, name)  # before deleting anything: a bad record keeps its run
    params, metrics, tags = run_values(record)
    for run in found:
        client.delete_run(run.info.run_id)
    tags |= {STUDY_TAG: study, RECORD_TAG: name, HASH_TAG: current}
    run = client.create_run(experiment_id, run_name=name, tags=tags)
    client.log_batch(
        run.info.run_id,
        params=[Param(k, v) for k, v in sorted(params.items())],
        tags=[RunTag(k, v) for k, v in tags.items()],
    )
    logged = [Metric(k, v, 0, 0) for k, v in sorted(metrics.items())]
    for start in range(0, len(logged), 1000):  # MLflow's limit of one batch
        client.log_batch(run.info.run_id, metrics=logged[start : start + 1000])
    for path in files_of(root, name):
        folder = path.parent.relative_to(root)
        client.log_artifact(run.info.run_id, str(path), str(folder))
    client.set_terminated(run.info.run_id)
    return "updated" if found else "added"


def import_all(uri: str, root: Path) -> tuple[dict[str, int], list[str]]:
    """Import every study; returns the counts of added, kept and updated runs and the
    records that could not be read (with why)."""
    os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
    from mlflow.tracking import MlflowClient

    client = MlflowClient(tracking_uri=uri)
    counts, failed = {"added": 0, "kept": 0, "updated": 0}, []
    for study, names in studies(root).items():
        experiment = client.get_experiment_by_name(study)
        if experiment is None:
            location = (root / "mlruns").resolve().as_uri()
            experiment_id = client.create_experiment(study, location)
        else:
            experiment_id = experiment.experiment_id
        for name in names:
            try:
                counts[import_record(client, experiment_id, study, root, name)] += 1
            except (RecordError, OSError, ValueError, KeyError) as error:
                failed.append(f"{study}: {name}: {error}")
    return counts, failed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--uri", help="MLflow tracking URI (default: MLFLOW_TRACKING_URI)")
    parser.add_argument("--root", type=Path, default=Path("."))
    args = parser.parse_args()
    root = args.root.resolve()
    uri = args.uri or os.environ.get("MLFLOW_TRACKING_URI") or default_uri(root)
    counts, failed = import_all(uri, root)
    print(", ".join(f"{n} runs {what}" for what, n in counts.items()) + f" in {uri}")
    for line in failed:
        print(f"error: {line}", file=sys.stderr)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
