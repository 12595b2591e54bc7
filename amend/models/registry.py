"""``backbone.name`` -> the model of ``amend/models/<name>.py``, imported by name, so a stage
loads the code of the backbones it runs and no other; AMEND only sees the Backbone
interface.

A backbone module holds its class as ``MODEL`` and its own settings as ``Settings``, whose
values are its entry in params.yaml's ``backbones`` (besides ``label``, the tables' name).
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Mapping
from pathlib import Path
from types import ModuleType
from typing import Protocol

import torch
from pydantic import BaseModel
from torch import nn

from amend.config.backbone import BackboneConfig
from amend.config.core import ConfigError, validate
from amend.data.batches import Batch
from amend.io import load_checkpoint


class Backbone(Protocol):
    encoder: nn.Module

    def encode(self, batch: Batch) -> torch.Tensor: ...  # (B, 64) latent
    def feature(self, batch: Batch) -> torch.Tensor: ...  # (B, 232)
    def predict(self, batch: Batch) -> torch.Tensor: ...  # (B, K, T_pred, 2) world, m
    def loss(self, batch: Batch, n: int) -> torch.Tensor: ...  # (B,) per-sample loss


def backbone_module(name: str) -> ModuleType:
    """``amend.models.<name>``; a ConfigError when it is no backbone module."""
    module = f"amend.models.{name}"
    if not name.isidentifier() or importlib.util.find_spec(module) is None:
        raise ConfigError(f"backbone {name!r}: no amend/models/{name}.py")
    loaded = importlib.import_module(module)
    if not hasattr(loaded, "MODEL"):
        raise ConfigError(f"backbone {name!r}: amend/models/{name}.py defines no MODEL")
    return loaded


def backbone_settings(name: str, entry: Mapping[str, object] | None = None) -> BaseModel:
    """Backbone ``name``'s ``Settings`` from its ``backbones`` entry (defaults if None)."""
    own = {k: v for k, v in dict(entry or {}).items() if k != "label"}
    return validate(backbone_module(name).Settings, own, f"backbones.{name}", "params")


def build_backbone(cfg: BackboneConfig, entry: Mapping[str, object] | None = None) -> nn.Module:
    """Backbone ``cfg.name`` with its ``backbones`` entry (defaults if None)."""
    return backbone_module(cfg.name).MODEL(cfg, backbone_settings(cfg.name, entry))


def backbone_config(cfg: BackboneConfig, settings: BaseModel) -> dict:
    """What a backbone's checkpoint stores to be rebuilt: its section and its settings."""
    return {"backbone": cfg.model_dump(), "settings": settings.model_dump()}


def load_backbone(path: Path) -> nn.Module:
    """A backbone rebuilt from its checkpoint's config and weights."""
    checkpoint = load_checkpoint(path)
    config = checkpoint["config"]
    model = build_backbone(BackboneConfig(**config["backbone"]), config["settings"])
    model.load_state_dict(checkpoint["state_dict"])
    return model
