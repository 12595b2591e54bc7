"""Delete the per-fold results, Fig. 2's matrices and learning curves in a workspace that
belong to a setup other than its params.

    python -m amend.prune [--root .]

``make experiment`` runs it after ``dvc exp run``, before the report and the archive. An
experiment of some targets only (``TARGETS=...``) leaves the committed run's outputs of
every other stage in the workspace. An output is of another setup (another protocol,
another seed) when its stage's dvc.lock entry records parameters other than params.yaml's,
or inputs other than the outputs that the stages upstream now record, or such a stage is
upstream of it. The report and the archive must not mix those in, nor time in timings.md
a stage the experiment did not run. The code is not compared: an experiment runs the
committed code.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import yaml

# the per-fold results, Fig. 2's matrices and the learning curves (files or folders) the
# report and archive read
PRUNED = ("metrics/folds/", "metrics/val/", "reports/expert_cluster/", "plots/")
_MISSING = object()


def _param(params: dict, key: str) -> object:
    """params.yaml's value of a dotted key (``data.derivative``), ``_MISSING`` if absent."""
    value: object = params
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            return _MISSING
        value = value[part]
    return value


def stale_stages(lock: dict, params: dict) -> set[str]:
    """The stages of ``lock`` (a parsed dvc.lock) whose entry is of another setup than
    ``params`` (a parsed params.yaml), or that have such a stage upstream."""
    stages = lock["stages"]
    producers = {
        out["path"]: (name, out.get("md5"))
        for name, entry in stages.items()
        for out in entry.get("outs", [])
    }
    stale, upstream = set(), {}
    for name, entry in stages.items():
        deps = [dep for dep in entry.get("deps", []) if dep["path"] in producers]
        upstream[name] = {producers[dep["path"]][0] for dep in deps}
        recorded = entry.get("params", {}).get("params.yaml", {})
        if any(_param(params, key) != value for key, value in recorded.items()) or any(
            dep.get("md5") != producers[dep["path"]][1] for dep in deps
        ):
            stale.add(name)
    while grown := {name for name, ups in upstream.items() if ups & stale} - stale:
        stale |= grown
    return stale


def prune(root: Path) -> list[str]:
    """Delete the ``PRUNED`` outputs of ``stale_stages`` in the workspace at ``root``.

    Refuses, deleting nothing, when a fold of params.yaml's ``folds`` would be left with no
    metrics file: that experiment needs the fold's stages in its targets, or the fold out.
    Returns the deleted paths.
    """
    lock = yaml.safe_load((root / "dvc.lock").read_text())
    params = yaml.safe_load((root / "params.yaml").read_text())
    stale = stale_stages(lock, params)
    present = {
        out["path"]: name
        for name, entry in lock["stages"].items()
        for out in entry.get("outs", [])
        if out["path"].startswith(PRUNED) and (root / out["path"]).exists()
    }
    doomed = sorted(path for path, name in present.items() if name in stale)
    for fold in params["folds"]:
        kept = [p for p in present if p.startswith(f"metrics/folds/{fold}/") and p not in doomed]
        if not any(p.endswith(".json") for p in kept):
            raise ValueError(
                f"{root / 'dvc.lock'}: every metrics file of fold {fold!r} is of another setup "
                f"than {root / 'params.yaml'} (its stages record other parameters or inputs); "
                "give the fold's stages as targets, or leave the fold out of `folds`"
            )
    for path in doomed:
        if (root / path).is_dir():
            shutil.rmtree(root / path)
        else:
            (root / path).unlink()
    return doomed


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--root", type=Path, default=Path("."))
    args = parser.parse_args()
    for deleted in prune(args.root):
        print(f"deleted {deleted} (of another setup than params.yaml)")
