"""What every page shares: row names, the paper's figures, merging a fold's metrics
files, the run summary, and rendering numbers into cells and tables (DESIGN §3, §6)."""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import pandas as pd

from amend.config.core import FOLDS
from amend.metrics import TOP_PERCENTS, aggregate_folds

ROWS = tuple(f"top{p}" for p in TOP_PERCENTS) + ("all", "var97")
OTHER_NAMES = {  # the rows that are no backbone (a backbone's is its label in params.yaml)
    "amend": "AMEND",
    "amend_router": "AMEND, router",
    "amend_cluster": "AMEND, cluster-based routing (eq. 3)",
    "amend_random": "AMEND, random routing",
    "amend_oracle": "AMEND, oracle routing (upper bound)",
    "weighted": "EWTA, weighted loss (IV a)",
    "ensemble": "C experts' ensemble, reduced to 20 (IV b)",
    "distilled": "EWTA distilled from the ensemble (IV c)",
    "seed_ensemble": "3 EWTA seeds' ensemble, reduced to 20",
    "distilled_ensemble": "EWTA distilled from the experts' ensemble (IV c)",
    "distilled_seed_ensemble": "EWTA distilled from the seed ensemble (IV c)",
    "distilled_weighted": "weighted EWTA distilled from the experts' ensemble (IV c)",
    "soft_router": "AMEND, soft-target router (IV d)",
}


class Names(Mapping[str, str]):
    """Every row's name: the backbones' labels (params.yaml ``backbones``, in Table I's
    order), then the rows that are no backbone. ``table1``: the backbones, then AMEND
    (its variants are Table II's)."""

    def __init__(self, labels: Mapping[str, str]):
        self._names = {**labels, **OTHER_NAMES}
        self.table1 = (*labels, "amend")

    @classmethod
    def of(cls, backbones: Mapping) -> Names:
        """From the ``backbones`` section's entries ({name: entry with ``label``})."""
        return cls({name: entry.label for name, entry in backbones.items()})

    def __getitem__(self, method: str) -> str:
        return self._names[method]

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)


ROUTING = "routing_accuracy"  # the Table III block of a fold's metrics: {selection: {ade, fde}}
SELECTIONS = ("router", "cluster", "random", "oracle")
# DESIGN §6: the paper's Table I, 5-fold average as published, (minADE20, minFDE20), under
# the paper's own names (its FEND is the published model, ours a re-implementation).
PAPER_TABLE1 = {
    "trajectron": ("Traj++ (CVAE)", {"top1": (0.58, 1.23), "top3": (0.65, 1.42),
                   "all": (0.21, 0.41), "var97": (0.78, 1.97)}),
    "ewta": ("Traj++ EWTA", {"top1": (0.45, 0.89), "top3": (0.47, 0.99), "top5": (0.43, 0.89),
             "all": (0.18, 0.32), "var97": (0.55, 1.18)}),
    "contrastive": ("Contrastive (CFTP)", {"top1": (0.45, 0.81), "top3": (0.48, 0.99),
                    "top5": (0.44, 0.88), "all": (0.18, 0.32), "var97": (0.56, 1.18)}),
    "fend": ("FEND", {"top1": (0.38, 0.74), "top3": (0.40, 0.85), "top5": (0.37, 0.76),
             "all": (0.17, 0.32)}),
    "amend": ("AMEND", {"top1": (0.43, 0.75), "top3": (0.48, 0.91), "top5": (0.43, 0.80),
              "all": (0.18, 0.31), "var97": (0.55, 1.11)}),
}  # fmt: skip
# DESIGN §6: the paper's Table II variants and Table III routing accuracy (ADE, FDE).
PAPER_TABLE2 = {
    "AMEND (latent clustering, router)": PAPER_TABLE1["amend"][1],
    "clustering on trajectory endpoints": {"top1": (0.45, 0.81), "top3": (0.50, 0.99),
        "top5": (0.44, 0.87), "all": (0.18, 0.31), "var97": (0.57, 1.21)},
    "cluster-based routing": {"top1": (0.42, 0.85), "top3": (0.47, 0.94),
        "top5": (0.42, 0.82), "all": (0.18, 0.30), "var97": (0.57, 1.13)},
}  # fmt: skip
PAPER_TABLE3 = {"random": (0.33, 0.33), "cluster": (0.38, 0.36), "router": (0.39, 0.37)}
SETUP_KEYS = (
    "seed", "backbone.name", "cluster.basis", "cluster.n_clusters", "expert.alpha", "expert.init",
    "route.method",
)  # fmt: skip
SETUP_DEFAULTS = {"seed": 0, "backbone.name": "ewta"}  # of the records made before either was kept


def setup_of(flat: Mapping[str, object]) -> dict[str, object]:
    """The AMEND setup a summary keeps, of flat params ({"section.key": value}): the seed,
    the backbone's name and every key of ``cluster``, ``expert`` and ``route``."""
    return {
        key: value
        for key, value in flat.items()
        if key in SETUP_DEFAULTS or key.split(".")[0] in ("cluster", "expert", "route")
    }


def methods(fold_metrics: dict) -> list[str]:
    """The method blocks of a fold's metrics (routing accuracy aggregates the same way)."""
    return [key for key in fold_metrics if key != "n_test"]


def merge_fold(files: dict[str, dict]) -> dict:
    """One fold's metrics files ({path: payload}, one per stage: ewta.json, amend.json) as
    one mapping."""
    merged: dict = {}
    for path, payload in sorted(files.items()):
        if "n_test" in merged and payload["n_test"] != merged["n_test"]:
            raise ValueError(
                f"{path}: n_test {payload['n_test']} differs from "
                f"{merged['n_test']} in the fold's other files"
            )
        clash = set(methods(payload)) & set(methods(merged))
        if clash:
            raise ValueError(f"{path}: methods {sorted(clash)} twice")
        merged.update(payload)
    return merged


def summarise(per_fold: dict[str, dict], derivative: str, setup: dict | None = None) -> dict:
    """``metrics/summary.json``: plain and weighted 5-fold means per method.

    setup: the AMEND parameters of the run (cluster basis, C, α, routing), kept so that
    tables built from several experiments can say which number comes from which.
    """
    n_test = {fold: metrics["n_test"] for fold, metrics in per_fold.items()}
    summary: dict = {"mean": {}, "weighted": {}, "n_test": n_test}
    # a method missing from a fold (a partial run) has no 5-fold figure
    common = set.intersection(*(set(methods(metrics)) for metrics in per_fold.values()))
    for method in [m for m in methods(next(iter(per_fold.values()))) if m in common]:
        blocks = {fold: metrics[method] for fold, metrics in per_fold.items()}
        for scope, block in aggregate_folds(blocks, n_test).items():
            summary[scope][method] = block
    summary["protocol"] = {"derivative": derivative, "leaking": derivative == "central"}
    summary["setup"] = setup or {}
    return summary


def protocol_label(summary: dict) -> str:
    if summary["protocol"]["leaking"]:
        return "LEGACY protocol (data.derivative=central): inputs LEAK the first future position"
    return "leak-free protocol (data.derivative=backward)"


def setup_columns(summary: dict) -> dict[str, str]:
    """A run's protocol, folds and AMEND setup as table cells."""
    # records of runs before AMEND have no setup; records before the seed or the
    # backbone was kept all ran with the defaults
    setup = {**SETUP_DEFAULTS, **summary.get("setup", {})}
    return {
        "protocol": "LEGACY (leaks)" if summary["protocol"]["leaking"] else "leak-free",
        "folds": "all 5" if set(summary["n_test"]) == set(FOLDS) else "+".join(summary["n_test"]),
        **{key: str(setup.get(key, "–")) for key in SETUP_KEYS},
    }


def number(value: float, signed: bool = False) -> str:
    """``value`` to 2 decimals; ``signed``: with its sign, one that rounds to zero as +0.00."""
    return f"{round(float(value), 2) + 0.0:{'+' if signed else ''}.2f}"


def pair(ade: float, fde: float) -> str:
    """An 'ADE/FDE' cell."""
    return f"{ade:.2f}/{fde:.2f}"


def render(table: pd.DataFrame) -> str:
    """A table as GitHub markdown, every cell as it is (no number re-formatting)."""
    return (
        table.astype(str).to_markdown(index=False, tablefmt="github", disable_numparse=True) + "\n"
    )
