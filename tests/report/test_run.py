import pytest
import torch

from amend.config.core import FOLDS
from amend.report.common import summarise
from amend.report.run import Run, fold_series, legacy_run, merge_errors, origin
from amend.report.tables import table1, table1_page, table2_page, table3_page
from tests.report.fixtures import AMEND_FOLDS, NAMES, PER_FOLD, SETUP, block, record


def _errors(n: int, seed: int, scale: float) -> tuple[torch.Tensor, torch.Tensor]:
    fde = torch.rand(n, generator=torch.Generator().manual_seed(seed)) * scale
    return fde / 2, fde


def test_the_legacy_run_takes_each_method_from_the_record_the_index_names():
    eth_again = {"eth": {"n_test": 100, "ewta": block(3.0)}}
    records = {
        "legacy-eth": record("central", eth_again, name="legacy-eth"),
        "legacy": record("central", PER_FOLD, name="legacy"),
        "legacy-eth-trajectron": record(
            "central",
            {"eth": {"n_test": 100, "trajectron": block(5.0)}},
            name="legacy-eth-trajectron",
        ),
    }
    sources = {
        "eth": {"ewta": "legacy-eth", "trajectron": "legacy-eth-trajectron"},
        "univ": {"ewta": "legacy"},
    }
    run = legacy_run(records, sources, "hotel")
    assert run.per_fold["eth"] == {"n_test": 100, "ewta": block(3.0), "trajectron": block(5.0)}
    assert run.per_fold["univ"] == PER_FOLD["univ"] and run.sources == sources
    text = table1_page(run, NAMES)
    assert "LEAKING" in text and "univ from `legacy`" in text
    assert "eth: ewta from `legacy-eth`, trajectron from `legacy-eth-trajectron`" in text
    mean = table1(run, NAMES).set_index(["scope", "method"]).loc[("5-fold mean", "Traj++ EWTA")]
    assert mean["top1"] == "2.00/10.00"  # Top 1 % FDE (12 + 8) / 2
    assert legacy_run(records, {}, "hotel").summary is None


def test_a_wrong_legacy_entry_is_an_error_naming_it():
    records = {
        "free": record("backward", PER_FOLD, name="free"),
        "legacy": record("central", PER_FOLD, name="legacy"),
        "other": record("central", {"eth": {"n_test": 99, "fend": block(1.0)}}, name="other"),
    }
    with pytest.raises(ValueError, match="legacy.eth.ewta: record free is of the leak-free"):
        legacy_run(records, {"eth": {"ewta": "free"}}, "hotel")
    with pytest.raises(ValueError, match="legacy.eth.fend: record legacy has no folds/eth/fend"):
        legacy_run(records, {"eth": {"fend": "legacy"}}, "hotel")
    with pytest.raises(ValueError, match="other/folds/eth/fend.json: n_test 99 differs"):
        legacy_run(records, {"eth": {"ewta": "legacy", "fend": "other"}}, "hotel")


def test_the_legacy_table2_table3_and_fig2_come_from_the_records_with_amend():
    univ = {"univ": {**AMEND_FOLDS["univ"], "amend": block(1.5)}}
    records = {
        "legacy": record("central", PER_FOLD, name="legacy"),
        "legacy-eth": record("central", {"eth": AMEND_FOLDS["eth"]}, SETUP, name="legacy-eth"),
        "legacy-univ": record("central", univ, {**SETUP, "expert.alpha": 1.0}, name="legacy-univ"),
    }
    sources = {"eth": {"ewta": "legacy", "amend": "legacy-eth"}, "univ": {"amend": "legacy-univ"}}
    run = legacy_run(records, sources, "hotel")
    text = table2_page(run, NAMES)
    assert "Table II: AMEND variants" in text and "LEAKING" in text
    assert "eth from `legacy-eth`, univ from `legacy-univ`" in text  # AMEND's sources only
    # AMEND's All FDE 0.5 on eth and 1.5 on univ; α differs, so it shows as –
    assert "| legacy experiments | AMEND " in text and "| eth+univ |" in text
    assert "| 0.50/1.00 |" in text  # AMEND's All: (0.5 + 1.5) / 2
    assert "| 0.50/0.25 |" in table3_page(run)
    assert run.matrix[0] == "eth"  # FOLDS order, hotel has no AMEND
    assert str(run.matrix[1]).endswith("legacy-eth/expert_cluster/eth.csv")
    assert legacy_run(records, sources, "univ").matrix[0] == "univ"  # the preferred fold
    assert legacy_run(records, {"eth": {"ewta": "legacy"}}, "hotel").table2 == {}


def test_origin_names_this_run_or_the_records():
    assert origin(Run({}, None), "T")[1] == "`metrics/folds/<fold>/*.json`"
    run = Run({}, None, sources={"eth": {"ewta": "a", "amend": "b"}})
    title, source = origin(run, "T", "*.npz", only="amend")
    assert title == "T (LEGACY protocol, LEAKING)" and source.endswith("(eth from `b`)")


def test_merge_errors_rejects_files_of_other_test_samples():
    errors, difficulty = {"ewta": _errors(10, 0, 1.0)}, torch.arange(10.0)
    files = {"ewta.npz": (difficulty, errors), "fend.npz": (difficulty, {"fend": errors["ewta"]})}
    merged_difficulty, merged = merge_errors(files)
    assert torch.equal(merged_difficulty, difficulty) and set(merged) == {"ewta", "fend"}
    other = difficulty + 1, errors
    with pytest.raises(ValueError, match=r"^fend.npz: other test samples"):
        merge_errors({"ewta.npz": (difficulty, errors), "fend.npz": other})


def test_the_legacy_run_merges_the_named_methods_per_sample_errors():
    difficulty = torch.arange(20.0)
    ewta, cvae = _errors(20, 1, 1.0), _errors(20, 2, 3.0)
    eth = {"eth": {"n_test": 20, "ewta": block(1.0)}}
    records = {
        "a": record("central", eth, name="a"),
        "t": record("central", {"eth": {"n_test": 20, "trajectron": block(2.0)}}, name="t"),
    }
    records["a"]["errors"] = {"eth": {"a/folds/eth/ewta.npz": (difficulty, {"ewta": ewta})}}
    records["t"]["errors"] = {
        "eth": {"t/folds/eth/trajectron.npz": (difficulty, {"trajectron": cvae})}
    }
    run = legacy_run(records, {"eth": {"ewta": "a", "trajectron": "t"}}, "hotel")
    assert torch.equal(run.errors["eth"][0], difficulty)
    assert run.errors["eth"][1]["ewta"] is ewta and run.errors["eth"][1]["trajectron"] is cvae


def test_single_fold_records_named_alike_over_every_fold_make_one_5_fold_summary():
    def one(fold: str, fde: float, setup: dict = SETUP) -> dict:
        return summarise({fold: {"n_test": 10, "amend": block(fde)}}, "backward", setup)

    fde = dict(zip(FOLDS, (1.0, 2.0, 3.0, 4.0, 6.0), strict=True))
    summaries = {f"t-{fold}-s0": one(fold, fde[fold]) for fold in FOLDS}
    summaries |= {f"four-{fold}": one(fold, 1.0) for fold in FOLDS[:4]}  # a fold short
    summaries |= {f"mixed-{fold}": one(fold, 1.0, {"seed": int(fold == "eth")}) for fold in FOLDS}
    (name, series), *others = fold_series(summaries).items()
    assert name == "experiments t-<fold>-s0" and not others
    assert series["n_test"] == dict.fromkeys(FOLDS, 10) and series["setup"] == SETUP
    assert series["mean"]["amend"]["all"]["fde"] == pytest.approx(3.2)  # the plain mean
    assert series["mean"]["amend"]["top1"]["fde"] == pytest.approx(4 * 3.2)
