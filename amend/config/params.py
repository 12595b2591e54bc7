"""The whole of ``params.yaml`` at once, for the tools that handle a configuration as a
whole (a grid's experiments, an experiment's record); a stage reads only its own
params (``amend.config.stage``)."""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import model_validator

from amend.config.backbone import BackboneConfig
from amend.config.backbones import BackbonesConfig
from amend.config.baselines import BaselinesConfig
from amend.config.beyond import BeyondConfig
from amend.config.cluster import ClusterConfig
from amend.config.core import Top, validate
from amend.config.data import DataConfig
from amend.config.expert import ExpertConfig
from amend.config.fend import FendConfig
from amend.config.route import RouteConfig
from amend.config.tracking import TrackingConfig
from amend.config.train import TrainConfig


class Params(Top):
    data: DataConfig = DataConfig()
    backbone: BackboneConfig = BackboneConfig()
    backbones: BackbonesConfig
    train: TrainConfig = TrainConfig()
    cluster: ClusterConfig = ClusterConfig()
    expert: ExpertConfig = ExpertConfig()
    route: RouteConfig = RouteConfig()
    baselines: BaselinesConfig = BaselinesConfig()
    fend: FendConfig = FendConfig()
    beyond: BeyondConfig = BeyondConfig()
    tracking: TrackingConfig = TrackingConfig()

    @model_validator(mode="after")
    def _names_agree(self) -> Params:
        if extra := [fold for fold in self.beyond.folds if fold not in self.folds]:
            raise ValueError(f"beyond.folds: {extra} not in folds {self.folds}")
        names = self.backbones.root
        for key, name in [("backbone.name", self.backbone.name)] + [
            ("baselines.methods", method) for method in self.baselines.methods
        ]:
            if name not in names:
                raise ValueError(f"{key}: {name!r} is not a key of backbones {list(names)}")
        return self


def parse_params(raw: object, source: str = "params") -> Params:
    """Validate a parsed params mapping; raise ConfigError naming every bad key."""
    return validate(Params, raw, "", source)


def load_params(path: Path) -> Params:
    return parse_params(yaml.safe_load(path.read_text()), source=str(path))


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
