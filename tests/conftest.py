"""Shared fixtures: the real ETH-UCY mirror, a writable copy of it, tiny hand-made raw files."""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterable
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
RAW_SPLITS = ("all_data", "train", "val")


@pytest.fixture(scope="session")
def repo() -> Path:
    """The project root (the folder holding ``params.yaml`` and ``dvc.yaml``)."""
    return REPO


@pytest.fixture(scope="session")
def mirror() -> Path:
    """The read-only ETH-UCY mirror: $AMEND_DATA_MIRROR, else <repo>/../shared/data/eth_ucy.

    Missing data is a failure, not a skip: a suite that silently skips every data test
    would report green on a machine that cannot reproduce anything.
    """
    configured = os.environ.get("AMEND_DATA_MIRROR")
    path = Path(configured) if configured else REPO.parent / "shared" / "data" / "eth_ucy"
    if not all((path / split).is_dir() for split in RAW_SPLITS):
        pytest.fail(
            f"ETH-UCY data mirror not found at {path} (needs all_data/, train/, val/): "
            "set AMEND_DATA_MIRROR to a local copy of the Trajectron++ raw files",
            pytrace=False,
        )
    return path.resolve()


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
