"""Run a grid of DVC experiments on a Dask cluster, each back as a record.

    python -m amend.grid GRID.yaml [--cluster local|slurm] [--workers N]
        [--partition P] [--cores N] [--memory M] [--walltime HH:MM:SS] [--sbatch LINE ...]

The grid file is described in ``amend/grid/spec.py``; the flags override its ``local``
and ``slurm`` sections. MLFLOW_TRACKING_URI names the tracking server every stage logs
to; without it, ``mlflow server`` runs on the project's mlflow.db for the grid's time,
asking for a password made for the grid (docs/experiments.md: what others can reach).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

from amend.errors import InputError
from amend.grid.run import STOPS, run_grid
from amend.grid.spec import load_grid


def _flags(args: argparse.Namespace) -> dict:
    """The grid file's ``local`` / ``slurm`` values that the flags set."""
    local = {"workers": args.workers} if args.workers else {}
    slurm = {
        key: getattr(args, key)
        for key in ("partition", "cores", "memory", "walltime")
        if getattr(args, key) is not None
    }
    slurm |= {"jobs": args.workers} if args.workers else {}
    slurm |= {"extra": args.sbatch} if args.sbatch else {}
    return {"local": local, "slurm": slurm}


def _interrupt(signum: int, frame: object) -> None:
    """The first stop signal stops the grid in order (``run_grid``); a second one, while it
    does, ends it at once. A signal ignored at the start (SIGINT in the background) stays so."""
    for stop in STOPS:
        if signal.getsignal(stop) is _interrupt:
            signal.signal(stop, signal.SIG_DFL)
    raise KeyboardInterrupt


def main() -> None:
    for stop in STOPS:
        if signal.getsignal(stop) is not signal.SIG_IGN:
            signal.signal(stop, _interrupt)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("grid", type=Path)
    parser.add_argument("--cluster", choices=["local", "slurm"], default="local")
    parser.add_argument("--workers", type=int, help="local workers or SLURM jobs")
    parser.add_argument("--partition")
    parser.add_argument("--cores", type=int)
    parser.add_argument("--memory")
    parser.add_argument("--walltime")
    parser.add_argument("--sbatch", action="append", metavar="LINE", help="an #SBATCH line")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="these experiments (patterns)")
    parser.add_argument("--root", type=Path, default=Path("."))
    args = parser.parse_args()
    try:
        grid = load_grid(args.grid)
        flags = _flags(args)
        grid = grid.model_copy(
            update={
                section: getattr(grid, section).model_copy(update=values)
                for section, values in flags.items()
            }
        )
        results, failures = run_grid(
            args.root.resolve(),
            grid,
            args.cluster,
            str(args.grid),
            os.environ.get("MLFLOW_TRACKING_URI"),
            args.only,
        )
    except InputError as error:
        sys.exit(f"error: {error}")
    except KeyboardInterrupt:
        sys.exit("interrupted: the cluster is stopped; finished experiments are recorded")
    for task, error in failures:
        print(f"FAILED {task.name}: {error}", file=sys.stderr)
    print(f"{len(results)} tasks done, {len(failures)} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
