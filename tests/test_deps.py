"""Each stage's code deps in dvc.yaml are exactly the files its script imports (its import
closure), with the config sections of its declared params and the backbones it builds;
a change of code then re-runs exactly the stages that run it."""

from __future__ import annotations

import ast
import re
import shutil
from pathlib import Path

import pytest
import yaml
from dvc.repo import Repo

from amend.config.core import Top

CODE = ("amend/", "stages/")


def _imports(path: Path) -> set[str]:
    """Dotted names the module imports when it runs (not those under TYPE_CHECKING)."""
    tree = ast.parse(path.read_text())
    skipped = {
        id(node)
        for block in ast.walk(tree)
        if isinstance(block, ast.If) and "TYPE_CHECKING" in ast.unparse(block.test)
        for stmt in block.body
        for node in ast.walk(stmt)
    }
    names: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names |= {f"{node.module}.{alias.name}" for alias in node.names}
    return names


def _file(root: Path, name: str) -> Path | None:
    parts = Path(*name.split("."))
    for candidate in (root / parts.with_suffix(".py"), root / parts / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def closure(root: Path, *modules: str) -> set[str]:
    """The project files (relative paths) that running ``modules`` executes or reads: each
    imported module, its packages' ``__init__.py``, and any file beside a module that the
    module names as a string constant (``eth_ucy.sha256``)."""
    seen: set[str] = set()
    todo = list(modules)
    while todo:
        name = todo.pop()
        parts = name.split(".")
        for i in range(1, len(parts) + 1):
            path = _file(root, ".".join(parts[:i]))
            if path is None or str(path.relative_to(root)) in seen:
                continue
            seen.add(str(path.relative_to(root)))
            todo += [n for n in _imports(path) if n.split(".")[0] in ("amend", "stages")]
            for node in ast.walk(ast.parse(path.read_text())):
                value = node.value if isinstance(node, ast.Constant) else None
                named = isinstance(value, str) and re.fullmatch(r"[\w.-]+\.\w+", value)
                if named and (path.parent / value).is_file():
                    seen.add(str((path.parent / value).relative_to(root)))
    return seen


def expected_code(root: Path, stage) -> set[str]:
    """Its script's closure, with the dynamic imports its params name: the config module of
    each declared section, and ``amend/models/<name>.py`` of each backbone it builds (a
    declared ``backbones.<name>``) or loads (the pipeline's backbone, when it reads a
    pretrained or expert checkpoint)."""
    script = stage.cmd.split()[2]  # python -m stages.<script>
    declared = [key for dep in stage.deps if hasattr(dep, "params") for key in dep.params]
    modules = [script]
    modules += [f"amend.config.{k.split('.')[0]}" for k in declared if k not in Top.model_fields]
    built = {key.split(".")[1] for key in declared if key.startswith("backbones.")}
    if any(dep.def_path.startswith(("models/pretrain/", "models/experts/")) for dep in stage.deps):
        built.add(yaml.safe_load((root / "params.yaml").read_text())["backbone"]["name"])
    modules += [f"amend.models.{name}" for name in built]
    return closure(root, *modules)


@pytest.fixture(scope="module")
def stages(repo: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    """{name: (stage, its expected code)} of every stage of dvc.yaml, Table IV's included
    (params.yaml with ``beyond.folds: [univ]``, in a DVC project of its own)."""
    root = tmp_path_factory.mktemp("deps")
    Repo.init(str(root), no_scm=True)
    shutil.copy2(repo / "dvc.yaml", root / "dvc.yaml")
    params = yaml.safe_load((repo / "params.yaml").read_text())
    params["beyond"]["folds"] = ["univ"]
    (root / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    found = Repo(str(root)).index.stages
    return {stage.name: (stage, expected_code(repo, stage)) for stage in found}


def _code_deps(stage) -> set[str]:
    return {dep.def_path for dep in stage.deps if dep.def_path.startswith(CODE)}


def test_every_stage_definition_is_checked(stages: dict) -> None:
    defined = set(yaml.safe_load((Path(__file__).parents[1] / "dvc.yaml").read_text())["stages"])
    assert {name.split("@")[0] for name in stages} == defined


def test_code_deps_are_the_import_closure(stages: dict) -> None:
    """Nothing a stage runs is missing from its deps; a file it does not run is there only
    because a sibling of the same ``foreach``/``matrix`` definition, which shares its deps
    list, runs it (``baseline``: contrastive builds on ewta.py, the CVAE does not)."""
    for name, (stage, expected) in stages.items():
        definition = name.split("@")[0]
        shared = set().union(*(e for n, (_, e) in stages.items() if n.split("@")[0] == definition))
        declared = _code_deps(stage)
        assert not expected - declared, f"{name}: missing {sorted(expected - declared)}"
        extra = declared - expected
        assert extra <= shared, f"{name}: runs none of {sorted(extra - shared)}"
