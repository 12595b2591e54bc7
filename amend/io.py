"""Every file a stage reads or writes goes through one function here.

Writes are atomic: the content goes to a temporary name beside the target and is
renamed over it only when complete, so an interrupted stage never leaves a truncated
output behind.
"""

from __future__ import annotations

import json
import os
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd
import torch


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Yield a temporary path that replaces ``path`` when the block succeeds."""
    path.parent.mkdir(parents=True, exist_ok=True)
    # Not created here: the writer creates it with the usual permissions (umask).
    tmp_path = path.with_name(f".{path.name}.{uuid.uuid4().hex[:12]}.tmp")
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    finally:
        tmp_path.unlink(missing_ok=True)


def save_arrays(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Plain arrays in one ``.npz``; loadable without unpickling."""
    with atomic_path(path) as tmp, tmp.open("wb") as handle:
        np.savez(handle, **arrays)


def load_arrays(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as data:
        return {key: data[key] for key in data.files}


Errors = dict[str, tuple[torch.Tensor, torch.Tensor]]
"""Per-sample (minADE, minFDE) of each method block of a metrics file, test order."""


def save_errors(path: Path, difficulty: torch.Tensor, errors: Errors) -> None:
    """The per-sample test errors behind a metrics file, beside the samples' Kalman
    difficulty: keys ``difficulty``, ``<method>.ade`` and ``<method>.fde``."""
    arrays = {"difficulty": difficulty.numpy()}
    for method, (ade, fde) in errors.items():
        arrays.update({f"{method}.ade": ade.numpy(), f"{method}.fde": fde.numpy()})
    save_arrays(path, arrays)


def load_errors(path: Path) -> tuple[torch.Tensor, Errors]:
    """``save_errors``' difficulty and errors, as tensors."""
    arrays = {key: torch.from_numpy(value) for key, value in load_arrays(path).items()}
    methods = sorted({key.rsplit(".", 1)[0] for key in arrays if key != "difficulty"})
    if "difficulty" not in arrays or not methods:
        raise ValueError(f"{path}: expected difficulty and <method>.ade/.fde arrays")
    return arrays["difficulty"], {m: (arrays[f"{m}.ade"], arrays[f"{m}.fde"]) for m in methods}


def write_json(path: Path, payload: object) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(payload, indent=2, sort_keys=True) + "\n")


def read_json(path: Path) -> object:
    return json.loads(path.read_text())


def write_csv(path: Path, table: pd.DataFrame) -> None:
    with atomic_path(path) as tmp:
        table.to_csv(tmp, index=False)


def read_csv(path: Path) -> pd.DataFrame:
    return pd.read_csv(path)


def save_torch(path: Path, state: dict) -> None:
    """``torch.save`` through a file handle: given a path, torch names the archive's folder
    after the (temporary) file, so equal states would be other bytes at each write."""
    with atomic_path(path) as tmp, tmp.open("wb") as handle:
        torch.save(state, handle)


def save_checkpoint(path: Path, state_dict: dict, config: dict) -> None:
    """``{"state_dict", "config"}``: weights (as CPU tensors, so they load on any device)
    and the config to rebuild the model."""
    weights = {key: value.cpu() for key, value in state_dict.items()}
    save_torch(path, {"state_dict": weights, "config": config})


def load_checkpoint(path: Path) -> dict:
    """Tensors and plain values only (``weights_only=True``): nothing is unpickled. Tensors
    load on the CPU, whatever device saved them."""
    return torch.load(path, map_location="cpu", weights_only=True)
