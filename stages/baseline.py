"""Stage ``baseline@{fold, method}``: a Table I baseline (DESIGN §7), trained and tested
as the backbone is, its metrics under the method's name."""

from amend.config import BASELINE_BACKBONES, BackboneConfig, train_with
from amend.data.batches import load_fold
from amend.models.registry import build_backbone
from amend.pipeline import BackboneOutputs, train_and_test
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(
        __doc__, "fold", "method", "data", "model", "metrics", "errors", "plots"
    )
    seed_everything(params.seed)
    name = BASELINE_BACKBONES[args.method]
    backbone = BackboneConfig(**{**params.backbone.model_dump(), "name": name})
    model = build_backbone(backbone)
    train_cfg = train_with(params.train, params.baselines.train[args.method])
    splits = load_fold(args.data)
    train_and_test(
        model,
        backbone,
        train_cfg,
        splits,
        BackboneOutputs(args.model, args.metrics, args.errors, args.plots),
        params,
        context=tracking(params),
        stage="baseline",
        fold=args.fold,
        method=args.method,
        part=args.method,
        checkpoints=CHECKPOINTS,
    )
