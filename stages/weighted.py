"""Stage ``weighted@<fold>``: Table IV a, EWTA with loss weights of the form
``beyond.weighted.form``, its grid's value chosen on validation, the chosen model tested.
A grid's 0 is plain EWTA of the run's seed: the pretrained backbone, not trained again."""

import mlflow
import pandas as pd

from amend.beyond.select import best, tail_score
from amend.beyond.weighting import train_weighted
from amend.data.batches import load_fold
from amend.errors import InputError
from amend.io import save_checkpoint, save_errors, write_csv, write_json
from amend.metrics import tail_table
from amend.models.registry import backbone_config, load_backbone
from amend.tracking import epoch_logger, flat_metrics, stage_run
from amend.train import evaluate
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "pretrained", "model", "metrics", "errors", "choice", "plots"
    )
    seed_everything(params.seed)
    if params.backbone.name != "ewta":
        raise InputError(f"weighted: backbone.name must be ewta, got {params.backbone.name}")
    train, val, test = load_fold(args.data)
    context, size, logged = tracking(), params.train.eval_batch_size, params.flat()
    models, scores = {}, {}
    form = params.beyond.weighted.form
    name = {"percentile": "beta", "top": "top_percent", "focal": "gamma"}[form]
    for value in params.beyond.weighted.grid():
        part = f"{name}{value}"
        with stage_run(context, "weighted", args.fold, logged | {name: value}, part):
            if value == 0:  # all weights 1: pretrain's training (top's grid has no 0)
                model = load_backbone(args.pretrained)
            else:
                curve: list[dict[str, float]] = []
                model, result = train_weighted(
                    train,
                    val,
                    params,
                    value,
                    on_epoch=epoch_logger(curve),
                    checkpoints=CHECKPOINTS / f"weighted-{part}",  # focal's γ: not fingerprinted
                )
                write_csv(args.plots / f"{part}.csv", pd.DataFrame(curve))
                mlflow.log_metrics({"best_epoch": result.best_epoch})
            models[value] = model
            scores[value] = tail_score(*evaluate(model, val, size), val.difficulty)
            mlflow.log_metrics({"val_top5_score": scores[value]})
    chosen = best(scores)
    with stage_run(context, "weighted", args.fold, logged | {f"chosen_{name}": chosen}):
        model = models[chosen]
        save_checkpoint(
            args.model, model.state_dict(), backbone_config(model.config, model.settings)
        )
        ade, fde = evaluate(model, test, size)  # the test split, once, by the chosen model
        metrics = {"n_test": len(test), "weighted": tail_table(ade, fde, test.difficulty)}
        save_errors(args.errors, test.difficulty, {"weighted": (ade, fde)})
        write_json(args.metrics, metrics)
        scored = {str(value): score for value, score in scores.items()}
        write_json(args.choice, {"form": form, "chosen": chosen, "val_top5_score": scored})
        mlflow.log_metrics({f"chosen_{name}": chosen, **flat_metrics(metrics)})
