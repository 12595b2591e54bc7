"""Stage ``pretrain@<fold>``: the Traj++ EWTA backbone, its checkpoint and test metrics."""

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
        method="ewta",
        logged=params.flat(),
        checkpoints=CHECKPOINTS,
    )
