"""Stage ``distill@<fold>-<student>``: Table IV c, one EWTA backbone trained from scratch on
EWTA's loss plus its coverage of a teacher's K hypotheses of each training sample: the
experts' ensemble (student ``ensemble``), the seed ensemble (``seed_ensemble``), or the
experts' ensemble teaching a student under the loss weights that ``weighted`` chose on
validation (``weighted``)."""

import dataclasses

import torch

from amend.beyond.ensemble import Distilled
from amend.beyond.select import tail_score
from amend.beyond.weighting import loss_weights
from amend.data.batches import load_fold
from amend.errors import InputError
from amend.io import load_arrays, read_json, write_json
from amend.models.registry import backbone_settings
from amend.pipeline import BackboneOutputs, train_and_test
from amend.train import evaluate
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "method", "data", "ensemble", "seeds", "choice", "model", "metrics",
        "errors", "score", "plots",
    )  # fmt: skip
    seed_everything(params.seed)
    if params.backbone.name != "ewta":
        raise InputError(f"distill: backbone.name must be ewta, got {params.backbone.name}")
    train, val, test = load_fold(args.data)
    source = args.seeds if args.method == "seed_ensemble" else args.ensemble
    teacher = torch.from_numpy(load_arrays(source)["train"])  # (N, K, T_pred, 2) world
    weights = None
    if args.method == "weighted":  # the weights of the form and value chosen on validation
        choice, cfg = read_json(args.choice), params.beyond.weighted
        if choice["form"] == "focal":
            raise InputError(f"{args.choice}: a focal choice has no loss weights to distil with")
        form = cfg.model_copy(update={"form": choice["form"]})
        weights = loss_weights(train.difficulty, form, choice["chosen"])
    train = dataclasses.replace(train, label=teacher)
    settings = backbone_settings("ewta", params.backbones["ewta"])
    model = Distilled(params.backbone, settings, params.beyond.distill.weight)
    train_and_test(
        model,
        params.train,
        (train, val, test),
        BackboneOutputs(args.model, args.metrics, args.errors, args.plots),
        seed=params.seed,
        augment_deg=params.data.augment_rotation_deg,
        context=tracking(),
        stage="distill",
        fold=args.fold,
        method=f"distilled_{args.method}",
        part=args.method,
        logged=params.flat(),
        checkpoints=CHECKPOINTS / f"distill-weight{params.beyond.distill.weight}",  # not in it
        weights=weights,
    )
    score = tail_score(*evaluate(model, val, params.train.eval_batch_size), val.difficulty)
    write_json(args.score, {"val_top5_score": score})  # the chosen epoch's, beside weighted's
