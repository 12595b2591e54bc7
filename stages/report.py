"""Stage ``report``: this run's fold metrics and the experiment records -> summary.json and
every page and figure of ``reports/`` (``amend.report.pages``); to MLflow."""

from pathlib import Path

import mlflow
import pandas as pd

from amend.figures import save_figure
from amend.io import atomic_path, load_errors, read_csv, read_json, write_csv, write_json
from amend.records import load_index, load_record
from amend.report.common import Names, merge_fold, setup_of, summarise
from amend.report.long import long_table, paper_table
from amend.report.pages import Inputs, build
from amend.report.run import Run, legacy_run, merge_errors
from amend.report.timings import TIMED_STAGES
from amend.tracking import flat_metrics, log_to_parent, stage_run
from stages.common import parse_args, tracking

FIG2_FOLD = "hotel"  # the paper's Fig. 2 shows the hotel test set


def learning_curves(plots: Path, folds: list[str]) -> dict[tuple[str, str], list]:
    """{(stage, fold): learning curves} of ``TIMED_STAGES`` found under ``plots``."""
    curves = {}
    for fold in folds:
        for stage, pattern in TIMED_STAGES.items():
            if "{method}" in stage:
                found = sorted(plots.glob(pattern.format(fold=fold, method="*")))
                for path in found:
                    curves[(stage.format(method=path.stem), fold)] = [read_csv(path)]
            else:
                found = sorted(plots.glob(pattern.format(fold=fold)))
                curves[(stage, fold)] = [read_csv(path) for path in found]
    return curves


def this_run(args, params) -> Run:
    """This workspace's run: its folds' metrics, summary, per-sample errors and Fig. 2."""
    per_fold, errors = {}, {}
    for fold in params.folds:
        files = sorted((args.folds / fold).glob("*.json"))
        per_fold[fold] = merge_fold({str(f): read_json(f) for f in files})
        if npz := sorted((args.folds / fold).glob("*.npz")):
            errors[fold] = merge_errors({str(f): load_errors(f) for f in npz})
    summary = summarise(per_fold, params.data.derivative, setup_of(params.flat()))
    fold = FIG2_FOLD if FIG2_FOLD in params.folds else params.folds[0]
    return Run(per_fold, summary, errors, matrix=(fold, args.matrices / f"{fold}.csv"))


if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "folds", "matrices", "experiments", "plots", "costs", "summary", "reports"
    )
    index = load_index(args.experiments)
    records = {name: load_record(args.experiments / name) for name in sorted(index.names())}
    this = this_run(args, params)
    legacy = legacy_run(records, index.legacy, FIG2_FOLD)
    curves = learning_curves(args.plots, params.folds)
    costs, names = read_json(args.costs), Names.of(params.backbones)
    inputs = Inputs(this, legacy, records, index, curves, params.seed, costs, names)
    context = tracking()
    with stage_run(context, "report", None, {}):
        pages, figures = build(inputs)
        write_json(args.summary, this.summary)
        runs = [long_table(run.per_fold, run.summary) for run in (this, legacy) if run.summary]
        write_csv(args.reports / "table1.csv", pd.concat([*runs, paper_table()]))
        for name, text in pages.items():
            with atomic_path(args.reports / name) as tmp:
                tmp.write_text(text)
        for name, figure in figures.items():
            save_figure(figure, args.reports / name)
        metrics = flat_metrics({k: this.summary[k] for k in ("mean", "weighted")})
        mlflow.log_metrics(metrics)
        for name in (*pages, "table1.csv", *figures):
            mlflow.log_artifact(str(args.reports / name), "reports")
    log_to_parent(context, params.flat(), metrics)
