"""Shared fixtures: the real ETH-UCY mirror, a writable copy of it, tiny hand-made raw files."""

from __future__ import annotations

import amend  # noqa: F401  first: pins torch's CPU kernels before any test loads torch

# isort: split
import os
import shutil
from collections.abc import Callable, Iterable
from pathlib import Path

import pytest

pytest_plugins = ["tests.pipeline"]  # the reproduced project, shared by several modules

REPO = Path(__file__).resolve().parents[1]
RAW_SPLITS = ("all_data", "train", "val")


@pytest.fixture(scope="session")
def repo() -> Path:
    """The project root (the folder holding ``params.yaml`` and ``dvc.yaml``)."""
    return REPO


@pytest.fixture(scope="session")
def mirror() -> Path:
    """The read-only ETH-UCY files: $AMEND_DATA_MIRROR, else <repo>/../shared/data/eth_ucy,
    else the ``data/raw`` that ``make reproduce`` fetched.

    Missing data is a failure, not a skip: a suite that silently skips every data test
    would report green on a machine that cannot reproduce anything.
    """
    configured = os.environ.get("AMEND_DATA_MIRROR")
    candidates = (
        [Path(configured)]
        if configured
        else [REPO.parent / "shared/data/eth_ucy", REPO / "data/raw"]
    )
    for path in candidates:
        if all((path / split).is_dir() for split in RAW_SPLITS):
            return path.resolve()
    pytest.fail(
        f"ETH-UCY data not found at {' or '.join(map(str, candidates))} (needs all_data/, "
        "train/, val/): set AMEND_DATA_MIRROR to a local copy of the Trajectron++ raw files, "
        "or run `make reproduce` first to download them",
        pytrace=False,
    )


@pytest.fixture
def raw_copy(tmp_path: Path, mirror: Path) -> Path:
    """A writable copy of the mirror's layout (all_data/, train/, val/) to corrupt in tests."""
    copy = tmp_path / "mirror"
    for split in RAW_SPLITS:
        shutil.copytree(mirror / split, copy / split)
    return copy


Row = tuple[float, float, float, float]


def format_rows(rows: Iterable[Row]) -> str:
    """Lines ``frame<TAB>track<TAB>x<TAB>y`` as in the ETH-UCY files."""
    return "".join(f"{f:g}\t{t:g}\t{x!r}\t{y!r}\n" for f, t, x, y in rows)


@pytest.fixture
def tracks_file(tmp_path: Path) -> Callable[..., Path]:
    """Write hand-made rows ``(frame, track, x, y)`` to a raw file in tmp_path."""

    def write(rows: Iterable[Row], name: str = "scene.txt") -> Path:
        path = tmp_path / name
        path.write_text(format_rows(rows))
        return path

    return write


@pytest.fixture(scope="session")
def hotel(mirror: Path, tmp_path_factory: pytest.TempPathFactory):
    """A real split (hotel test, 1197 samples) built from the mirror, as a Batch."""
    from amend.config.data import DataConfig
    from amend.data import T_HIST
    from amend.data.batches import load_split
    from amend.data.folds import build_split
    from amend.data.raw import split_files
    from amend.io import save_arrays

    files = [(scene, mirror / name) for scene, name in split_files("hotel", "test")]
    path = tmp_path_factory.mktemp("hotel") / "test.npz"
    save_arrays(path, build_split(files, DataConfig(), T_HIST))
    return load_split(path)
