"""Stage ``report``: fold metrics -> summary.json, Table I; summary to the MLflow parent."""

import mlflow

from amend.config import flatten
from amend.io import atomic_path, read_json, write_csv, write_json
from amend.report import flat_metrics, summarise, table1, table1_markdown
from amend.tracking import log_to_parent, stage_run
from stages.common import parse_args, tracking

if __name__ == "__main__":
    args, params = parse_args(__doc__, "folds", "summary", "reports")
    per_fold = {fold: read_json(args.folds / f"{fold}.json") for fold in params.folds}
    summary = summarise(per_fold, params.data.derivative)
    table = table1(per_fold, summary)
    context = tracking(params)
    with stage_run(context, "report", None, {}):
        write_json(args.summary, summary)
        write_csv(args.reports / "table1.csv", table)
        with atomic_path(args.reports / "table1.md") as tmp:
            tmp.write_text(table1_markdown(table, summary))
        metrics = flat_metrics({k: summary[k] for k in ("mean", "weighted")})
        mlflow.log_metrics(metrics)
        mlflow.log_artifacts(str(args.reports), "reports")
    log_to_parent(context, flatten(params), metrics)
