"""Table IV d: a router trained on soft targets from the experts' errors, selected by the
error of the experts it picks rather than by agreement with noisy ``c_best`` labels."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import torch
from torch import nn

from amend.data.batches import Batch
from amend.moe.router import Router, route_scores
from amend.train import FitResult, Validate, fit

if TYPE_CHECKING:
    from amend.config.stage import StageParams


def soft_targets(fde: torch.Tensor, temperature_m: float) -> torch.Tensor:
    """(N, C) target probabilities softmax(−minFDE_c / τ): experts within τ metres of the
    best share the sample, a clear winner takes it."""
    return torch.softmax(-fde / temperature_m, dim=1)


def routed(errors: torch.Tensor, chosen: torch.Tensor) -> torch.Tensor:
    """(N,) the chosen expert's error, from every expert's (N, C)."""
    return errors.gather(1, chosen[:, None])[:, 0]


def routed_validation(
    val: Batch, ade: torch.Tensor, fde: torch.Tensor, batch_size: int
) -> Validate:
    """The mean minADE + minFDE of the experts the router picks on validation (every
    expert's val errors (N, C) given): val_score, what routing should lower."""

    def validate(router: nn.Module) -> dict[str, float]:
        chosen = route_scores(router, val, batch_size).argmax(1)
        a, f = routed(ade, chosen).mean().item(), routed(fde, chosen).mean().item()
        return {"val_ade": a, "val_fde": f, "val_score": a + f}

    return validate


def train_soft_router(
    encoder: nn.Module,
    train: Batch,
    val: Batch,
    ranking: dict[str, torch.Tensor],
    params: StageParams,
    temperature_m: float,
    **fit_options,
) -> tuple[Router, FitResult]:
    """A router from the pretrained ``encoder`` trained on the soft targets of the training
    experts' minFDE (``ranking``: rank's ``train_fde``, ``val_ade``, ``val_fde``), its
    epoch chosen by the validation error of the experts it picks; holds the best weights."""
    router = Router(encoder, params.cluster.n_clusters)
    labelled = dataclasses.replace(train, label=soft_targets(ranking["train_fde"], temperature_m))
    size = params.train.eval_batch_size
    result = fit(
        router,
        labelled,
        params.train,
        validate=routed_validation(val, ranking["val_ade"], ranking["val_fde"], size),
        seed=params.seed,
        n_start=1,  # no hypotheses: only the stopping rule of the schedule applies
        **fit_options,
    )
    router.load_state_dict(result.state_dict)
    return router, result
