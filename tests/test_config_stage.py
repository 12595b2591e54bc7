"""amend.config.stage: a stage reads the params it declares in dvc.yaml, validated, and
no other key."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest
import yaml

from amend.config.cluster import ClusterConfig
from amend.config.core import ConfigError
from amend.config.stage import stage_params
from amend.config.train import TrainConfig


@pytest.fixture
def params_file(repo: Path, tmp_path: Path) -> Path:
    path = tmp_path / "params.yaml"
    path.write_text((repo / "params.yaml").read_text())
    return path


def _declared(path: Path, *keys: str) -> dict:
    """What ``dvc.api.params_show(stages=...)`` gives for a stage declaring ``keys``."""
    raw, declared = yaml.safe_load(path.read_text()), {}
    for key in keys:
        source, target, *parents = raw, declared, *key.split(".")[:-1]
        for part in parents:
            source, target = source[part], target.setdefault(part, {})
        target[key.split(".")[-1]] = source[key.split(".")[-1]]
    return declared


def test_a_section_declared_whole_is_its_validated_model(params_file: Path) -> None:
    params = stage_params("cluster@eth", params_file, _declared(params_file, "seed", "cluster"))
    assert params.seed == 0
    assert params.cluster == ClusterConfig()


def test_an_undeclared_key_is_refused_with_the_stage_and_key(params_file: Path) -> None:
    declared = _declared(params_file, "cluster.n_clusters", "train.eval_batch_size")
    params = stage_params("rank@eth", params_file, declared)
    assert params.cluster.n_clusters == 3 and params.train.eval_batch_size == 4096
    with pytest.raises(ConfigError, match="stage rank@eth reads train.lr, which its params"):
        _ = params.train.lr
    with pytest.raises(ConfigError, match="reads seed"):
        _ = params.seed
    with pytest.raises(ConfigError, match="reads expert"):
        _ = params.expert


def test_a_declared_entry_of_a_mapping_is_all_of_it_that_is_seen(params_file: Path) -> None:
    declared = _declared(params_file, "baselines.train.contrastive", "backbones.trajectron")
    params = stage_params("baseline@eth-contrastive", params_file, declared)
    assert params.baselines.train["contrastive"] == {}
    assert params.backbones["trajectron"].n_values == 25
    with pytest.raises(ConfigError, match="reads baselines.train.trajectron"):
        _ = params.baselines.train["trajectron"]
    with pytest.raises(ConfigError, match="reads backbones.ewta"):
        _ = params.backbones["ewta"]


def test_flat_names_every_declared_leaf(params_file: Path) -> None:
    declared = _declared(params_file, "seed", "train.lr", "beyond.ensemble")
    flat = stage_params("ensemble@univ", params_file, declared).flat()
    assert flat == {"seed": 0, "train.lr": 0.001, "beyond.ensemble.iterations": 10}


def test_a_declared_section_is_validated_an_undeclared_one_is_not_read(params_file: Path) -> None:
    raw = yaml.safe_load(params_file.read_text())
    raw["expert"]["alpha"] = 2.0
    raw["train"]["lr"] = -1.0
    params_file.write_text(yaml.safe_dump(raw))
    params = stage_params("cluster@eth", params_file, _declared(params_file, "cluster"))
    assert params.cluster.n_clusters == 3
    with pytest.raises(ConfigError, match=r"train.lr: Input should be greater than 0"):
        stage_params("rank@eth", params_file, _declared(params_file, "train.eval_batch_size"))


def test_a_top_level_key_without_a_section_module_is_refused(params_file: Path) -> None:
    raw = yaml.safe_load(params_file.read_text())
    params_file.write_text(yaml.safe_dump({**raw, "expret": {"alpha": 0.3}}))
    with pytest.raises(ConfigError, match=r"expret: unknown section \(no amend/config/expret.py\)"):
        stage_params("cluster@eth", params_file, {})


def test_the_view_travels_to_worker_processes(params_file: Path) -> None:
    declared = _declared(params_file, "seed", "train")
    params = pickle.loads(pickle.dumps(stage_params("experts@eth", params_file, declared)))
    assert params.train == TrainConfig() and params.seed == 0
    with pytest.raises(ConfigError, match="reads expert"):
        _ = params.expert
