"""A grid file expanded into DVC experiments, their shared stages and their params."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from amend.errors import InputError
from amend.grid.run import check_params
from amend.grid.spec import Grid, GridError, expand, groups, load_grid, shared_phases


def _grid(**fields) -> Grid:
    return Grid(**{"into": ["table2"], **fields})


def test_the_product_times_folds_and_seeds_names_every_experiment() -> None:
    grid = _grid(
        name="g",
        params={"expert.alpha": [0.25, 0.5], "cluster.n_clusters": [3]},
        folds=["eth", "univ"],
        seeds=[0, 1],
        targets=["experts@{fold}"],
    )
    tasks = expand(grid)
    assert len(tasks) == 8
    first = tasks[0]
    assert first.name == "g-alpha0.25-n_clusters3-eth-s0"
    assert first.set == {"expert.alpha": 0.25, "cluster.n_clusters": 3, "folds": ["eth"], "seed": 0}
    assert first.targets == ["experts@eth"] and (first.fold, first.seed) == ("eth", 0)
    assert first.overrides() == [
        "expert.alpha=0.25",
        "cluster.n_clusters=3",
        'folds=["eth"]',
        "seed=0",
    ]
    assert [t.name for t in tasks[1:4]] == [
        "g-alpha0.25-n_clusters3-eth-s1",
        "g-alpha0.25-n_clusters3-univ-s0",
        "g-alpha0.25-n_clusters3-univ-s1",
    ]


def test_explicit_experiments_keep_their_own_folds_and_targets() -> None:
    grid = Grid.model_validate(
        {
            "name": "legacy",
            "into": ["legacy"],
            "folds": ["eth", "hotel"],
            "experiments": [
                {"name": "central", "set": {"data.derivative": "central"}},
                {"name": "trajectron", "folds": ["eth"], "targets": ["baseline@{fold}-trajectron"]},
            ],
        }
    )
    tasks = {task.name: task for task in expand(grid)}
    assert list(tasks) == ["legacy-central-eth", "legacy-central-hotel", "legacy-trajectron-eth"]
    assert tasks["legacy-central-hotel"].set == {"data.derivative": "central", "folds": ["hotel"]}
    assert tasks["legacy-central-hotel"].targets == []  # the whole DAG
    assert tasks["legacy-trajectron-eth"].targets == ["baseline@eth-trajectron"]
    assert [t.name for t in expand(_grid(name="one"))] == ["one"]


def test_groups_are_filled_in_per_experiment() -> None:
    grid = _grid(
        name="g",
        params={"expert.alpha": [0.5]},
        folds=["univ"],
        seeds=[2],
        into=["sweeps/alpha-{fold}", "seeds/{fold}-s{seed}", "table2"],
    )
    assert groups(grid, expand(grid)[0]) == ["sweeps/alpha-univ", "seeds/univ-s2", "table2"]
    by_value = grid.model_copy(update={"into": ["seeds/alpha{alpha}"]})
    assert groups(by_value, expand(by_value)[0]) == ["seeds/alpha0.5"]
    with pytest.raises(GridError, match="{n_clusters} is not a value g-alpha0.5-univ-s2 sets"):
        groups(grid.model_copy(update={"into": ["seeds/{n_clusters}"]}), expand(grid)[0])


@pytest.mark.parametrize(
    ("grid", "message"),
    [
        ({"name": "g", "into": ["table2"], "params": {"expert.alpha": []}}, "at least one"),
        ({"name": "g", "into": ["table2"], "parms": {}}, "parms"),
        ({"name": "g", "into": ["table2"], "local": {"workers": 0}}, "workers"),
        ({"name": "g"}, "into"),
    ],
)
def test_a_bad_grid_file_is_refused_naming_it(tmp_path: Path, grid: dict, message: str) -> None:
    import yaml

    path = tmp_path / "grid.yaml"
    path.write_text(yaml.safe_dump(grid))
    with pytest.raises(GridError, match=f"(?s)^{re.escape(str(path))}: .*{message}"):
        load_grid(path)
    with pytest.raises(GridError, match="no such grid file"):
        load_grid(tmp_path / "missing.yaml")


def test_names_must_be_unique_git_ref_names() -> None:
    twice = _grid(name="g", experiments=[{"name": "a"}, {"name": "a"}])
    with pytest.raises(GridError, match="occur twice: g-a"):
        expand(twice, "grid.yaml")
    with pytest.raises(GridError, match="'g-a b' is not a valid git ref name"):
        expand(_grid(name="g", experiments=[{"name": "a b"}]), "grid.yaml")


def test_each_shared_stage_runs_once_per_setup_of_it(repo: Path) -> None:
    grid = _grid(name="g", params={"cluster.n_init": [1, 2]}, folds=["univ"], seeds=[0, 1])
    tasks = expand(grid)
    (split,), pretrains = shared_phases(grid, tasks, repo / "dvc.yaml")[0]
    assert split.set == {"folds": ["univ"]} and split.targets == ["fold-split@univ"]  # no seed
    assert [p.set for p in pretrains] == [{"folds": ["univ"], "seed": s} for s in (0, 1)]
    assert [p.targets for p in pretrains] == [["pretrain@univ"]] * 2
    _, bases = shared_phases(grid, tasks, repo / "dvc.yaml")
    assert {bases[p.name] for p in pretrains} == {split.name}
    assert {t.name: bases[t.name] for t in tasks} == {
        t.name: pretrains[t.seed].name for t in tasks
    }  # each experiment starts from the pretraining of its seed


def test_a_stage_downstream_of_a_changed_setup_is_shared_apart(repo: Path) -> None:
    # pretrain does not read data.radius_m, but the fold split it trains on does
    grid = _grid(name="g", params={"data.radius_m": [2.0, 3.0]}, folds=["univ"])
    (splits, pretrains), bases = shared_phases(grid, expand(grid), repo / "dvc.yaml")
    assert len(splits) == 2 and len(pretrains) == 2
    assert [bases[p.name] for p in pretrains] == [s.name for s in splits]
    with pytest.raises(GridError, match="no stage 'nope'"):
        shared_phases(_grid(name="g", shared=["nope"]), [], repo / "dvc.yaml")


def test_a_shared_stage_keeps_the_params_that_decide_which_stages_exist(repo: Path) -> None:
    # the baselines' matrix expands baselines.methods: without it the Transformer as the
    # backbone would write its pretraining where its baseline does
    methods = ["trajectron", "contrastive"]
    setting = {"backbone.name": "transformer", "baselines.methods": methods}
    grid = _grid(name="g", experiments=[{"name": "t", "set": setting}], folds=["univ"])
    (split,), (pretrain,) = shared_phases(grid, expand(grid), repo / "dvc.yaml")[0]
    assert split.set == {"baselines.methods": methods, "folds": ["univ"]}
    assert pretrain.set == {**setting, "folds": ["univ"]}


def test_params_are_checked_before_anything_runs(repo: Path) -> None:
    check_params(repo, expand(_grid(name="g", params={"expert.alpha": [0.0, 1.0]})), "grid.yaml")
    with pytest.raises(GridError, match="grid.yaml: g-alph0.5: no param expert.alph"):
        check_params(repo, expand(_grid(name="g", params={"expert.alph": [0.5]})), "grid.yaml")
    with pytest.raises(InputError, match="(?s)grid.yaml: g-alpha2.0: .*expert.alpha"):
        check_params(repo, expand(_grid(name="g", params={"expert.alpha": [2.0]})), "grid.yaml")


@pytest.mark.parametrize("path", sorted((Path(__file__).parents[2] / "grids").glob("*.yaml")))
def test_every_committed_grid_expands_into_valid_experiments_of_existing_stages(path) -> None:
    import yaml

    root = path.parents[1]
    grid = load_grid(path)
    tasks = expand(grid, str(path))
    check_params(root, tasks, str(path))
    stages = set(yaml.safe_load((root / "dvc.yaml").read_text())["stages"])
    for task in tasks:
        assert groups(grid, task)
        assert {target.split("@")[0] for target in task.targets} <= stages, task.name
