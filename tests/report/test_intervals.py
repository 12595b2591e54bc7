import pytest
import torch

from amend.config.core import FOLDS
from amend.report.common import summarise
from amend.report.intervals import interval_scopes, interval_table, intervals_page
from amend.report.run import Run
from tests.report.fixtures import NAMES, block


def _errors(n: int, seed: int, scale: float) -> tuple[torch.Tensor, torch.Tensor]:
    fde = torch.rand(n, generator=torch.Generator().manual_seed(seed)) * scale
    return fde / 2, fde


def test_interval_table_per_fold_mean_of_folds_and_paired_differences():
    per_fold = {}
    for i, (fold, n) in enumerate((("eth", 364), ("hotel", 1197))):
        difficulty = torch.rand(n, generator=torch.Generator().manual_seed(10 + i))
        ewta = _errors(n, i, 1.0)
        per_fold[fold] = difficulty, {"ewta": ewta, "amend": ewta, "fend": _errors(n, 5 + i, 2.0)}
    table = interval_table(interval_scopes(per_fold, seed=0), "fde", NAMES)
    assert list(table["scope"].unique()) == ["eth", "hotel", "mean of folds"]
    eth = table[table["scope"] == "eth"].drop(columns="scope").set_index("method")
    assert list(eth.index) == [
        "Traj++ EWTA", "FEND (re-implemented)", "AMEND",
        "FEND (re-implemented) − Traj++ EWTA", "AMEND − Traj++ EWTA",
    ]  # fmt: skip
    # AMEND's errors are EWTA's: the paired difference is exactly 0 in every resample
    assert set(eth.loc["AMEND − Traj++ EWTA"]) == {"+0.00 [+0.00, +0.00]"}
    difficulty, (_, fde) = per_fold["eth"][0], per_fold["eth"][1]["ewta"]
    estimate, interval = eth.loc["Traj++ EWTA", "all"].split(" ", 1)
    assert float(estimate) == pytest.approx(fde.mean().item(), abs=0.005)
    low, high = (float(v) for v in interval.strip("[]").split(", "))
    assert low < float(estimate) < high
    # eth's Top 1 % (3 samples) has a wider interval than hotel's (11 samples)
    widths = {}
    for fold in ("eth", "hotel"):
        cell = table[(table["scope"] == fold) & (table["method"] == "Traj++ EWTA")]["top1"].item()
        low, high = (float(v) for v in cell.split(" ", 1)[1].strip("[]").split(", "))
        widths[fold] = high - low
    assert widths["eth"] > widths["hotel"]
    mean = table[(table["scope"] == "mean of folds") & (table["method"] == "Traj++ EWTA")]
    folds = [float(table[(table["scope"] == f) & (table["method"] == "Traj++ EWTA")]["all"]
                   .item().split()[0]) for f in ("eth", "hotel")]  # fmt: skip
    assert float(mean["all"].item().split()[0]) == pytest.approx(sum(folds) / 2, abs=0.01)


def test_the_intervals_page_shows_a_mean_of_folds_only_with_every_fold():
    metrics = {fold: {"n_test": 200, "ewta": block(1.0)} for fold in FOLDS}
    errors = {
        fold: (torch.rand(200), {"ewta": _errors(200, i, 1.0)}) for i, fold in enumerate(FOLDS)
    }
    sources = {fold: {"ewta": "legacy"} for fold in FOLDS}
    run = Run(metrics, summarise(metrics, "central"), errors, sources)
    text = intervals_page(run, 0, NAMES)
    assert "LEAKING" in text and "eth from `legacy`" in text
    assert "| mean of folds | Traj++ EWTA |" in text.replace("  ", "")
    del errors["zara2"]
    text = intervals_page(run, 0, NAMES)
    assert "| zara1 | Traj++ EWTA |" in text.replace("  ", "") and "mean of folds" not in text
    assert "No fold has per-sample errors." in intervals_page(Run(metrics, run.summary), 0, NAMES)
