"""Section ``baselines`` (DESIGN §7): the Table I rows besides EWTA, AMEND and FEND, one
``baseline@<fold>-<name>`` stage each, by backbone name."""

from __future__ import annotations

from pydantic import Field, model_validator

from amend.config.core import Section
from amend.config.train import TrainOverrides, check_overrides


class BaselinesConfig(Section):
    """methods: backbone names (keys of backbones); train: per method, the keys of the
    ``train`` section it changes (its own schedule), ``{}`` for none."""

    methods: list[str] = Field(default_factory=lambda: ["trajectron", "contrastive"], min_length=1)
    train: dict[str, TrainOverrides] = Field(
        default_factory=lambda: {
            "trajectron": {"lr_decay": 0.9999, "eval_batch_size": 256},
            "contrastive": {},
        }
    )

    @model_validator(mode="after")
    def _train_entries_are_train_keys(self) -> BaselinesConfig:
        for method in self.methods:
            if method not in self.train:
                raise ValueError(
                    f"baselines.train.{method}: missing; give {{}} to keep the train section"
                )
        for method, overrides in self.train.items():
            check_overrides(overrides, f"baselines.train.{method}")
        return self


SECTION = BaselinesConfig
