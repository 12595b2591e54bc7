"""amend.config: params.yaml is validated, unknown keys and bad values name the key."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from amend.config.core import FOLDS, ConfigError
from amend.config.params import Params, flatten, load_params, parse_params
from amend.config.train import train_with
from amend.errors import InputError

BACKBONES = yaml.safe_load((Path(__file__).parents[1] / "params.yaml").read_text())["backbones"]


def _parse(raw: dict | None) -> Params:
    """``raw`` with the project's backbones section (the one section without defaults)."""
    return parse_params({"backbones": BACKBONES, **(raw or {})})


def test_repo_params_yaml_loads_with_the_documented_values(repo: Path) -> None:
    params = load_params(repo / "params.yaml")
    # Values written in params.yaml and fixed by DESIGN §1 / §5.
    assert params.folds == ["eth", "hotel", "univ", "zara1", "zara2"]
    assert params.data.min_history == 2
    assert params.data.radius_m == 3.0
    assert params.data.derivative == "backward"
    assert params.data.rotate_heading is True
    assert params.cluster.n_clusters == 3
    assert params.expert.alpha == 0.5


def test_empty_params_give_the_defaults() -> None:
    params = _parse(None)
    assert params == Params(backbones=BACKBONES)
    assert tuple(params.folds) == FOLDS


def test_backbones_have_no_default_and_names_must_be_backbones() -> None:
    with pytest.raises(ConfigError, match="backbones: Field required"):
        parse_params({})
    with pytest.raises(ConfigError, match="backbone.name: 'lstm' is not a key of backbones"):
        _parse({"backbone": {"name": "lstm"}})


def test_params_are_frozen() -> None:
    params = _parse({})
    with pytest.raises(ValueError):
        params.data.radius_m = 5.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("raw", "key", "allowed"),
    [
        ({"expert": {"alhpa": 0.3}}, "expert.alhpa", ["alpha", "init"]),
        ({"dataa": {}}, "dataa", ["backbones", "cluster", "data", "folds", "seed", "tracking"]),
        ({"data": {"radius": 3.0}}, "data.radius", ["min_history", "radius_m"]),
        (
            {"baselines": {"train": {"trajectron": {"lr_dcay": 0.9}, "contrastive": {}}}},
            "baselines.train.trajectron.lr_dcay",
            ["lr", "lr_decay", "max_steps"],
        ),
    ],
)
def test_unknown_key_is_named_with_the_allowed_keys(raw: dict, key: str, allowed: list) -> None:
    with pytest.raises(ConfigError) as error:
        _parse(raw)
    message = str(error.value)
    assert key in message
    assert "unknown key" in message
    line = next(line for line in message.splitlines() if key in line)
    for name in allowed:
        assert name in line


def test_every_bad_key_is_reported_at_once() -> None:
    with pytest.raises(ConfigError) as error:
        _parse({"expert": {"alhpa": 0.3}, "cluster": {"n_clusters": 0}})
    assert "expert.alhpa" in str(error.value)
    assert "cluster.n_clusters" in str(error.value)


def test_a_config_error_is_an_input_error() -> None:
    # stages print an InputError as its message alone (tests/test_stage_errors.py)
    with pytest.raises(InputError):
        _parse({"expert": {"alpha": 2.0}})


@pytest.mark.parametrize(
    ("raw", "key"),
    [
        ({"data": {"radius_m": "far"}}, "data.radius_m"),  # wrong type
        ({"data": {"rotate_heading": "yes"}}, "data.rotate_heading"),  # strict: no coercion
        ({"data": {"derivative": "forward"}}, "data.derivative"),
        ({"expert": {"alpha": 1.5}}, "expert.alpha"),
        ({"expert": {"alpha": -0.1}}, "expert.alpha"),
        ({"cluster": {"n_clusters": 0}}, "cluster.n_clusters"),
        ({"folds": ["eth", "moon"]}, "folds"),
        ({"data": {"radius_m": 0}}, "data.radius_m"),
        ({"data": {"radius_m": -1.0}}, "data.radius_m"),
        ({"data": {"min_history": 1}}, "data.min_history"),
        ({"data": {"min_history": 9}}, "data.min_history"),
        ({"folds": []}, "folds"),
        ({"baselines": {"methods": ["lstm"], "train": {"lstm": {}}}}, "baselines.methods"),
        ({"baselines": {"methods": []}}, "baselines.methods"),
        ({"backbone": {"name": "lstm"}}, "backbone.name"),
        ({"fend": {"granularities": [20, 1]}}, "fend.granularities"),
        ({"folds": ["eth"], "beyond": {"folds": ["univ"]}}, "beyond.folds"),  # not a run fold
        ({"beyond": {"weighted": {"betas": [-1.0]}}}, "beyond.weighted.betas"),
        ({"beyond": {"weighted": {"top_percents": [0.0]}}}, "beyond.weighted.top_percents"),
        ({"beyond": {"weighted": {"form": "hard"}}}, "beyond.weighted.form"),
        (
            {"beyond": {"weighted": {"form": "focal"}, "distill": {"students": ["weighted"]}}},
            "beyond.distill.students",
        ),
        ({"beyond": {"soft_router": {"temperatures_m": [0]}}}, "beyond.soft_router.temperatures_m"),
        ({"beyond": {"ensemble": {"iterations": 0}}}, "beyond.ensemble.iterations"),
        ({"fend": {"autoencoder_train": {"max_steps": 0}}}, "fend.autoencoder_train.max_steps"),
        ({"baselines": {"methods": ["contrastive"], "train": {}}}, "baselines.train.contrastive"),
        (
            {"baselines": {"train": {"trajectron": {"lr_decay": 2.0}, "contrastive": {}}}},
            "baselines.train.trajectron.lr_decay",
        ),
    ],
)
def test_bad_value_is_named(raw: dict, key: str) -> None:
    with pytest.raises(ConfigError) as error:
        _parse(raw)
    assert key in str(error.value)


def test_out_of_range_message_says_the_range_and_the_value() -> None:
    with pytest.raises(ConfigError) as error:
        _parse({"expert": {"alpha": 1.5}})
    message = str(error.value)
    assert "less than or equal to 1" in message
    assert "1.5" in message


def test_integer_radius_is_accepted_as_a_float() -> None:
    # `dvc exp run -S data.radius_m=3` writes an int into params.yaml.
    assert _parse({"data": {"radius_m": 3}}).data.radius_m == 3.0


def test_load_params_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump({"backbones": BACKBONES, "expert": {"alpha": 2.0}}))
    with pytest.raises(ConfigError) as error:
        load_params(path)
    assert str(path) in str(error.value)
    assert "expert.alpha" in str(error.value)


def test_a_baseline_schedule_changes_only_its_train_keys(repo: Path) -> None:
    params = load_params(repo / "params.yaml")
    trajectron = train_with(params.train, params.baselines.train["trajectron"])
    assert trajectron.lr_decay == 0.9999  # DESIGN §7
    changed = {"lr_decay": 0.9999, "eval_batch_size": 256}  # its fastest best-of-20 batch
    assert trajectron.model_dump() == {**params.train.model_dump(), **changed}
    assert train_with(params.train, params.baselines.train["contrastive"]) == params.train
    fend = train_with(params.train, params.fend.train)
    assert (fend.lr, fend.lr_decay, fend.batch_size) == (3e-3, 0.9999, 256)


def test_flatten_gives_section_dot_key_names() -> None:
    params = _parse({"data": {"radius_m": 2.5}, "seed": 7})
    data = flatten(params, "data")
    assert data["data.radius_m"] == 2.5
    assert data["data.derivative"] == "backward"
    assert all(name.startswith("data.") for name in data)
    assert set(data) == {f"data.{key}" for key in params.data.model_dump()}
    everything = flatten(params)
    assert everything["seed"] == 7  # top-level scalars keep their own name
    assert everything["expert.alpha"] == 0.5
    assert everything["folds"] == list(FOLDS)
