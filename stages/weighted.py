"""Stage ``weighted@<fold>``: Table IV a, EWTA with difficulty-aware loss weights, β
chosen on validation, the chosen model tested."""

import mlflow
import pandas as pd

from amend.beyond.select import best, tail_score
from amend.beyond.weighting import train_weighted
from amend.data.batches import load_fold
from amend.io import save_checkpoint, save_errors, write_csv, write_json
from amend.metrics import tail_table
from amend.models.registry import backbone_config
from amend.tracking import epoch_logger, flat_metrics, stage_run
from amend.train import evaluate
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "model", "metrics", "errors", "choice", "plots"
    )
    seed_everything(params.seed)
    train, val, test = load_fold(args.data)
    context, size, logged = tracking(), params.train.eval_batch_size, params.flat()
    models, scores = {}, {}
    for beta in params.beyond.weighted.betas:
        with stage_run(context, "weighted", args.fold, logged | {"beta": beta}, f"beta{beta}"):
            curve: list[dict[str, float]] = []
            model, result = train_weighted(
                train, val, params, beta, on_epoch=epoch_logger(curve), checkpoints=CHECKPOINTS
            )
            write_csv(args.plots / f"beta{beta}.csv", pd.DataFrame(curve))
            models[beta], scores[beta] = (
                model,
                tail_score(*evaluate(model, val, size), val.difficulty),
            )
            mlflow.log_metrics({"best_epoch": result.best_epoch, "val_top5_score": scores[beta]})
    chosen = best(scores)
    with stage_run(context, "weighted", args.fold, logged | {"chosen_beta": chosen}):
        model = models[chosen]
        save_checkpoint(
            args.model, model.state_dict(), backbone_config(model.config, model.settings)
        )
        ade, fde = evaluate(model, test, size)  # the test split, once, by the chosen model
        metrics = {"n_test": len(test), "weighted": tail_table(ade, fde, test.difficulty)}
        save_errors(args.errors, test.difficulty, {"weighted": (ade, fde)})
        write_json(args.metrics, metrics)
        choice = {"chosen_beta": chosen, "val_top5_score": {str(b): s for b, s in scores.items()}}
        write_json(args.choice, choice)
        mlflow.log_metrics({"chosen_beta": chosen, **flat_metrics(metrics)})
