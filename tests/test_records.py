"""amend.records: the index of experiment records, its checks and additions; where
amend.export puts a file; the committed records."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml

from amend.export import changed_params, destination
from amend.records import RecordError, add_to_index, load_index, load_record
from amend.report.common import summarise


def _record(folder: Path, name: str, fold: str = "eth", derivative: str = "backward") -> Path:
    block = {row: {"ade": 0.5, "fde": 1.0} for row in ("all", "top1", "top3", "top5", "var97")}
    metrics = {"n_test": 10, "ewta": block}
    record = folder / name
    (record / "folds" / fold).mkdir(parents=True)
    (record / "folds" / fold / "ewta.json").write_text(json.dumps(metrics))
    summary = summarise({fold: metrics}, derivative)
    (record / "summary.json").write_text(json.dumps(summary))
    (record / "record.yaml").write_text(yaml.safe_dump({"name": name}))
    return record


def _index(folder: Path, index: dict) -> None:
    (folder / "index.yaml").write_text("# groups\n" + yaml.safe_dump(index))


def test_the_index_names_every_record_once(tmp_path):
    _record(tmp_path, "a")
    _record(tmp_path, "b")
    _index(tmp_path, {"table2": ["a"], "seeds": {"eth": ["a", "b"]}})
    index = load_index(tmp_path)
    assert index.names() == {"a", "b"} and index.seeds == {"eth": ["a", "b"]}
    assert load_record(tmp_path / "a")["folds"]["eth"][str(tmp_path / "a/folds/eth/ewta.json")]


@pytest.mark.parametrize(
    ("index", "message"),
    [
        ({"table2": ["a", "b", "c"]}, r"names records with no folder .*\['c'\]"),
        ({"table2": ["a"]}, r"does not name the records \['b'\]"),
        ({"table2": ["a", "b", "a"]}, "table2: .*a listed twice"),
        ({"seeds": {"eth": ["a", "a"]}, "table2": ["b"]}, "seeds.eth: .*a listed twice"),
        ({"table2": ["a", "b"], "tables": []}, "tables: Extra inputs are not permitted"),
        ({"table2": ["a", "b"], "legacy": {"mars": {"ewta": "a"}}}, r"unknown folds \['mars'\]"),
        ({"sweeps": {"s": {"records": ["a", "b"]}}}, "sweeps.s.key: Field required"),
    ],
)
def test_a_missing_duplicate_or_unknown_entry_is_an_error_naming_it(tmp_path, index, message):
    _record(tmp_path, "a")
    _record(tmp_path, "b")
    _index(tmp_path, index)
    with pytest.raises(RecordError, match=message) as error:
        load_index(tmp_path)
    assert "index.yaml" in str(error.value)


def test_a_record_without_its_summary_is_named(tmp_path):
    (_record(tmp_path, "a") / "summary.json").unlink()
    with pytest.raises(RecordError, match=r"a: no summary.json"):
        load_record(tmp_path / "a")


def test_adding_to_the_index_declares_groups_once_and_keeps_the_header(tmp_path):
    _record(tmp_path, "old")
    _index(tmp_path, {"table2": ["old"]})
    new = _record(tmp_path, "legacy-eth", derivative="central")
    add_to_index(tmp_path, new, ["legacy", "table2", "sweeps/alpha-eth"], "expert.alpha")
    add_to_index(tmp_path, new, ["legacy", "table2", "beyond/eth", "explore"], None)  # no doubles
    text = (tmp_path / "index.yaml").read_text()
    assert text.startswith("# groups\n")
    index = load_index(tmp_path)
    assert index.table2 == ["old", "legacy-eth"]
    assert index.legacy == {"eth": {"ewta": "legacy-eth"}}
    assert index.sweeps["alpha-eth"].key == "expert.alpha"
    assert index.beyond == {"eth": ["legacy-eth"]} and index.explore == ["legacy-eth"]
    with pytest.raises(RecordError, match="--into sweeps/alpha-eth: needs --key expert.alpha"):
        add_to_index(tmp_path, new, ["sweeps/alpha-eth"], "cluster.n_clusters")
    with pytest.raises(RecordError, match="--into tables: expected table2"):
        add_to_index(tmp_path, new, ["tables"], None)
    assert load_index(tmp_path).table2 == ["old", "legacy-eth"]  # refused: index unchanged


def test_changed_params_and_where_files_go():
    baseline = {"seed": 0, "expert": {"alpha": 0.5, "init": "scratch"}, "folds": ["eth"]}
    experiment = {"seed": 0, "expert": {"alpha": 1.0, "init": "scratch"}, "folds": ["univ"]}
    assert changed_params(baseline, experiment) == {"expert.alpha": 1.0, "folds": ["univ"]}
    assert destination(Path("metrics/folds/eth/amend.json")) == Path("folds/eth/amend.json")
    assert destination(Path("metrics/expert_cluster/eth.csv")) == Path("expert_cluster/eth.csv")
    assert destination(Path("metrics/val/eth.json")) == Path("val/eth.json")
    assert destination(Path("metrics/beyond/eth/labels.npz")) == Path("beyond/eth/labels.npz")
    assert destination(Path("plots/pretrain/eth.csv")) == Path("plots/pretrain/eth.csv")


def test_the_committed_records_load_and_match_the_index(repo, tmp_path):
    index = load_index(repo / "experiments")
    for name in index.names():
        record = load_record(repo / "experiments" / name)
        assert record["meta"]["name"] == name
        assert set(record["folds"]) == set(record["summary"]["n_test"])
    copy = tmp_path / "experiments"
    shutil.copytree(repo / "experiments", copy)
    shutil.rmtree(copy / sorted(index.table2)[0])
    with pytest.raises(RecordError, match="no folder"):
        load_index(copy)
