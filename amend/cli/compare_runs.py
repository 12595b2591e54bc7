"""Compare a git revision's fold metrics with the workspace's, against the seed spread.

    python -m amend.cli.compare_runs REV --folds univ hotel [--methods ewta amend]
                                     [--out FILE.md]

For each fold and each method in both REV's and the workspace's
``metrics/folds/<fold>/*.json``: minFDE20 of Top 1/3/5 % and All before and after, the
change, and the spread over seeds (standard deviation, ddof 1) of the fold's seed group in
``experiments/index.yaml``; a method without seed runs of its own (a Table I baseline,
the same in every seed record) is set against EWTA's. A change larger than the spread is marked ◀.
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd

from amend.io import atomic_path, read_json
from amend.records import load_index, load_record
from amend.report.common import merge_fold, methods, render

ROWS = ("top1", "top3", "top5", "all")
FOLDS_DIR = Path("metrics/folds")


def at_revision(rev: str, fold: str) -> dict:
    """The fold's merged metrics files as git holds them at ``rev``."""
    listed = subprocess.run(
        ["git", "ls-tree", "--name-only", rev, f"{FOLDS_DIR / fold}/"],
        capture_output=True, text=True, check=True,
    ).stdout.split()  # fmt: skip
    files = {
        path: json.loads(subprocess.check_output(["git", "show", f"{rev}:{path}"], text=True))
        for path in listed
        if path.endswith(".json")
    }
    return merge_fold(files)


def seed_spread(experiments: Path, fold: str) -> dict[str, dict[str, float]]:
    """{method: {row: std of minFDE over the fold's seed records}}, of the methods the
    seed runs trained (a record's copy of a baseline is the same under every seed)."""
    names = load_index(experiments).seeds.get(fold, [])
    summaries = [load_record(experiments / name)["summary"]["mean"] for name in names]
    shared = set.intersection(*(set(s) for s in summaries)) if len(summaries) > 1 else set()
    spread = {
        m: {row: float(np.std([s[m][row]["fde"] for s in summaries], ddof=1)) for row in ROWS}
        for m in shared - {"routing_accuracy"}
    }
    return {m: rows for m, rows in spread.items() if any(rows.values())}


def compare(
    rev: str, folds: list[str], experiments: Path, only: list[str] | None = None
) -> list[dict]:
    """The rows of every method in both (of ``only``'s, if given), per fold."""
    records = []
    for fold in folds:
        before = at_revision(rev, fold)
        files = sorted((FOLDS_DIR / fold).glob("*.json"))
        after = merge_fold({str(f): read_json(f) for f in files})
        spread = seed_spread(experiments, fold)
        for method in (m for m in methods(after) if m in methods(before)):
            if method == "routing_accuracy" or (only and method not in only):
                continue
            std = spread.get(method, spread.get("ewta", {}))
            for row in ROWS:
                old, new = before[method][row]["fde"], after[method][row]["fde"]
                s = std.get(row, float("nan"))
                records.append({
                    "fold": fold, "method": method, "row": row, "before": f"{old:.3f}",
                    "after": f"{new:.3f}", "change": f"{new - old:+.3f}",
                    "seed std": f"{s:.3f}" + ("" if method in spread else " (EWTA's)"),
                    "": "◀" if abs(new - old) > s else "",
                })  # fmt: skip
    return records


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("rev")
    parser.add_argument("--folds", nargs="+", required=True)
    parser.add_argument("--experiments", type=Path, default=Path("experiments"))
    parser.add_argument("--methods", nargs="+", help="only these methods (the stages re-made)")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    table = render(
        pd.DataFrame.from_records(compare(args.rev, args.folds, args.experiments, args.methods))
    )
    folds = " ".join(args.folds)
    text = (
        f"<!-- python -m amend.cli.compare_runs {args.rev} --folds {folds}"
        + (f" --methods {' '.join(args.methods)}" if args.methods else "")
        + " -->\n\n"
        f"# Fold metrics at {args.rev} against the workspace's: minFDE20 (m)\n\n"
        "Each change beside the spread over the fold's seed records (std, ddof 1); ◀ marks a "
        "change larger than the spread.\n\n" + table
    )
    print(text)
    if args.out:
        with atomic_path(args.out) as tmp:
            tmp.write_text(text)


if __name__ == "__main__":
    main()
