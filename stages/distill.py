"""Stage ``distill@<fold>``: Table IV c, one EWTA backbone trained from scratch on EWTA's
loss plus its coverage of the ensemble's K hypotheses of each training sample."""

import dataclasses

import torch

from amend.beyond.ensemble import Distilled
from amend.data.batches import load_fold
from amend.io import load_arrays
from amend.models.registry import backbone_settings
from amend.pipeline import BackboneOutputs, train_and_test
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "teacher", "model", "metrics", "errors", "plots"
    )
    seed_everything(params.seed)
    if params.backbone.name != "ewta":
        raise ValueError(f"distill: backbone.name must be ewta, got {params.backbone.name}")
    train, val, test = load_fold(args.data)
    teacher = torch.from_numpy(load_arrays(args.teacher)["train"])  # (N, K, T_pred, 2) world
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
        method="distilled",
        logged=params.flat(),
        checkpoints=CHECKPOINTS,
    )
