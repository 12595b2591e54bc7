"""Stage ``ensemble@<fold>``: Table IV b, the C experts' pooled hypotheses reduced to K on
the test split; the same on the training split is the teacher of ``distill``."""

import mlflow

from amend.beyond.ensemble import ensemble_predict
from amend.data.batches import load_split
from amend.io import save_arrays, save_errors, write_json
from amend.metrics import min_ade_fde, tail_table
from amend.moe.experts import load_experts
from amend.tracking import flat_metrics, stage_run
from stages.common import parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(__doc__, "fold", "data", "experts", "teacher", "metrics", "errors")
    seed_everything(params.seed)
    k, iterations = params.backbone.n_hypotheses, params.beyond.ensemble.iterations
    size = params.train.eval_batch_size
    with stage_run(tracking(), "ensemble", args.fold, params.flat()):
        experts = load_experts(args.experts, params.cluster.n_clusters)
        train, test = (load_split(args.data / f"{split}.npz") for split in ("train", "test"))
        save_arrays(
            args.teacher, {"train": ensemble_predict(experts, train, size, k, iterations).numpy()}
        )
        ade, fde = min_ade_fde(ensemble_predict(experts, test, size, k, iterations), test.future)
        metrics = {"n_test": len(test), "ensemble": tail_table(ade, fde, test.difficulty)}
        save_errors(args.errors, test.difficulty, {"ensemble": (ade, fde)})
        write_json(args.metrics, metrics)
        mlflow.log_metrics(flat_metrics(metrics))
