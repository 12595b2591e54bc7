"""Section ``fend`` (DESIGN §7): FEND, re-implemented on ETH-UCY."""

from __future__ import annotations

from pydantic import Field, model_validator

from amend.config.core import Section
from amend.config.train import TrainOverrides, check_overrides


class FendConfig(Section):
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
        check_overrides(self.train, "fend.train")
        check_overrides(self.autoencoder_train, "fend.autoencoder_train")
        return self


SECTION = FendConfig
