"""train.device: the loop on the CPU or a CUDA device; checkpoints load anywhere."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest
import torch

from amend import kernels
from amend.config.backbone import BackboneConfig
from amend.config.train import TrainConfig
from amend.errors import InputError
from amend.io import load_checkpoint, save_checkpoint
from amend.models.registry import build_backbone
from amend.train import evaluate, fit, resolve_device, trajectory_validation

REFERENCE = Path(__file__).parent / "data" / "cpu_reference.json"
NO_CUDA = "no CUDA device (torch.cuda.is_available() is False): the CUDA path is not run"
cuda = pytest.mark.skipif(not torch.cuda.is_available(), reason=NO_CUDA)


def tiny_training(data, device: str, bf16: bool = False) -> tuple[dict, torch.Tensor, torch.Tensor]:
    """Three steps of EWTA on hotel's test split (augmented), then its per-sample errors."""
    torch.manual_seed(0)
    torch.set_num_threads(2)
    model = build_backbone(BackboneConfig())
    cfg = TrainConfig(max_steps=3, batch_size=256, device=device, bf16=bf16)
    validate = trajectory_validation(data, 4096)
    result = fit(model, data, cfg, validate=validate, seed=0, n_start=model.n_start, augment_deg=15)
    model.load_state_dict(result.state_dict)
    return result.state_dict, *evaluate(model, data, 4096)


def digest(state: dict, ade: torch.Tensor, fde: torch.Tensor) -> str:
    hashed = hashlib.sha256()
    for key, value in state.items():
        hashed.update(key.encode())
        hashed.update(value.numpy().tobytes())
    hashed.update(ade.numpy().tobytes())
    hashed.update(fde.numpy().tobytes())
    return hashed.hexdigest()


def test_auto_is_the_cpu_without_cuda_and_cuda_without_one_is_an_error():
    expected = "cuda" if torch.cuda.is_available() else "cpu"
    assert resolve_device("auto").type == expected
    assert resolve_device("cpu") == torch.device("cpu")
    if not torch.cuda.is_available():
        with pytest.raises(InputError, match="train.device: cuda, but torch finds no CUDA"):
            resolve_device("cuda")


def test_cpu_training_is_bit_identical_to_the_committed_reference(hotel):
    """On any CPU with AVX2, whatever its model: torch's kernels are pinned to AVX2
    (amend/kernels.py), so only another torch version or a CPU without AVX2 may differ."""
    reference = json.loads(REFERENCE.read_text())
    state, ade, fde = tiny_training(hotel, "cpu")
    assert all(value.device.type == "cpu" for value in state.values())
    if torch.__version__ != reference["torch"]:
        pytest.skip(f"reference made with torch {reference['torch']}, this is {torch.__version__}")
    if kernels.setting() != "pinned":
        pytest.skip("torch's kernels are not pinned here (no AVX2, or AMEND_KERNELS=native)")
    assert digest(state, ade, fde) == reference["digest"], f"made on {reference['cpu']}"
    auto = tiny_training(hotel, "auto") if not torch.cuda.is_available() else None
    assert auto is None or digest(*auto) == reference["digest"]


def test_a_checkpoint_loads_as_cpu_tensors(tmp_path):
    device = resolve_device("auto")
    save_checkpoint(tmp_path / "m.pt", {"w": torch.ones(2, device=device)}, {"name": "x"})
    loaded = load_checkpoint(tmp_path / "m.pt")
    assert loaded["state_dict"]["w"].device.type == "cpu" and loaded["config"] == {"name": "x"}


@cuda
def test_training_on_cuda_keeps_the_model_there_and_returns_cpu_weights(hotel):
    state, ade, fde = tiny_training(hotel, "cuda")
    assert all(value.device.type == "cpu" for value in state.values())
    assert ade.device.type == "cpu" and torch.isfinite(fde).all()
    cpu_state, _, cpu_fde = tiny_training(hotel, "cpu")
    assert abs(fde.mean() - cpu_fde.mean()) < 0.05 * cpu_fde.mean()  # same training, other kernels


@cuda
def test_bf16_autocast_trains_on_cuda(hotel):
    _, _, fde = tiny_training(hotel, "cuda", bf16=True)
    assert torch.isfinite(fde).all()
