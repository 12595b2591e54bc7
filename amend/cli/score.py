"""Score a prediction file on a fold's test split, on the pipeline's own Kalman tail.

    python -m amend.cli.score PRED.npz --fold FOLD [--name NAME] [--out FILE.json]
                              [--folds data/folds] [--reference metrics/folds]
                              [--params params.yaml]

PRED.npz holds ``scene`` (str), ``frame`` (int), ``track`` (int), one row per test sample
of ``data/folds/<fold>/test_index.csv`` in any order, and ``pred`` (N, 20, 12, 2) in metres
in the raw files' world frame, the coordinates as the files hold them (``amend.scoring``
takes each file's mean, the split's ``offset_m``, off before scoring). Prints All, Top
1/3/5 %, VaR97 and Top k % / All, and bootstrap 95 % intervals with the paired difference
to our EWTA (``<reference>/<fold>/ewta.npz``). ``--out`` writes the metrics in the schema of
``metrics/folds/<fold>/<method>.json`` and the per-sample errors beside it (``.npz``):
written into ``metrics/folds/<fold>/``, the file is a row of the report's Table I and
intervals. A file that cannot be scored is refused with a message, and nothing is written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

from amend.config.core import FOLDS
from amend.config.params import load_params
from amend.errors import InputError
from amend.io import load_arrays, load_errors, save_errors, write_json
from amend.metrics import min_ade_fde, relative, tail_table
from amend.report.common import ROUTING, Names, render
from amend.report.intervals import REFERENCE, interval_scopes, interval_table
from amend.scoring import align, check, load_predictions, split_keys


def score(path: Path, fold: str, name: str, folds: Path) -> tuple[dict, tuple]:
    """(metrics payload, (difficulty, {name: (minADE, minFDE)})) of a prediction file."""
    if fold not in FOLDS:
        raise InputError(f"--fold {fold}: expected one of {list(FOLDS)}")
    split_path = folds / fold / "test.npz"
    if not split_path.is_file():
        raise InputError(
            f"{split_path}: no test split of fold {fold}; run `dvc repro fold-split@{fold}`"
        )
    split = load_arrays(split_path)
    arrays = load_predictions(path)
    order = align(path, arrays, fold, split_keys(split))
    future, origin = torch.from_numpy(split["fut_m"]), torch.from_numpy(split["origin"])
    offset = torch.from_numpy(split["offset_m"])
    pred = check(path, arrays["pred"][order], future, origin, offset)  # centred, as future
    ade, fde = min_ade_fde(pred, future)
    difficulty = torch.from_numpy(split["difficulty"])
    payload = {"n_test": len(future), name: tail_table(ade, fde, difficulty)}
    return payload, (difficulty, {name: (ade, fde)})


def report(
    payload: dict, errors: tuple, fold: str, name: str, reference: Path, names: Names
) -> str:
    """The printed scores: the tail table, its Top k % / All, and the bootstrap intervals
    with the paired difference to our EWTA where its per-sample errors are there."""
    block = payload[name]
    lines = [
        f"# {name} on {fold}'s test split ({payload['n_test']} samples), minADE20/minFDE20 (m)",
        "",
    ]
    lines += [f"- {row}: {v['ade']:.3f}/{v['fde']:.3f}" for row, v in block.items()]
    lines += [f"- rel_{row}: {v['ade']:.2f}/{v['fde']:.2f}" for row, v in relative(block).items()]
    difficulty, ours = errors
    ewta = reference / fold / f"{REFERENCE}.npz"
    if ewta.is_file():
        ewta_difficulty, ewta_errors = load_errors(ewta)
        if torch.allclose(ewta_difficulty, difficulty):
            ours = {**ours, REFERENCE: ewta_errors[REFERENCE]}
        else:
            lines += ["", f"{ewta}: of other test samples than {fold}'s split; no paired rows"]
    scopes = interval_scopes({fold: (difficulty, ours)}, seed=0)
    for metric in ("fde", "ade"):
        lines += ["", f"## min{metric.upper()}20 (m): estimate [95 % bootstrap interval]", ""]
        lines.append(render(interval_table(scopes, metric, names)))
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("pred", type=Path)
    parser.add_argument("--fold", required=True)
    parser.add_argument("--name", help="the method's name (default: the file's stem)")
    parser.add_argument("--out", type=Path, help="metrics JSON (and .npz beside it) to write")
    parser.add_argument("--folds", type=Path, default=Path("data/folds"))
    parser.add_argument("--reference", type=Path, default=Path("metrics/folds"))
    parser.add_argument("--params", type=Path, default=Path("params.yaml"), help="row names")
    args = parser.parse_args()
    name = args.name or args.pred.stem
    try:
        names = Names.of(load_params(args.params).backbones.root)
        if name in names or name in ("n_test", ROUTING):
            raise InputError(f"--name {name}: one of the pipeline's own; choose another")
        payload, errors = score(args.pred, args.fold, name, args.folds)
    except InputError as error:
        sys.exit(f"error: {error}")
    print(report(payload, errors, args.fold, name, args.reference, names))
    if args.out:
        save_errors(args.out.with_suffix(".npz"), *errors)
        write_json(args.out, payload)


if __name__ == "__main__":
    main()
