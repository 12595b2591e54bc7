"""Stage ``seed-ensemble@<fold>``: the backbone of ``beyond.seed_ensemble.members`` seeds
(the pretrained one, then seeds seed + 1, ...), their pooled hypotheses reduced to K:
Table IV's seed-ensemble row on the test split (AMEND's oracle without routing), and on
the training split a teacher of ``distill``."""

import mlflow
import pandas as pd
import torch

from amend.beyond.ensemble import ensemble_predict
from amend.beyond.weighting import fit_backbone
from amend.data.batches import load_fold
from amend.errors import InputError
from amend.io import save_arrays, save_checkpoint, save_errors, write_csv, write_json
from amend.metrics import min_ade_fde, tail_table
from amend.models.registry import backbone_config, build_backbone, load_backbone
from amend.tracking import epoch_logger, flat_metrics, stage_run
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "pretrained", "models", "teacher", "metrics", "errors", "plots"
    )
    seed_everything(params.seed)
    if params.backbone.name != "ewta":
        raise InputError(f"seed-ensemble: backbone.name must be ewta, got {params.backbone.name}")
    train, val, test = load_fold(args.data)
    context, size, logged = tracking(), params.train.eval_batch_size, params.flat()
    members = [load_backbone(args.pretrained)]  # seed `seed`, as pretrain trained it
    for seed in range(params.seed + 1, params.seed + params.beyond.seed_ensemble.members):
        with stage_run(context, "seed-ensemble", args.fold, logged, f"seed{seed}"):
            torch.manual_seed(seed)
            model = build_backbone(params.backbone, params.backbones[params.backbone.name])
            curve: list[dict[str, float]] = []
            result = fit_backbone(
                model, train, val, params, seed,
                on_epoch=epoch_logger(curve), checkpoints=CHECKPOINTS,
            )  # fmt: skip
            config = backbone_config(model.config, model.settings)
            save_checkpoint(args.models / f"seed{seed}.pt", model.state_dict(), config)
            write_csv(args.plots / f"seed{seed}.csv", pd.DataFrame(curve))
            mlflow.log_metrics({"best_epoch": result.best_epoch})
            members.append(model)
    k, iterations = params.backbone.n_hypotheses, params.beyond.ensemble.iterations
    with stage_run(context, "seed-ensemble", args.fold, logged):
        teacher = ensemble_predict(members, train, size, k, iterations)
        save_arrays(args.teacher, {"train": teacher.numpy()})
        ade, fde = min_ade_fde(ensemble_predict(members, test, size, k, iterations), test.future)
        metrics = {"n_test": len(test), "seed_ensemble": tail_table(ade, fde, test.difficulty)}
        save_errors(args.errors, test.difficulty, {"seed_ensemble": (ade, fde)})
        write_json(args.metrics, metrics)
        mlflow.log_metrics(flat_metrics(metrics))
