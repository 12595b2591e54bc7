"""A grid file: which DVC experiments to run, and on which cluster.

name: alpha                  # every experiment's name starts with it
params:                      # the product of these values ...
  expert.alpha: [0.25, 0.75]
experiments:                 # ... and/or explicit ones: {name, set, folds, seeds, targets}
  - {name: central, set: {data.derivative: central}}
folds: [univ]                # one experiment per fold (-S folds=[<fold>]), named -<fold>
seeds: [0, 1]                # one per seed (-S seed=<seed>), named -s<seed>
targets: ["experts@{fold}"]  # what each one reproduces ([] = the whole DAG)
into: ["sweeps/alpha-{fold}-s{seed}"]  # experiments/index.yaml groups ({fold}, {seed},
                                       # {alpha}: the values an experiment sets)
key: expert.alpha            # the swept parameter of the sweeps/ groups
shared: [fold-split, pretrain]  # stages computed first, once per distinct setup
retries: 1                   # tries after a failure (a killed worker is not one)
local: {workers: 2}
slurm: {partition: cpu, jobs: 4, cores: 2, memory: 8GiB, walltime: "04:00:00",
        extra: ["--account=me"],
        tls: {ca_file: ca.pem, cert: me.pem, key: me.key}}  # the site's; default: made per grid
"""

from __future__ import annotations

import itertools
import json
import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, FilePath, ValidationError, field_validator

from amend.errors import InputError

NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")  # a git ref component DVC accepts


class GridError(InputError):
    """A grid file or a grid flag that is not what the grid expects."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Explicit(_Strict):
    name: str
    set: dict[str, Any] = {}
    folds: list[str] | None = None  # None: the grid's
    seeds: list[int] | None = None
    targets: list[str] | None = None


class Local(_Strict):
    workers: int = Field(2, ge=1)
    memory: str = "0"  # per worker, Dask's memory_limit ("0": no limit)


class Tls(_Strict):
    """A site's certificate for the scheduler, the workers and the grid's client, on the
    file system the nodes share; only certificates that ``ca_file`` signed are let in."""

    ca_file: FilePath
    cert: FilePath
    key: FilePath

    @field_validator("key")
    @classmethod
    def _owner_only(cls, key: Path) -> Path:
        if key.stat().st_mode & 0o077:
            raise ValueError(f"{key}: others may read or change it; chmod 600 it")
        return key


class Slurm(_Strict):
    partition: str | None = None
    jobs: int = Field(2, ge=1)  # SLURM jobs, one Dask worker each
    cores: int = Field(1, ge=1)
    memory: str = "4GiB"
    walltime: str = "04:00:00"
    extra: list[str] = []  # more #SBATCH lines, e.g. "--gres=gpu:1"
    host: str | None = None  # the address workers reach the scheduler at (None: Dask's)
    tls: Tls | None = None  # None: a certificate made for each grid


class Grid(_Strict):
    name: str
    params: dict[str, list[Any]] = {}
    experiments: list[Explicit] = []
    folds: list[str] | None = None
    seeds: list[int] | None = None
    targets: list[str] = []
    into: list[str] = Field(min_length=1)  # a record the index names nowhere is an error
    key: str | None = None
    shared: list[str] = ["fold-split", "pretrain"]
    retries: int = Field(1, ge=0)
    local: Local = Local()
    slurm: Slurm = Slurm()

    @field_validator("params")
    @classmethod
    def _values(cls, params: dict[str, list[Any]]) -> dict[str, list[Any]]:
        for key, values in params.items():
            if not values:
                raise ValueError(f"{key}: expected at least one value")
        return params


class Task(_Strict):
    """One DVC experiment of the grid: ``dvc exp run -n name -S set... targets``."""

    name: str
    set: dict[str, Any]
    targets: list[str]
    fold: str | None = None
    seed: int | None = None

    def overrides(self) -> list[str]:
        """``-S`` values in DVC's (Hydra's) override syntax."""
        return [f"{k}={json.dumps(v, separators=(',', ':'))}" for k, v in self.set.items()]


def load_grid(path: Path) -> Grid:
    if not path.is_file():
        raise GridError(f"{path}: no such grid file")
    try:
        return Grid.model_validate(yaml.safe_load(path.read_text()) or {})
    except (ValidationError, yaml.YAMLError) as error:
        raise GridError(f"{path}: not a grid file: {error}") from None


def _label(key: str, value: Any) -> str:
    return f"{key.rsplit('.', 1)[-1]}{value}"


def _variants(grid: Grid) -> list[Explicit]:
    """The grid's experiments before folds and seeds: the product, then the explicit ones."""
    keys = list(grid.params)
    product = (
        [
            Explicit(
                name="-".join(_label(k, v) for k, v in zip(keys, values, strict=True)),
                set=dict(zip(keys, values, strict=True)),
            )
            for values in itertools.product(*grid.params.values())
        ]
        if keys
        else []
    )
    variants = product + list(grid.experiments)
    return variants or [Explicit(name="")]


def expand(grid: Grid, source: str = "grid") -> list[Task]:
    """Every experiment of ``grid``, named ``<name>[-<variant>][-<fold>][-s<seed>]``."""
    tasks = []
    for variant in _variants(grid):
        folds = variant.folds if variant.folds is not None else grid.folds
        seeds = variant.seeds if variant.seeds is not None else grid.seeds
        targets = variant.targets if variant.targets is not None else grid.targets
        for fold, seed in itertools.product(folds or [None], seeds or [None]):
            parts = [grid.name, variant.name, fold, None if seed is None else f"s{seed}"]
            fixed = {"folds": [fold]} if fold else {}
            fixed |= {} if seed is None else {"seed": seed}
            tasks.append(
                Task(
                    name="-".join(p for p in parts if p),
                    set={**variant.set, **fixed},
                    targets=[t.format(fold=fold) if fold else t for t in targets],
                    fold=fold,
                    seed=seed,
                )
            )
    names = [task.name for task in tasks]
    for name in names:
        if not NAME.match(name) or ".." in name:
            raise GridError(f"{source}: experiment name {name!r} is not a valid git ref name")
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise GridError(f"{source}: experiment names occur twice: {', '.join(duplicates)}")
    return tasks


def groups(grid: Grid, task: Task) -> list[str]:
    """The index groups of ``task``'s record: ``into`` with its ``{fold}``, ``{seed}`` and
    the values it sets (``{n_clusters}`` for ``cluster.n_clusters``) filled in."""
    values = {key.rsplit(".", 1)[-1]: value for key, value in task.set.items()}
    values |= {"fold": task.fold, "seed": task.seed}
    try:
        return [group.format(**values) for group in grid.into]
    except KeyError as error:
        raise GridError(f"into: {{{error.args[0]}}} is not a value {task.name} sets") from None


def _reads(stage_params: list, key: str) -> bool:
    """Whether a stage declaring ``stage_params`` (dvc.yaml) reads the param ``key``."""
    names = [p for entry in stage_params for p in ([entry] if isinstance(entry, str) else entry)]
    return any(key == p or key.startswith(f"{p}.") or p.startswith(f"{key}.") for p in names)


def shared_phases(
    grid: Grid, tasks: list[Task], dvc_yaml: Path
) -> tuple[list[list[Task]], dict[str, str]]:
    """For each stage of ``grid.shared``, in order, one task per distinct setup of it among
    ``tasks`` (the params the stage reads and those that decide which stages ``dvc.yaml``
    has, such as ``folds``), and the base of every task: the shared task of the previous
    phase whose results it starts from.

    The stages write per-sample errors that git keeps (``cache: false``), which DVC's
    run-cache does not take; so a task starts from its base's results (its ``dvc.lock`` and
    files) and DVC finds those stages unchanged."""
    stages = yaml.safe_load(dvc_yaml.read_text())["stages"]
    expanded = json.dumps([stage.get("foreach", stage.get("matrix")) for stage in stages.values()])
    structure = re.findall(r"\$\{\s*([\w.]+)\s*\}", expanded)  # what foreach/matrix expand
    phases: list[list[Task]] = []
    bases: dict[str, str] = {}
    previous: dict[str, str] = {}  # task name -> its setup in the previous phase
    for stage in grid.shared:
        if stage not in stages:
            raise GridError(f"shared: no stage {stage!r} in {dvc_yaml}")
        reads = stages[stage].get("do", stages[stage]).get("params", [])
        setups: dict[str, Task] = {}
        current: dict[str, str] = {}
        for task in tasks:
            setting = {k: v for k, v in task.set.items() if _reads([*structure, *reads], k)}
            target = f"{stage}@{task.fold}" if task.fold and "foreach" in stages[stage] else stage
            base = previous.get(task.name)  # upstream setups differ: so does this one
            key = json.dumps([target, setting, base], sort_keys=True)
            if key not in setups:
                name = f"{grid.name}-shared-{stage}-{len(setups)}"
                setups[key] = Task(name=name, set=setting, targets=[target], fold=task.fold)
                if base:
                    bases[name] = base
            current[task.name] = setups[key].name
        phases.append(list(setups.values()))
        previous = current
    bases.update(previous)
    return phases, bases
