"""Export a finished DVC experiment as a record ``experiments/<name>/`` the report reads.

The experiment (``dvc exp run --temp -n NAME`` or the queue) is read from its git commit
in a temporary worktree, never from the workspace. Its outputs are checked out there from
the project's DVC cache, and ``dvc status`` says which stages are of another setup (a run
of some targets keeps the baseline's lock entries of every other stage): their outputs are
left out. The record holds, of the folds in the experiment's ``folds``, the per-fold
metrics and per-sample errors, validation metrics, expert-by-cluster matrices and learning
curves, its ``summary.json`` and ``record.yaml`` (name, DVC revision, baseline commit, the
params that differ from the baseline's, targets, start and end). It is written under a
temporary name, then renamed; a record of the same name is replaced.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

from amend import kernels
from amend.config.params import flatten, load_params
from amend.io import read_json, write_json
from amend.records import METADATA, RecordError
from amend.report.common import merge_fold, setup_of, summarise
from amend.report.timings import TIMED_STAGES

EXPERIMENTS = Path("experiments")  # the records, under the project root


def _dvc(*args: str) -> list[str]:
    """A dvc command of this interpreter's environment."""
    return [sys.executable, "-m", "dvc", *args]


def _run(args: list[str], cwd: Path) -> str:
    result = subprocess.run(args, cwd=cwd, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed in {cwd}:\n{result.stderr}")
    return result.stdout


def experiment_ref(root: Path, name: str) -> tuple[str, str]:
    """(revision, baseline commit) of the DVC experiment ``name``: its git ref is
    ``refs/exps/<baseline[:2]>/<baseline[2:]>/<name>``; the newest baseline wins."""
    refs = _run(["git", "for-each-ref", "--sort=-committerdate",
                 "--format=%(objectname) %(refname)", "refs/exps/"], root).split("\n")  # fmt: skip
    for line in filter(None, refs):
        rev, ref = line.split()
        parts = ref.split("/")
        if len(parts) == 5 and parts[4] == name:
            return rev, parts[2] + parts[3]
    raise RecordError(f"no DVC experiment named {name!r} in {root} (see `dvc exp list`)")


def stale_outputs(worktree: Path) -> set[str]:
    """The output paths of the stages that ``dvc status`` reports changed in ``worktree``."""
    status = json.loads(_run(_dvc("status", "--json"), worktree) or "{}")
    lock = yaml.safe_load((worktree / "dvc.lock").read_text())["stages"]
    return {out["path"] for stage in status if stage in lock for out in lock[stage].get("outs", [])}


def record_files(worktree: Path, folds: list[str]) -> list[Path]:
    """The files of ``folds`` the report reads, relative to ``worktree``."""
    patterns = [f"metrics/folds/{fold}/*" for fold in folds]
    patterns += [f"metrics/val/{fold}.json" for fold in folds]
    patterns += [f"metrics/expert_cluster/{fold}.csv" for fold in folds]
    patterns += [f"metrics/beyond/{fold}/*" for fold in folds]
    patterns += [
        "plots/" + pattern.format(fold=fold, method="*")
        for fold in folds
        for pattern in TIMED_STAGES.values()
    ]
    found = {path for pattern in patterns for path in worktree.glob(pattern) if path.is_file()}
    return sorted(path.relative_to(worktree) for path in found)


def destination(path: Path) -> Path:
    """Where a workspace file goes in the record: without its metrics/ prefix."""
    return path.relative_to("metrics") if path.parts[0] == "metrics" else path


def changed_params(baseline: dict, experiment: dict) -> dict:
    """The flat params of ``experiment`` whose value differs from ``baseline``'s."""
    old, new = _flat(baseline), _flat(experiment)
    return {key: value for key, value in new.items() if old.get(key) != value}


def _flat(params: dict, prefix: str = "") -> dict:
    flat = {}
    for key, value in params.items():
        if isinstance(value, dict):
            flat.update(_flat(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def export(root: Path, name: str, targets: list[str], started: str | None) -> Path:
    """Write the record of experiment ``name`` into ``root/experiments/``; returns it.
    Interrupted, it leaves no part of a record behind."""
    rev, baseline = experiment_ref(root, name)
    folder = root / EXPERIMENTS / f".{name}.tmp"
    shutil.rmtree(folder, ignore_errors=True)
    try:
        with tempfile.TemporaryDirectory(prefix=f"record-{name}-") as scratch:
            worktree = Path(scratch) / "worktree"
            _run(["git", "worktree", "add", "--detach", str(worktree), rev], root)
            try:
                params = _fill(folder, root, worktree, baseline)
            finally:
                _run(["git", "worktree", "remove", "--force", str(worktree)], root)
        meta = {
            "name": name,
            "dvc_exp_rev": rev,
            "baseline_commit": baseline,
            "params": params,
            "targets": targets,
            "started": started,
            "ended": _run(["git", "log", "-1", "--format=%cI", rev], root).strip(),
            "machine": kernels.machine(),  # where it ran: the CPU, torch's kernels, torch
        }
        (folder / METADATA).write_text(yaml.safe_dump(meta, sort_keys=False))
        final = root / EXPERIMENTS / name
        if final.exists():
            shutil.rmtree(final)
        folder.rename(final)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return final


def _fill(folder: Path, root: Path, worktree: Path, baseline: str) -> dict:
    """The record's files and summary from the experiment checked out in ``worktree``;
    returns its params that differ from ``baseline``'s."""
    cache = (root / ".dvc" / "cache").resolve()
    _run(_dvc("cache", "dir", "--local", str(cache)), worktree)
    _run(_dvc("config", "--local", "cache.type", "symlink"), worktree)  # no copies
    subprocess.run(_dvc("checkout"), cwd=worktree, capture_output=True)  # best effort
    for link in [p for p in worktree.rglob("*") if p.is_symlink() and not p.exists()]:
        link.unlink()  # an output the cache lacks: missing, as `dvc status` expects
    stale = stale_outputs(worktree)
    params = load_params(worktree / "params.yaml")
    files = [
        p for p in record_files(worktree, params.folds)
        if not any(str(p) == s or str(p).startswith(s.rstrip("/") + "/") for s in stale)
    ]  # fmt: skip
    for path in files:
        (folder / destination(path)).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(worktree / path, folder / destination(path))
    _write_summary(folder, params)
    baseline_params = yaml.safe_load(_run(["git", "show", f"{baseline}:params.yaml"], root))
    return changed_params(baseline_params, params.model_dump())


def _write_summary(folder: Path, params) -> None:
    """The record's summary.json, as the report stage writes it for a workspace."""
    per_fold = {}
    for fold in params.folds:
        files = sorted((folder / "folds" / fold).glob("*.json"))
        if not files:
            raise RecordError(f"experiment has no metrics of fold {fold} (its stages not run?)")
        per_fold[fold] = merge_fold({str(f): read_json(f) for f in files})
    setup = setup_of(flatten(params))
    write_json(folder / "summary.json", summarise(per_fold, params.data.derivative, setup))
