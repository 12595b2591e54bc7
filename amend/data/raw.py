"""The ETH-UCY raw files: where they come from, how they are verified and parsed.

Content is pinned by the SHA-256 manifest ``eth_ucy.sha256`` beside this file, so the
download and a local mirror give byte-identical inputs.
"""

from __future__ import annotations

import hashlib
import shutil
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np

from amend.errors import InputError

SCENES = (
    "biwi_eth",
    "biwi_hotel",
    "crowds_zara01",
    "crowds_zara02",
    "crowds_zara03",
    "students001",
    "students003",
    "uni_examples",
)
# DESIGN §1: leave-one-scene-out folds; crowds_zara03 and uni_examples are never tested.
TEST_SCENES = {
    "eth": ("biwi_eth",),
    "hotel": ("biwi_hotel",),
    "univ": ("students001", "students003"),
    "zara1": ("crowds_zara01",),
    "zara2": ("crowds_zara02",),
}
SOURCE_COMMIT = "1031c7bd1a444273af378c1ec1dcca907ba59830"
SOURCE_URL = (
    "https://raw.githubusercontent.com/StanfordASL/Trajectron-plus-plus/"
    f"{SOURCE_COMMIT}/experiments/pedestrians/raw/raw"
)
MANIFEST = Path(__file__).with_name("eth_ucy.sha256")


class DataError(InputError):
    """A raw file is missing, corrupted or malformed."""


def manifest() -> dict[str, str]:
    """``{"all_data/biwi_eth.txt": sha256, ...}`` for the 24 pinned files."""
    entries = (line.split() for line in MANIFEST.read_text().splitlines() if line.strip())
    return {name: digest for digest, name in entries}


def split_files(fold: str, split: str) -> list[tuple[str, str]]:
    """``(scene, relative path)`` of the files that make ``split`` of ``fold``."""
    tested = TEST_SCENES[fold]
    if split == "test":
        return [(scene, f"all_data/{scene}.txt") for scene in tested]
    return [(scene, f"{split}/{scene}_{split}.txt") for scene in SCENES if scene not in tested]


def _read_source(name: str, mirror: Path | None, base_url: str) -> bytes:
    if mirror is not None:
        path = mirror / name
        if not path.is_file():
            raise DataError(
                f"{path}: missing from the data mirror (AMEND_DATA_MIRROR={mirror}); the mirror "
                "must hold all_data/, train/ and val/ as in the Trajectron++ repository"
            )
        return path.read_bytes()
    url = f"{base_url}/{name}"
    try:
        with urllib.request.urlopen(url, timeout=60) as response:
            return response.read()
    except (urllib.error.URLError, TimeoutError) as exc:
        raise DataError(
            f"{name}: cannot download {url} ({exc}); check the network or set "
            "AMEND_DATA_MIRROR to a local copy of the raw files"
        ) from None


def fetch(dest: Path, mirror: Path | None = None, base_url: str = SOURCE_URL) -> None:
    """Copy or download every manifest file into ``dest``, verified, all or nothing.

    Files are collected in a hidden staging folder beside ``dest`` and the folder is
    renamed to ``dest`` only once every checksum matched.
    """
    staging = dest.with_name(f".{dest.name}.partial")
    shutil.rmtree(staging, ignore_errors=True)
    try:
        for name, expected in manifest().items():
            content = _read_source(name, mirror, base_url)
            actual = hashlib.sha256(content).hexdigest()
            if actual != expected:
                source = mirror / name if mirror is not None else f"{base_url}/{name}"
                raise DataError(
                    f"{source}: checksum mismatch (expected sha256 {expected}, got {actual}); "
                    "the source is corrupted or not the pinned version: restore the file"
                )
            target = staging / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(content)
        shutil.rmtree(dest, ignore_errors=True)
        staging.rename(dest)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def read_tracks(path: Path) -> np.ndarray:
    """Rows ``(frame, track, x, y)`` of one raw file, float64 ``(R, 4)``.

    Every line must hold four finite numbers separated by whitespace; the error names
    the file and line otherwise.
    """
    rows = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        fields = line.split()
        if not fields:
            continue
        try:
            values = [float(field) for field in fields]
        except ValueError:
            values = []
        if len(values) != 4 or not np.all(np.isfinite(values)):
            raise DataError(
                f"{path}:{number}: expected four finite numbers 'frame track x y', got {line!r}"
            )
        rows.append(values)
    if not rows:
        raise DataError(f"{path}: no data rows")
    return np.asarray(rows, dtype=np.float64)
