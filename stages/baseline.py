"""Stage ``baseline@<fold>-<method>``: a Table I backbone (``baselines.methods``, by
backbone name) trained on the fold with its own schedule, and its test metrics."""

from amend.config.backbone import BackboneConfig
from amend.config.train import train_with
from amend.data.batches import load_fold
from amend.models.registry import build_backbone
from amend.pipeline import BackboneOutputs, train_and_test
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "method", "data", "model", "metrics", "errors", "plots"
    )
    seed_everything(params.seed)
    shared = params.backbone
    backbone = BackboneConfig(
        name=args.method, n_hypotheses=shared.n_hypotheses, dropout=shared.dropout
    )
    model = build_backbone(backbone, params.backbones[args.method])
    train_and_test(
        model,
        train_with(params.train, params.baselines.train[args.method]),
        load_fold(args.data),
        BackboneOutputs(args.model, args.metrics, args.errors, args.plots),
        seed=params.seed,
        augment_deg=params.data.augment_rotation_deg,
        context=tracking(),
        stage="baseline",
        fold=args.fold,
        method=args.method,
        part=args.method,
        logged=params.flat(),
        checkpoints=CHECKPOINTS,
    )
