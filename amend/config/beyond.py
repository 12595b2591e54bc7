"""Section ``beyond``: Table IV's long-tail methods beyond the paper and the router
diagnostics (docs/beyond.md)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from amend.config.core import Fold, Section


class WeightedConfig(Section):
    """Table IV a: EWTA trained with per-sample loss weights of one ``form``, its grid's
    value chosen on validation (0, where a grid has it, is plain EWTA with the same seed:
    the stage takes the pretrained backbone for it):

    - percentile: 1 + β × the training sample's Kalman-difficulty percentile (``betas``);
    - top: 1 + ``boost`` on the hardest q % of the training split by Kalman difficulty
      (``top_percents``);
    - focal: the model's own current error, each sample's EWTA loss × (its loss / the
      batch's mean)^γ, the factor detached (``gammas``): online hard-example mining.
    """

    form: Literal["percentile", "top", "focal"] = "percentile"
    betas: list[float] = Field(default_factory=lambda: [0.0, 1.0, 3.0, 10.0, 30.0], min_length=1)
    top_percents: list[float] = Field(
        default_factory=lambda: [1.0, 3.0, 5.0, 10.0, 20.0], min_length=1
    )
    boost: float = Field(3.0, ge=0)
    gammas: list[float] = Field(
        default_factory=lambda: [0.0, 0.5, 1.0, 2.0, 4.0, 8.0], min_length=1
    )

    @model_validator(mode="after")
    def _ranges(self) -> WeightedConfig:
        for key, low in (("betas", 0), ("gammas", 0)):
            if min(getattr(self, key)) < low:
                raise ValueError(
                    f"beyond.weighted.{key}: each must be >= 0, got {getattr(self, key)}"
                )
        if not all(0 < q <= 100 for q in self.top_percents):
            raise ValueError(
                f"beyond.weighted.top_percents: each in (0, 100], got {self.top_percents}"
            )
        return self

    def grid(self) -> list[float]:
        """The values the stage trains one model for: the grid of ``form``."""
        return {"percentile": self.betas, "top": self.top_percents, "focal": self.gammas}[self.form]


class EnsembleConfig(Section):
    """Table IV b: the C experts' pooled C × K hypotheses reduced to K by K-means on their
    endpoints (``iterations`` Lloyd steps)."""

    iterations: int = Field(10, ge=1)


class SeedEnsembleConfig(Section):
    """Table IV's seed ensemble: the backbone of ``members`` seeds (the run's seed, then the
    next ones), their pooled hypotheses reduced to K as the experts' are: AMEND's oracle
    without routing, and a teacher of ``distill``."""

    members: int = Field(3, ge=2)


Student = Literal["ensemble", "seed_ensemble", "weighted"]


class DistillConfig(Section):
    """Table IV c: one backbone trained from scratch, as the backbone is, on EWTA's loss
    plus ``weight`` × its coverage of a teacher's K hypotheses; one student per entry of
    ``students``: ``ensemble`` (the experts' ensemble teaches), ``seed_ensemble`` (the seed
    ensemble teaches), ``weighted`` (the experts' ensemble teaches a student trained with
    the loss weights ``weighted`` chose on validation)."""

    weight: float = Field(1.0, ge=0)
    students: list[Student] = Field(
        default_factory=lambda: ["ensemble", "seed_ensemble", "weighted"], min_length=1
    )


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
    seed_ensemble: SeedEnsembleConfig = SeedEnsembleConfig()
    distill: DistillConfig = DistillConfig()
    soft_router: SoftRouterConfig = SoftRouterConfig()

    @model_validator(mode="after")
    def _distillable(self) -> BeyondConfig:
        if self.weighted.form == "focal" and "weighted" in self.distill.students:
            raise ValueError(
                "beyond.distill.students: the weighted student needs loss weights, which "
                "beyond.weighted.form focal has none of; drop it or choose another form"
            )
        return self


SECTION = BeyondConfig
