"""amend.data.raw: the pinned manifest, verified all-or-nothing fetch, strict parsing."""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from amend.data.raw import DataError, fetch, manifest, read_tracks, split_files

# DESIGN §1's fold table.
TEST_SCENES = {
    "eth": ["biwi_eth"],
    "hotel": ["biwi_hotel"],
    "univ": ["students001", "students003"],
    "zara1": ["crowds_zara01"],
    "zara2": ["crowds_zara02"],
}


def _mirror_scenes(mirror: Path) -> list[str]:
    """The eight scene names, as the mirror's all_data/ folder lists them."""
    return sorted(path.stem for path in (mirror / "all_data").glob("*.txt"))


def _sha256sums(mirror: Path) -> dict[str, str]:
    """The mirror's own SHA256SUMS (``digest  ./relative/name``), independent of amend."""
    entries = (line.split() for line in (mirror / "SHA256SUMS").read_text().splitlines())
    return {name.removeprefix("./"): digest for digest, name in entries}


def _files(folder: Path) -> dict[str, str]:
    return {
        path.relative_to(folder).as_posix(): hashlib.sha256(path.read_bytes()).hexdigest()
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    }


def test_manifest_pins_the_24_mirror_files(mirror: Path) -> None:
    pinned = manifest()
    assert len(pinned) == 24  # 8 scenes x (all_data, train, val)
    assert pinned == _sha256sums(mirror)
    scenes = _mirror_scenes(mirror)
    assert len(scenes) == 8
    expected_names = {f"all_data/{s}.txt" for s in scenes}
    expected_names |= {f"{split}/{s}_{split}.txt" for s in scenes for split in ("train", "val")}
    assert set(pinned) == expected_names


def test_fetch_from_the_mirror_copies_24_verified_files(tmp_path: Path, mirror: Path) -> None:
    dest = tmp_path / "data" / "raw"
    fetch(dest, mirror)
    assert _files(dest) == _sha256sums(mirror)
    assert sorted(entry.name for entry in dest.parent.iterdir()) == ["raw"]  # no staging left


def test_fetch_replaces_an_existing_dest(tmp_path: Path, mirror: Path) -> None:
    dest = tmp_path / "raw"
    dest.mkdir()
    (dest / "stale.txt").write_text("old")
    fetch(dest, mirror)
    assert _files(dest) == _sha256sums(mirror)


def _assert_nothing_written(parent: Path, expected: list[str]) -> None:
    names = sorted(entry.name for entry in parent.iterdir())
    assert names == sorted(expected)
    assert not any(name.endswith(".partial") for name in names)


def test_missing_mirror_file_names_the_file_and_the_variable(
    tmp_path: Path, raw_copy: Path
) -> None:
    (raw_copy / "val" / "students003_val.txt").unlink()
    dest = tmp_path / "raw"
    with pytest.raises(DataError) as error:
        fetch(dest, raw_copy)
    assert "val/students003_val.txt" in str(error.value)
    assert "AMEND_DATA_MIRROR" in str(error.value)
    assert not dest.exists()
    _assert_nothing_written(tmp_path, ["mirror"])


def _corrupt(path: Path) -> None:
    content = bytearray(path.read_bytes())
    position = len(content) // 2
    content[position] = ord("7") if content[position] != ord("7") else ord("8")
    path.write_bytes(bytes(content))


def test_corrupted_byte_is_a_checksum_mismatch(tmp_path: Path, raw_copy: Path) -> None:
    _corrupt(raw_copy / "train" / "biwi_hotel_train.txt")
    dest = tmp_path / "raw"
    with pytest.raises(DataError, match="checksum mismatch") as error:
        fetch(dest, raw_copy)
    assert "train/biwi_hotel_train.txt" in str(error.value)
    assert not dest.exists()
    _assert_nothing_written(tmp_path, ["mirror"])


def test_failed_fetch_keeps_the_existing_dest(tmp_path: Path, raw_copy: Path) -> None:
    dest = tmp_path / "raw"
    dest.mkdir()
    (dest / "previous.txt").write_text("earlier good copy")
    _corrupt(raw_copy / "all_data" / "uni_examples.txt")
    with pytest.raises(DataError, match="checksum mismatch"):
        fetch(dest, raw_copy)
    assert _files(dest) == {"previous.txt": hashlib.sha256(b"earlier good copy").hexdigest()}
    _assert_nothing_written(tmp_path, ["mirror", "raw"])


def test_unreachable_source_suggests_the_mirror(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # port 9 (discard) on localhost: the connection is refused at once
    monkeypatch.setenv("no_proxy", "127.0.0.1")
    dest = tmp_path / "raw"
    with pytest.raises(DataError, match="AMEND_DATA_MIRROR") as error:
        fetch(dest, None, base_url="http://127.0.0.1:9")
    assert "http://127.0.0.1:9/" in str(error.value)
    assert not dest.exists()
    assert list(tmp_path.iterdir()) == []


def test_read_tracks_parses_four_columns(
    tracks_file: Callable[..., Path],
) -> None:
    path = tracks_file([(0, 1, 1.5, -2.25), (10, 2, 0.0, 3.0)])
    rows = read_tracks(path)
    assert rows.dtype == np.float64
    np.testing.assert_array_equal(rows, [[0, 1, 1.5, -2.25], [10, 2, 0.0, 3.0]])


def test_read_tracks_skips_blank_lines(tmp_path: Path) -> None:
    path = tmp_path / "scene.txt"
    path.write_text("0\t1\t1.0\t2.0\n\n10\t1\t1.5\t2.5\n")
    assert read_tracks(path).shape == (2, 4)


@pytest.mark.parametrize(
    ("bad_line", "line_number"),
    [
        ("10\t1\t1.5", 3),  # three fields (line 2 is blank and still counts)
        ("10\t1\t1.5\t2.0\t7", 3),  # five fields
        ("10\t1\tabc\t2.0", 3),  # non-numeric
        ("10\t1\tnan\t2.0", 3),  # NaN coordinate
        ("10\t1\t1.0\tinf", 3),  # infinite coordinate
    ],
)
def test_malformed_line_names_file_and_line(
    tmp_path: Path, bad_line: str, line_number: int
) -> None:
    path = tmp_path / "scene.txt"
    path.write_text(f"0\t1\t1.0\t2.0\n\n{bad_line}\n20\t1\t2.0\t2.0\n")
    with pytest.raises(DataError) as error:
        read_tracks(path)
    assert f"{path}:{line_number}:" in str(error.value)


def test_empty_file_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "empty.txt"
    path.write_text("\n")
    with pytest.raises(DataError, match="no data rows"):
        read_tracks(path)


@pytest.mark.parametrize("fold", sorted(TEST_SCENES))
def test_split_files_follow_the_fold_table(fold: str, mirror: Path) -> None:
    tested = TEST_SCENES[fold]
    others = [scene for scene in _mirror_scenes(mirror) if scene not in tested]
    assert split_files(fold, "test") == [(s, f"all_data/{s}.txt") for s in tested]
    assert split_files(fold, "train") == [(s, f"train/{s}_train.txt") for s in others]
    assert split_files(fold, "val") == [(s, f"val/{s}_val.txt") for s in others]
    for split in ("train", "val", "test"):
        for _, name in split_files(fold, split):
            assert (mirror / name).is_file()


def test_univ_fold_by_name() -> None:
    assert split_files("univ", "test") == [
        ("students001", "all_data/students001.txt"),
        ("students003", "all_data/students003.txt"),
    ]
    train = [scene for scene, _ in split_files("univ", "train")]
    assert "crowds_zara03" in train
    assert "uni_examples" in train
    assert "students001" not in train
    assert "students003" not in train
    assert split_files("eth", "test") == [("biwi_eth", "all_data/biwi_eth.txt")]
