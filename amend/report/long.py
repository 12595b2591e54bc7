"""The long-format table the Table I–III pages are built from: one row per (method,
protocol, scope, column) with the numbers ``ade``, ``fde`` and ``n`` (test samples)."""

from __future__ import annotations

import pandas as pd

from amend.metrics import TOP_PERCENTS
from amend.report.common import PAPER_TABLE1, methods, pair

COLUMNS = ("method", "protocol", "scope", "column", "ade", "fde", "n")
SCOPES = {"mean": "5-fold mean", "weighted": "5-fold weighted"}  # summary scope -> label
PAPER = "paper (5-fold)"


def _records(method: str, protocol: str, scope: str, block: dict, n: float) -> list[dict]:
    return [
        {"method": method, "protocol": protocol, "scope": scope, "column": column,
         "ade": cell["ade"], "fde": cell["fde"], "n": n}
        for column, cell in block.items()
    ]  # fmt: skip


def protocol_of(summary: dict) -> str:
    return "legacy" if summary["protocol"]["leaking"] else "leak-free"


def long_table(per_fold: dict[str, dict], summary: dict) -> pd.DataFrame:
    """Every method block (routing accuracy included) of every fold, then of the summary's
    plain and weighted means over the folds, in that order."""
    protocol, records = protocol_of(summary), []
    for fold, metrics in per_fold.items():
        for method in methods(metrics):
            records += _records(method, protocol, fold, metrics[method], metrics["n_test"])
    total = sum(summary["n_test"].values())
    for scope, label in SCOPES.items():
        for method, block in summary[scope].items():
            records += _records(method, protocol, label, block, total)
    return pd.DataFrame.from_records(records, columns=COLUMNS)


def paper_table() -> pd.DataFrame:
    """The paper's Table I in long format (protocol ``paper``, no sample count)."""
    records = []
    for method, (_, rows) in PAPER_TABLE1.items():
        block = {row: {"ade": ade, "fde": fde} for row, (ade, fde) in rows.items()}
        records += _records(method, "paper", PAPER, block, float("nan"))
    return pd.DataFrame.from_records(records, columns=COLUMNS)


def cells(long: pd.DataFrame, rows: tuple[str, ...]) -> dict[str, str]:
    """One (method, scope)'s ``rows`` as 'ADE/FDE' cells ('–' where absent), and Top k % /
    All as ``rel_top<k>`` where it has All and every Top k %."""
    values = long.set_index("column")[["ade", "fde"]]
    found = {row: pair(*values.loc[row]) if row in values.index else "–" for row in rows}
    tops = [f"top{p}" for p in TOP_PERCENTS]
    if "all" in values.index and all(top in values.index for top in tops):
        for top in tops:
            ade, fde = values.loc[top] / values.loc["all"]
            found[f"rel_{top}"] = f"{ade:.1f}/{fde:.1f}"
    return found
