"""Section ``beyond``: Table IV's long-tail methods beyond the paper and the router
diagnostics (docs/beyond.md)."""

from __future__ import annotations

from pydantic import Field, model_validator

from amend.config.core import Fold, Section


class WeightedConfig(Section):
    """Table IV a: EWTA trained with per-sample loss weights 1 + β × the training sample's
    Kalman-difficulty percentile (0 easiest, 1 hardest); β chosen on validation."""

    betas: list[float] = Field(default_factory=lambda: [1.0, 3.0], min_length=1)

    @model_validator(mode="after")
    def _non_negative(self) -> WeightedConfig:
        if min(self.betas) < 0:
            raise ValueError(f"beyond.weighted.betas: each must be >= 0, got {self.betas}")
        return self


class EnsembleConfig(Section):
    """Table IV b: the C experts' pooled C × K hypotheses reduced to K by K-means on their
    endpoints (``iterations`` Lloyd steps)."""

    iterations: int = Field(10, ge=1)


class DistillConfig(Section):
    """Table IV c: one backbone trained from scratch, as the backbone is, on EWTA's loss
    plus ``weight`` × its coverage of the ensemble's K hypotheses."""

    weight: float = Field(1.0, ge=0)


class SoftRouterConfig(Section):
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


class BeyondConfig(Section):
    """Table IV: long-tail methods beyond the paper and the router diagnostics, run on
    ``folds`` only (a subset of the top-level ``folds``; [] = none, the paper's DAG)."""

    folds: list[Fold] = []
    weighted: WeightedConfig = WeightedConfig()
    ensemble: EnsembleConfig = EnsembleConfig()
    distill: DistillConfig = DistillConfig()
    soft_router: SoftRouterConfig = SoftRouterConfig()


SECTION = BeyondConfig
