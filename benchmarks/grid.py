"""Wall time of a 4-experiment tiny grid on a Dask LocalCluster of 1 and of 2 workers, and
the stages its experiments found done instead of running them.

    python benchmarks/grid.py [--mirror ../shared/data/eth_ucy] [--workers 1 2]

Each run starts from a fresh clone of this repository's HEAD, with its own DVC cache, on
the tiny configuration of the pipeline tests (univ, one epoch per training, C = 2):
``cluster.n_init`` 2 and 3 times seeds 0 and 1, up to ``cluster@univ``. The grid first
fetches and splits the fold once and pretrains once per seed (its shared stages); every
experiment then finds those done instead of running them ("stages reused"). "Stages run"
counts every stage any task ran, the shared ones included.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import tempfile
import time
from pathlib import Path

import yaml

from amend.grid.run import run_grid
from amend.grid.spec import Grid

GRID = Grid(
    name="bench",
    params={"cluster.n_init": [2, 3]},
    folds=["univ"],
    seeds=[0, 1],
    targets=["cluster@{fold}"],
    into=["sweeps/bench-s{seed}"],
    key="cluster.n_init",
)


def tiny_clone(repo: Path, dest: Path) -> Path:
    """A clone of ``repo``'s HEAD on the pipeline tests' tiny configuration, committed."""
    git = ["git", "-c", "user.name=bench", "-c", "user.email=bench@amend.invalid"]
    subprocess.run(["git", "clone", "--quiet", str(repo), str(dest)], check=True)
    params = yaml.safe_load((dest / "params.yaml").read_text())
    params["folds"] = ["univ"]
    params["train"].update(max_steps=1, batch_size=1024)
    params["cluster"].update(n_clusters=2, n_init=1)
    (dest / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    subprocess.run([*git, "commit", "--quiet", "-am", "tiny"], cwd=dest, check=True)
    return dest


def measure(repo: Path, workers: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="grid-bench-") as scratch:
        root = tiny_clone(repo, Path(scratch) / "project")
        grid = GRID.model_copy(update={"local": GRID.local.model_copy(update={"workers": workers})})
        start = time.monotonic()
        results, failures = run_grid(root, grid, "local", "benchmark", None)
        wall = time.monotonic() - start
    if failures:
        raise RuntimeError(f"{len(failures)} tasks failed: {failures[0][1]}")
    experiments = [r for r in results if "-shared-" not in r["name"]]
    return {
        "workers": workers,
        "wall_s": wall,
        "experiments": len(experiments),
        "run": sum(len(r["ran"]) for r in results),
        "reused": sum(len(r["reused"]) for r in experiments),
        "task_s": sum(r["seconds"] for r in results),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mirror", type=Path, default=Path("../shared/data/eth_ucy"))
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    os.environ["AMEND_DATA_MIRROR"] = str(args.mirror.resolve())
    repo = Path(__file__).resolve().parents[1]
    print(f"{os.cpu_count()} CPUs; grid: 4 experiments up to cluster@univ, tiny configuration")
    print("| workers | wall s | experiments | stages run | stages reused | task s (sum) |")
    print("|---:|---:|---:|---:|---:|---:|")
    for workers in args.workers:
        row = measure(repo, workers)
        print(
            f"| {row['workers']} | {row['wall_s']:.0f} | {row['experiments']} | {row['run']} "
            f"| {row['reused']} | {row['task_s']:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
