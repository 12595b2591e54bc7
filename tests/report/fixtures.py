"""Hand-made fold metrics and records shared by the report tests."""

from pathlib import Path

from amend.config.params import load_params
from amend.report.common import Names

NAMES = Names.of(load_params(Path(__file__).parents[2] / "params.yaml").backbones.root)


def block(all_fde: float) -> dict:
    """A method's metrics block: All ADE 0.5, FDE ``all_fde``; Top k % and VaR97 scaled."""
    rows = {"all": 1.0, "top1": 4.0, "top3": 3.0, "top5": 2.0, "var97": 2.5}
    return {row: {"ade": v / 2, "fde": v * all_fde} for row, v in rows.items()}


PER_FOLD = {
    "eth": {"n_test": 100, "ewta": block(1.0)},
    "univ": {"n_test": 300, "ewta": block(2.0)},
}
AMEND_FOLDS = {
    fold: {
        **metrics,
        "amend": block(0.5),
        "amend_router": block(0.5),
        "amend_cluster": block(0.75),
        "routing_accuracy": {
            "router": {"ade": 0.5, "fde": 0.25},
            "cluster": {"ade": 0.25, "fde": 0.5},
        },
    }
    for fold, metrics in PER_FOLD.items()
}
SETUP = {"cluster.basis": "latent", "cluster.n_clusters": 3, "expert.alpha": 0.5}


def record(derivative: str, per_fold: dict, setup: dict | None = None, name: str = "r") -> dict:
    """An experiment record as ``records.load_record`` gives it: each fold's metrics split
    into the stages' files (AMEND's variants and routing accuracy in amend.json)."""
    from amend.report.common import summarise

    folds = {}
    for fold, metrics in per_fold.items():
        files: dict[str, dict] = {}
        for key, value in metrics.items():
            if key != "n_test":
                stem = "amend" if key.startswith("amend") or key == "routing_accuracy" else key
                path = f"experiments/{name}/folds/{fold}/{stem}.json"
                files.setdefault(path, {"n_test": metrics["n_test"]})[key] = value
        folds[fold] = files
    return {
        "path": f"experiments/{name}",
        "summary": summarise(per_fold, derivative, setup),
        "folds": folds,
        "errors": {},
        "val": {},
    }
