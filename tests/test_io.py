"""amend.io: atomic writes and plain (unpickled) round trips."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch

from amend.io import (
    atomic_path,
    load_arrays,
    load_checkpoint,
    load_errors,
    read_csv,
    read_json,
    save_arrays,
    save_checkpoint,
    save_errors,
    write_csv,
    write_json,
)


def test_arrays_round_trip(tmp_path: Path) -> None:
    arrays = {
        "x": np.arange(12, dtype=np.float32).reshape(3, 2, 2),
        "first": np.array([0, 3, 6], dtype=np.int64),
        "mask": np.array([[True, False], [False, True]]),
    }
    path = tmp_path / "sub" / "split.npz"  # the parent folder is created
    save_arrays(path, arrays)
    loaded = load_arrays(path)
    assert set(loaded) == set(arrays)
    for key, value in arrays.items():
        assert loaded[key].dtype == value.dtype
        np.testing.assert_array_equal(loaded[key], value)


def test_equal_checkpoints_are_equal_bytes_whatever_their_names(tmp_path: Path) -> None:
    # DVC compares outputs by their bytes: the same weights written twice (each through a
    # temporary name of its own) must be the same file, or every later stage re-runs
    weights = {"w": torch.arange(6.0).reshape(2, 3), "b": torch.zeros(3)}
    paths = [tmp_path / "a.pt", tmp_path / "sub" / "b.pt"]
    for path in paths:
        save_checkpoint(path, weights, {"name": "x"})
    assert paths[0].read_bytes() == paths[1].read_bytes()
    loaded = load_checkpoint(paths[1])
    assert loaded["config"] == {"name": "x"}
    assert torch.equal(loaded["state_dict"]["w"], weights["w"])


def test_object_arrays_are_never_unpickled(tmp_path: Path) -> None:
    # np.savez pickles object arrays; load_arrays uses allow_pickle=False, so the file
    # can be written but must refuse to load (no code runs from a data file).
    path = tmp_path / "objects.npz"
    save_arrays(path, {"bad": np.array([{"a": 1}, None], dtype=object)})
    with pytest.raises(ValueError, match="allow_pickle"):
        load_arrays(path)


def test_json_round_trip(tmp_path: Path) -> None:
    payload = {"b": [1, 2.5, None], "a": {"nested": "text"}}
    path = tmp_path / "metrics.json"
    write_json(path, payload)
    assert read_json(path) == payload
    text = path.read_text()
    assert text.endswith("\n")
    assert text.index('"a"') < text.index('"b"')  # sorted keys: stable diffs in git


def test_csv_round_trip(tmp_path: Path) -> None:
    table = pd.DataFrame({"scene": ["biwi_eth", "biwi_hotel"], "frame": [3, 4]})
    path = tmp_path / "index.csv"
    write_csv(path, table)
    pd.testing.assert_frame_equal(read_csv(path), table)


def _leftovers(folder: Path, keep: str) -> list[str]:
    return sorted(entry.name for entry in folder.iterdir() if entry.name != keep)


def test_failed_block_keeps_the_previous_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    path = tmp_path / "out.json"
    write_json(path, {"version": 1})
    with pytest.raises(RuntimeError, match="interrupted"), atomic_path(path) as tmp:
        tmp.write_text('{"version": 2, "trunc')
        raise RuntimeError("interrupted")
    assert read_json(path) == {"version": 1}
    assert _leftovers(tmp_path, "out.json") == []


class _Unwritable:
    """Fails when numpy converts it to an array, i.e. in the middle of ``np.savez``."""

    def __array__(self, *args: object, **kwargs: object) -> np.ndarray:
        raise RuntimeError("disk full")


def test_failed_array_write_keeps_the_previous_arrays(tmp_path: Path) -> None:
    path = tmp_path / "split.npz"
    save_arrays(path, {"x": np.ones(3)})
    with pytest.raises(RuntimeError, match="disk full"):
        # "x" is already inside the new zip when the second array fails
        save_arrays(path, {"x": np.zeros(3), "broken": _Unwritable()})  # type: ignore[dict-item]
    np.testing.assert_array_equal(load_arrays(path)["x"], np.ones(3))
    assert _leftovers(tmp_path, "split.npz") == []


def test_failed_first_write_creates_nothing(tmp_path: Path) -> None:
    path = tmp_path / "new.json"
    with pytest.raises(RuntimeError), atomic_path(path):
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []


def test_successful_block_replaces_the_file(tmp_path: Path) -> None:
    path = tmp_path / "out.json"
    write_json(path, {"version": 1})
    write_json(path, {"version": 2})
    assert read_json(path) == {"version": 2}
    assert _leftovers(tmp_path, "out.json") == []


def test_atomic_write_gets_the_permissions_of_a_plain_write(tmp_path: Path) -> None:
    # An atomic write should be indistinguishable from open(path, "w"): mode 0o666 minus
    # the umask. tempfile.mkstemp creates 0o600, which os.replace keeps, so outputs
    # become unreadable to the group (shared DVC caches, other users of the machine).
    plain = tmp_path / "plain.json"
    plain.write_text("{}\n")
    atomic = tmp_path / "atomic.json"
    write_json(atomic, {})
    assert stat.S_IMODE(os.stat(atomic).st_mode) == stat.S_IMODE(os.stat(plain).st_mode)


def test_errors_round_trip_and_a_file_without_errors_is_rejected(tmp_path: Path) -> None:
    difficulty = torch.tensor([0.5, 2.0, 1.0])
    errors = {"amend_router": (torch.tensor([0.1, 0.2, 0.3]), torch.tensor([0.2, 0.4, 0.6]))}
    save_errors(tmp_path / "amend.npz", difficulty, errors)
    loaded_difficulty, loaded = load_errors(tmp_path / "amend.npz")
    assert torch.equal(loaded_difficulty, difficulty)
    assert set(loaded) == {"amend_router"}
    pairs = zip(loaded["amend_router"], errors["amend_router"], strict=True)
    assert all(torch.equal(a, b) for a, b in pairs)
    save_arrays(tmp_path / "other.npz", {"difficulty": difficulty.numpy()})
    with pytest.raises(ValueError, match=r"other.npz: expected difficulty and <method>.ade"):
        load_errors(tmp_path / "other.npz")
