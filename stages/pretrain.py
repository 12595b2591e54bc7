"""Stage ``pretrain@<fold>``: the Traj++ EWTA backbone, its checkpoint and test metrics."""

from amend.data.batches import load_fold
from amend.models.registry import build_backbone
from amend.pipeline import BackboneOutputs, train_and_test
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(__doc__, "fold", "data", "model", "metrics", "errors", "plots")
    seed_everything(params.seed)
    model = build_backbone(params.backbone)
    splits = load_fold(args.data)
    train_and_test(
        model,
        params.backbone,
        params.train,
        splits,
        BackboneOutputs(args.model, args.metrics, args.errors, args.plots),
        params,
        context=tracking(params),
        stage="pretrain",
        fold=args.fold,
        method="ewta",
        checkpoints=CHECKPOINTS,
    )
