"""Stage ``pretrain@<fold>``: AMEND's backbone (``backbone.name``, the Traj++ EWTA by
default), its checkpoint and its test metrics under its own name."""

from amend.data.batches import load_fold
from amend.models.registry import build_backbone
from amend.pipeline import BackboneOutputs, train_and_test
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(__doc__, "fold", "data", "model", "metrics", "errors", "plots")
    seed_everything(params.seed)
    model = build_backbone(params.backbone, params.backbones[params.backbone.name])
    train_and_test(
        model,
        params.train,
        load_fold(args.data),
        BackboneOutputs(args.model, args.metrics, args.errors, args.plots),
        seed=params.seed,
        augment_deg=params.data.augment_rotation_deg,
        context=tracking(),
        stage="pretrain",
        fold=args.fold,
        method=params.backbone.name,
        logged=params.flat(),
        checkpoints=CHECKPOINTS,
    )
