"""Stage ``fend@<fold>``: FEND (DESIGN §7, steps 2–3) on the fold's pattern classes,
trained by the shared loop on its own schedule and tested as the other rows."""

import dataclasses
from functools import partial

import torch

from amend.config.backbone import BackboneConfig
from amend.config.train import train_with
from amend.data.batches import load_fold
from amend.errors import InputError
from amend.io import load_arrays
from amend.models.fend import n_schedule
from amend.models.registry import build_backbone
from amend.pipeline import BackboneOutputs, train_and_test
from stages.common import parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "data", "classes", "model", "metrics", "errors", "plots"
    )
    seed_everything(params.seed)
    shared = params.backbone
    backbone = BackboneConfig(name="fend", n_hypotheses=shared.n_hypotheses, dropout=shared.dropout)
    model = build_backbone(backbone, params.backbones["fend"])
    train, val, test = load_fold(args.data)
    labels = torch.from_numpy(load_arrays(args.classes)["train_labels"]).long()
    if len(labels) != len(train):
        raise InputError(f"{args.classes}: {len(labels)} labels for {len(train)} training samples")
    train = dataclasses.replace(train, label=labels)  # (N, granularities)
    train_cfg = train_with(params.train, params.fend.train)
    steps = params.fend.epochs * (len(train) // train_cfg.batch_size)
    train_cfg = train_cfg.model_copy(update={"max_steps": steps})  # fend.epochs whole epochs
    train_and_test(
        model,
        train_cfg,
        (train, val, test),
        BackboneOutputs(args.model, args.metrics, args.errors, args.plots),
        seed=params.seed,
        augment_deg=params.data.augment_rotation_deg,
        context=tracking(),
        stage="fend",
        fold=args.fold,
        method="fend",
        logged=params.flat(),
        n_schedule=partial(n_schedule, n_hypotheses=backbone.n_hypotheses),
        epoch_start=lambda epoch: model.start_epoch(epoch, train, train_cfg.eval_batch_size),
    )
