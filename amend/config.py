"""The typed, validated view of ``params.yaml``.

Every section forbids unknown keys and checks types and ranges, so a typo in a
``dvc exp run -S`` override stops a stage before any work, with a message that names
the key and what it accepts.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from amend.errors import InputError

FOLDS = ("eth", "hotel", "univ", "zara1", "zara2")
Fold = Literal["eth", "hotel", "univ", "zara1", "zara2"]


class ConfigError(InputError):
    """``params.yaml`` (or an override of it) is not a valid configuration."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class DataConfig(_Section):
    """DESIGN §1: samples, neighbours, states and normalisation."""

    min_history: int = Field(2, ge=2, le=8)  # observed points a train/val sample needs
    radius_m: float = Field(3.0, gt=0)  # attention radius for neighbours
    derivative: Literal["backward", "central"] = "backward"  # central = legacy, leaks
    rotate_heading: bool = True  # AMEND's heading normalisation
    heading_min_speed_mps: float = Field(0.1, ge=0)  # slower agents stay unrotated
    augment_rotation_deg: int = Field(15, ge=0, le=180)  # training-time; 0 = off


class BackboneConfig(_Section):
    """DESIGN §4: which backbone (by registry name) and its free sizes."""

    name: Literal["ewta", "trajectron_cvae", "contrastive", "fend"] = "ewta"
    n_hypotheses: int = Field(20, ge=1)
    dropout: float = Field(0.25, ge=0, lt=1)


class TrainConfig(_Section):
    """The one training loop (DESIGN §4), shared by the backbone, experts and router."""

    max_steps: int = Field(18000, ge=1)  # budget in optimiser steps, whatever the fold size
    batch_size: int = Field(256, ge=1)
    lr: float = Field(1e-3, gt=0)
    lr_decay: float = Field(0.99975, gt=0, le=1)  # per iteration, no floor
    clip_value: float = Field(1.0, gt=0)  # element-wise gradient clipping
    ewta_patience: int = Field(2, ge=1)  # plateau epochs before n *= 0.8
    stop_patience: int = Field(10, ge=1)  # plateau epochs at n = 1 before stopping
    eval_batch_size: int = Field(4096, ge=1)
    # where the loop trains and predicts: auto = CUDA when a device is there (results on
    # the CPU do not depend on this setting); bf16: autocast to bfloat16 on CUDA only
    device: Literal["auto", "cpu", "cuda"] = "auto"
    bf16: bool = False


class ClusterConfig(_Section):
    """DESIGN §5.2."""

    basis: Literal["latent", "trajectory"] = "latent"
    n_clusters: int = Field(3, ge=1)
    n_init: int = Field(10, ge=1)


class ExpertConfig(_Section):
    """DESIGN §5.3 (paper eq. 1)."""

    alpha: float = Field(0.5, ge=0, le=1)
    init: Literal["scratch", "pretrained"] = "scratch"


class RouteConfig(_Section):
    """Which selection is the headline AMEND row (DESIGN §5.6)."""

    method: Literal["router", "cluster"] = "router"


TrainOverrides = dict[str, float | int]  # keys of the train section and their new values


def _check_train_overrides(overrides: TrainOverrides, prefix: str) -> None:
    """Validate changes to the train section; errors name ``prefix``.<key>."""
    try:
        TrainConfig(**overrides)
    except ValidationError as exc:
        raise ValueError(
            "; ".join(_describe(e, TrainConfig, prefix) for e in exc.errors())
        ) from None


Baseline = Literal["trajectron", "contrastive"]
BASELINE_BACKBONES: dict[str, str] = {"trajectron": "trajectron_cvae", "contrastive": "contrastive"}


class BaselinesConfig(_Section):
    """DESIGN §7: the Table I rows besides EWTA and AMEND, one ``baseline@`` stage each.

    train: per method, the keys of the ``train`` section it changes (its own schedule);
    every listed method needs an entry, ``{}`` for none.
    """

    methods: list[Baseline] = Field(
        default_factory=lambda: ["trajectron", "contrastive"], min_length=1
    )
    train: dict[Baseline, TrainOverrides] = Field(
        default_factory=lambda: {"trajectron": {"lr_decay": 0.9999}, "contrastive": {}}
    )

    @model_validator(mode="after")
    def _train_entries_are_train_keys(self) -> BaselinesConfig:
        for method in self.methods:
            if method not in self.train:
                raise ValueError(
                    f"baselines.train.{method}: missing; give {{}} to keep the train section"
                )
        for method, overrides in self.train.items():
            _check_train_overrides(overrides, f"baselines.train.{method}")
        return self


class FendConfig(_Section):
    """DESIGN §7: FEND, re-implemented on ETH-UCY (stages fend-autoencoder, fend-classes,
    fend). ``train`` and ``autoencoder_train`` change keys of the train section."""

    granularities: list[int] = Field(default_factory=lambda: [20, 50, 100], min_length=1)
    n_init: int = Field(3, ge=1)  # K-means restarts per granularity
    autoencoder_samples: int = Field(8192, ge=1)  # seeded random train and val subsets
    epochs: int = Field(25, ge=1)
    train: TrainOverrides = Field(default_factory=lambda: {"lr": 3e-3, "lr_decay": 0.9999})
    autoencoder_train: TrainOverrides = Field(
        default_factory=lambda: {"max_steps": 600, "stop_patience": 2}
    )

    @model_validator(mode="after")
    def _valid(self) -> FendConfig:
        if min(self.granularities) < 2:
            raise ValueError(
                f"fend.granularities: each needs >= 2 classes, got {self.granularities}"
            )
        _check_train_overrides(self.train, "fend.train")
        _check_train_overrides(self.autoencoder_train, "fend.autoencoder_train")
        return self


class WeightedConfig(_Section):
    """Table IV a: EWTA trained with per-sample loss weights 1 + β × the training sample's
    Kalman-difficulty percentile (0 easiest, 1 hardest); β chosen on validation."""

    betas: list[float] = Field(default_factory=lambda: [1.0, 3.0], min_length=1)

    @model_validator(mode="after")
    def _non_negative(self) -> WeightedConfig:
        if min(self.betas) < 0:
            raise ValueError(f"beyond.weighted.betas: each must be >= 0, got {self.betas}")
        return self


class EnsembleConfig(_Section):
    """Table IV b: the C experts' pooled C × K hypotheses reduced to K by K-means on their
    endpoints (``iterations`` Lloyd steps)."""

    iterations: int = Field(10, ge=1)


class DistillConfig(_Section):
    """Table IV c: one backbone trained from scratch, as the backbone is, on EWTA's loss
    plus ``weight`` × its coverage of the ensemble's K hypotheses."""

    weight: float = Field(1.0, ge=0)


class SoftRouterConfig(_Section):
    """Table IV d: the router trained on soft targets softmax(−minFDE_c / τ) over the
    experts, τ (metres) chosen on validation."""

    temperatures_m: list[float] = Field(default_factory=lambda: [0.1, 0.5], min_length=1)

    @model_validator(mode="after")
    def _positive(self) -> SoftRouterConfig:
        if min(self.temperatures_m) <= 0:
            raise ValueError(
                f"beyond.soft_router.temperatures_m: each must be > 0, got {self.temperatures_m}"
            )
        return self


class BeyondConfig(_Section):
    """Table IV: long-tail methods beyond the paper and the router diagnostics, run on
    ``folds`` only (a subset of the top-level ``folds``; [] = none, the paper's DAG)."""

    folds: list[Fold] = []
    weighted: WeightedConfig = WeightedConfig()
    ensemble: EnsembleConfig = EnsembleConfig()
    distill: DistillConfig = DistillConfig()
    soft_router: SoftRouterConfig = SoftRouterConfig()


class TrackingConfig(_Section):
    experiment: str = Field("amend", min_length=1)


class Params(_Section):
    folds: list[Fold] = Field(default_factory=lambda: list(FOLDS), min_length=1)
    seed: int = Field(0, ge=0)
    data: DataConfig = DataConfig()
    backbone: BackboneConfig = BackboneConfig()
    train: TrainConfig = TrainConfig()
    cluster: ClusterConfig = ClusterConfig()
    expert: ExpertConfig = ExpertConfig()
    route: RouteConfig = RouteConfig()
    baselines: BaselinesConfig = BaselinesConfig()
    fend: FendConfig = FendConfig()
    beyond: BeyondConfig = BeyondConfig()
    tracking: TrackingConfig = TrackingConfig()

    @model_validator(mode="after")
    def _beyond_folds_are_folds(self) -> Params:
        if extra := [fold for fold in self.beyond.folds if fold not in self.folds]:
            raise ValueError(f"beyond.folds: {extra} not in folds {self.folds}")
        return self


def _allowed_keys(loc: tuple, model: type[BaseModel]) -> list[str]:
    for part in loc[:-1]:
        annotation = model.model_fields[part].annotation
        if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
            return []
        model = annotation
    return sorted(model.model_fields)


def _describe(error: dict, model: type[BaseModel] | None = None, prefix: str = "") -> str:
    """One line naming the key (``prefix`` before the error's location) and the problem."""
    loc = tuple(error["loc"])
    key = ".".join(str(part) for part in (prefix, *loc) if part != "")
    if error["type"] == "extra_forbidden":
        allowed = ", ".join(_allowed_keys(loc, model or Params))
        return f"{key}: unknown key; allowed keys here: {allowed}"
    if error["type"] == "value_error":  # a validator's own message names its keys
        return str(error["ctx"]["error"])
    return f"{key}: {error['msg']} (got {error['input']!r})"


def parse_params(raw: object, source: str = "params") -> Params:
    """Validate a parsed params mapping; raise ConfigError naming every bad key."""
    try:
        return Params.model_validate(raw if raw is not None else {})
    except ValidationError as exc:
        lines = "\n  ".join(_describe(error) for error in exc.errors())
        raise ConfigError(f"{source}: invalid parameters:\n  {lines}") from None


def load_params(path: Path) -> Params:
    return parse_params(yaml.safe_load(path.read_text()), source=str(path))


def train_with(train: TrainConfig, overrides: TrainOverrides) -> TrainConfig:
    """The train section with a schedule's changes (validated when params were loaded)."""
    return train.model_copy(update=overrides)


def flatten(params: Params, *sections: str) -> dict[str, object]:
    """``{"section.key": value}`` of the named sections (every one when none), for MLflow."""
    flat: dict[str, object] = {}
    for key, value in params.model_dump().items():
        if sections and key not in sections:
            continue
        if isinstance(value, dict):
            flat.update({f"{key}.{sub}": item for sub, item in value.items()})
        else:
            flat[key] = value
    return flat
