"""Stage ``report``: fold metrics -> summary.json, Tables I–III, Fig. 2, sweeps; to MLflow."""

from pathlib import Path

import matplotlib.pyplot as plt
import mlflow
from matplotlib.figure import Figure

from amend.config import flatten
from amend.figures import expert_radar, save_figure, sweep_figure
from amend.io import atomic_path, load_errors, read_csv, read_json, write_csv, write_json
from amend.report import (
    SWEEP_ROWS,
    SWEPT,
    TIMED_STAGES,
    Legacy,
    fde_matrix,
    flat_metrics,
    interval_scopes,
    interval_tables,
    intervals_markdown,
    legacy_fig2_source,
    legacy_folds,
    legacy_intervals_markdown,
    legacy_table1_markdown,
    legacy_table2_markdown,
    legacy_table3_markdown,
    merge_errors,
    merge_fold,
    protocols_markdown,
    protocols_table,
    seed_table,
    seeds_markdown,
    summarise,
    sweep_groups,
    sweep_table,
    sweeps_markdown,
    table1,
    table1_markdown,
    table2,
    table2_markdown,
    table3,
    table3_markdown,
    timings_markdown,
    training_minutes,
)
from amend.tracking import log_to_parent, stage_run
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


def fold_metrics(folds: Path, fold: str) -> dict:
    """A fold's metrics files under ``folds`` (``metrics/folds`` or an archive's) as one."""
    return merge_fold({str(f): read_json(f) for f in (folds / fold).glob("*.json")})


def placeholder(text: str) -> Figure:
    """A figure that says why there is none."""
    figure = plt.figure(figsize=(5, 1))
    figure.text(0.5, 0.5, text, ha="center")
    return figure


def fig2(matrices: Path, fold: str) -> Figure:
    """Fig. 2 from ``fold``'s expert-cluster matrix under ``matrices``, or a figure saying
    there is none (an experiment whose targets leave out AMEND's evaluation of ``fold``)."""
    path = matrices / f"{fold}.csv"
    if not path.exists():
        return placeholder(f"No AMEND evaluation of {fold} in this run")
    title = f"Per-expert minFDE (m) on each cluster split, {fold} test set"
    return expert_radar(fde_matrix(read_csv(path)), title)


def legacy_fig2(experiments: Path, legacy: Legacy) -> Figure:
    """Fig. 2 of the legacy protocol, from the expert-cluster matrix of the leaking
    experiment that supplies AMEND of ``FIG2_FOLD`` (``legacy_fig2_source``)."""
    found = legacy_fig2_source(legacy, FIG2_FOLD)
    if found is None:
        return placeholder("No leaking experiment with AMEND archived yet")
    fold, name = found
    matrix = fde_matrix(read_csv(experiments / name / "expert_cluster" / f"{fold}.csv"))
    title = f"LEGACY protocol (LEAKING): per-expert minFDE (m),\n{fold} test set, experiment {name}"
    return expert_radar(matrix, title)


def error_files(folder: Path) -> dict[str, tuple]:
    """{path: per-sample errors} of a fold's ``*.npz`` under ``folder``, in path order."""
    return {str(f): load_errors(f) for f in sorted(folder.glob("*.npz"))}


def leaking_error_files(experiments: Path, archived: dict[str, dict]) -> dict[str, dict]:
    """{leaking experiment: {fold: {path: per-sample errors}}} of the archived experiments."""
    return {
        name: {fold: error_files(experiments / name / "folds" / fold) for fold in run["folds"]}
        for name, run in archived.items()
        if run["summary"]["protocol"]["leaking"]
    }


def archived_run(summary_path: Path) -> dict:
    """An archived experiment: its summary, and the validation and per-fold test metrics
    of the folds it ran (not of any other fold's files beside them)."""
    folder, summary = summary_path.parent, read_json(summary_path)
    folds = {fold: fold_metrics(folder / "folds", fold) for fold in summary["n_test"]}
    val_files = (folder / "val" / f"{fold}.json" for fold in summary["n_test"])
    val = {f.stem: read_json(f) for f in val_files if f.exists()}
    return {"summary": summary, "val": val, "folds": folds}


if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "folds", "matrices", "experiments", "plots", "summary", "reports"
    )
    per_fold = {fold: fold_metrics(args.folds, fold) for fold in params.folds}
    errors = {}  # per-sample errors, of the folds that have them
    for fold in params.folds:
        files = error_files(args.folds / fold)
        if files:
            errors[fold] = merge_errors(files)
    setup = {"seed": params.seed, **flatten(params, "cluster", "expert", "route")}
    summary = summarise(per_fold, params.data.derivative, setup)
    archived = {
        path.parent.name: archived_run(path)
        for path in sorted(args.experiments.glob("*/summary.json"))
    }
    runs = {"this run": summary} | {f"experiment {k}": v["summary"] for k, v in archived.items()}
    legacy = legacy_folds(archived)
    sweeps = sweep_table(archived)
    fig2_fold = FIG2_FOLD if FIG2_FOLD in params.folds else params.folds[0]
    context = tracking(params)
    with stage_run(context, "report", None, {}):
        write_json(args.summary, summary)
        first = table1(per_fold, summary)
        curves = learning_curves(args.plots, params.folds)
        intervals = interval_tables(interval_scopes(errors, params.seed))
        legacy_files = leaking_error_files(args.experiments, archived)
        legacy_intervals = legacy_intervals_markdown(legacy, legacy_files, params.seed)
        write_csv(args.reports / "table1.csv", first)
        pages = {
            "table1.md": table1_markdown(first, summary),
            "table1_legacy.md": legacy_table1_markdown(legacy),
            "protocols.md": protocols_markdown(protocols_table(summary, legacy)),
            "table2.md": table2_markdown(table2(runs), summary),
            "table3.md": table3_markdown(table3(per_fold, summary), summary),
            "table2_legacy.md": legacy_table2_markdown(legacy, archived),
            "table3_legacy.md": legacy_table3_markdown(legacy),
            "sweeps.md": sweeps_markdown(sweeps),
            "seeds.md": seeds_markdown(seed_table(runs)),
            "intervals.md": intervals_markdown(intervals, summary),
            "intervals_legacy.md": legacy_intervals,
            "timings.md": timings_markdown(training_minutes(curves)),
        }
        for name, text in pages.items():
            with atomic_path(args.reports / name) as tmp:
                tmp.write_text(text)
        save_figure(fig2(args.matrices, fig2_fold), args.reports / "fig2_radar.png")
        save_figure(legacy_fig2(args.experiments, legacy), args.reports / "fig2_radar_legacy.png")
        panels = {key: sweep_groups(sweeps, key) for key in SWEPT}
        columns = tuple(f"{row}_fde" for row in SWEEP_ROWS)
        save_figure(sweep_figure(panels, columns), args.reports / "sweeps.png")
        metrics = flat_metrics({k: summary[k] for k in ("mean", "weighted")})
        mlflow.log_metrics(metrics)
        figures = ("fig2_radar.png", "fig2_radar_legacy.png", "sweeps.png")
        for name in (*pages, "table1.csv", *figures):
            mlflow.log_artifact(str(args.reports / name), "reports")
    log_to_parent(context, flatten(params), metrics)
