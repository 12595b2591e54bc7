"""The one training loop, shared by the backbone, the experts and the router.

EWTA schedule (paper, Implementation Details): n starts at K and is multiplied by 0.8
(floor, at least 1) whenever the validation score stops improving for
``ewta_patience`` epochs; at n = 1 training goes on until ``stop_patience`` epochs
without improvement or the budget of ``max_steps`` optimiser steps (whole epochs,
rounded up). A budget in steps rather than epochs gives every fold the same number of
updates and the same final learning rate under the per-step decay, whatever its size.
The checkpoint with the best validation score is kept (``Validate``: minADE + minFDE for
trajectory models, the error rate for the router); the test split is never looked at.

An interrupted training resumes: with a ``checkpoints`` directory, the whole training
state (weights, optimiser, schedule, random streams, history) is saved there after every
epoch, under a fingerprint of everything the training starts from, and a later call with
the same start continues after the last saved epoch, with the same result as a run that
was never interrupted. The file is removed when the training ends.
"""

from __future__ import annotations

import copy
import hashlib
import logging
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path

import torch
from torch import nn
from tqdm import tqdm

from amend.config.train import TrainConfig
from amend.data.batches import Batch, augment, batches
from amend.errors import InputError
from amend.io import load_checkpoint, save_torch
from amend.metrics import min_ade_fde

log = logging.getLogger(__name__)

Validate = Callable[[nn.Module], dict[str, float]]
"""Validation metrics of a model; ``fit`` keeps the epoch with the lowest ``val_score``."""


@dataclass(frozen=True)
class Epoch:
    """What one epoch reports to the caller's callback (MLflow, DVC plots)."""

    epoch: int
    loss: float
    n: int  # EWTA's n during this epoch
    lr: float
    seconds: float
    val: dict[str, float]  # the Validate result, val_score included

    def row(self) -> dict[str, float]:
        """One flat record: epoch, loss, n, lr, seconds and the validation metrics."""
        fixed = {k: v for k, v in vars(self).items() if k != "val"}
        return {**fixed, **self.val}


@dataclass(frozen=True)
class FitResult:
    state_dict: dict[str, torch.Tensor]  # the best epoch's weights
    best_epoch: int
    history: list[Epoch]


def next_n(n: int) -> int:
    """EWTA's decay: n * 0.8, floored, at least 1."""
    return max(1, int(n * 0.8))


def resolve_device(name: str) -> torch.device:
    """``train.device`` as a torch device: ``auto`` is CUDA when a device is there."""
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda" and not torch.cuda.is_available():
        raise InputError("train.device: cuda, but torch finds no CUDA device; use auto or cpu")
    return torch.device(name)


def infer(
    model: nn.Module, forward: Callable[[Batch], torch.Tensor], data: Batch, batch_size: int
) -> torch.Tensor:
    """``forward`` (a method of ``model``) over a whole split in batches, eval mode, no grad,
    on the model's device (the split moved there once); the result on the CPU."""
    model.eval()
    data = data.to(next(model.parameters()).device)
    with torch.no_grad():
        return torch.cat([forward(batch) for batch in batches(data, batch_size)]).cpu()


def predict(model: nn.Module, data: Batch, batch_size: int) -> torch.Tensor:
    """(N, K, T_pred, 2) world-frame predictions of a whole split, in eval mode."""
    return infer(model, model.predict, data, batch_size)


def evaluate(model: nn.Module, data: Batch, batch_size: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-sample (minADE, minFDE) of a split, metres."""
    return min_ade_fde(predict(model, data, batch_size), data.future)


def trajectory_validation(
    val: Batch, batch_size: int, weights: torch.Tensor | None = None
) -> Validate:
    """Mean minADE and minFDE of the validation split; val_score = their sum.

    weights: per-sample weights of the mean (an expert's eq. 1 weights), plain mean if None.
    A stochastic model (the CVAE) draws the same random numbers at every validation, so
    epochs are compared on the same noise; the training's random stream is left as it was.
    """

    def mean(values: torch.Tensor) -> float:
        if weights is None:
            return values.mean().item()
        return ((values * weights).sum() / weights.sum()).item()

    def validate(model: nn.Module) -> dict[str, float]:
        with torch.random.fork_rng():
            torch.manual_seed(0)
            ade, fde = (mean(v) for v in evaluate(model, val, batch_size))
        return {"val_ade": ade, "val_fde": fde, "val_score": ade + fde}

    return validate


def loss_validation(val: Batch, batch_size: int) -> Validate:
    """The model's own mean loss on the validation split (n = 1): val_score = val_loss."""

    def validate(model: nn.Module) -> dict[str, float]:
        loss = infer(model, lambda batch: model.loss(batch, 1), val, batch_size).mean().item()
        return {"val_loss": loss, "val_score": loss}

    return validate


def _shuffled(
    train: Batch, batch_size: int, generator: torch.Generator, augment_deg: int
) -> Iterator[tuple[Batch, torch.Tensor]]:
    """Full shuffled batches (the incomplete last one dropped) with their sample indices."""
    order = torch.randperm(len(train), generator=generator).to(train.first.device)
    for start in range(0, len(train) - batch_size + 1, batch_size):
        index = order[start : start + batch_size]
        yield augment(train.select(index), augment_deg, generator), index


def _train_epoch(
    model: nn.Module,
    steps: Iterator[tuple[Batch, torch.Tensor]],
    optimizer: torch.optim.Optimizer,
    scheduler: torch.optim.lr_scheduler.LRScheduler,
    cfg: TrainConfig,
    n: int,
    weights: torch.Tensor | None,
    progress: tqdm,
) -> float:
    model.train()
    total, count = 0.0, 0
    device = next(model.parameters()).device
    bf16 = cfg.bf16 and device.type == "cuda"
    for batch, index in steps:
        with torch.autocast(device.type, dtype=torch.bfloat16, enabled=bf16):
            per_sample = model.loss(batch, n).float()  # (B,)
        if weights is not None:
            per_sample = per_sample * weights[index]  # paper eq. 1
        loss = per_sample.mean()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_value_(model.parameters(), cfg.clip_value)
        optimizer.step()
        scheduler.step()  # per-iteration exponential decay (DESIGN §4)
        total, count = total + loss.item(), count + 1
        progress.set_postfix(loss=f"{loss.item():.3f}", n=n, refresh=False)
        progress.update()
    return total / max(count, 1)


@dataclass
class _Progress:
    """The loop's state after the epochs of ``history``: EWTA's n and the best epoch so far."""

    n: int
    best_state: dict[str, torch.Tensor]
    best_score: float = float("inf")
    best_epoch: int = 0
    stale: int = 0
    history: list[Epoch] = field(default_factory=list)

    def record(self, epoch: Epoch, model: nn.Module, cfg: TrainConfig, plateau: bool) -> bool:
        """Add the epoch; keep its weights if best; EWTA's plateau rule (if ``plateau``)
        updates n. True when the stopping rule ends the training."""
        self.history.append(epoch)
        if epoch.val["val_score"] < self.best_score:
            self.best_score, self.best_epoch, self.stale = epoch.val["val_score"], epoch.epoch, 0
            self.best_state = copy.deepcopy(model.state_dict())
            return False
        self.stale += 1
        if self.n > 1 and self.stale >= cfg.ewta_patience and plateau:
            self.n, self.stale = next_n(self.n), 0
            return False
        return self.n == 1 and self.stale >= cfg.stop_patience


def _fingerprint(model: nn.Module, train: Batch, weights: torch.Tensor | None, **settings) -> str:
    """sha256 of the initial weights, the training split, the loss weights and ``settings``."""
    digest = hashlib.sha256(repr(sorted(settings.items())).encode())
    tensors = [*model.state_dict().values(), *vars(train).values()]
    if weights is not None:
        tensors.append(weights)
    for tensor in tensors:
        digest.update(tensor.detach().cpu().contiguous().numpy().tobytes())
    return digest.hexdigest()[:16]


def fit(
    model: nn.Module,
    train: Batch,
    cfg: TrainConfig,
    *,
    validate: Validate,
    seed: int,
    n_start: int,
    augment_deg: int = 0,
    weights: torch.Tensor | None = None,
    n_schedule: Callable[[int], int] | None = None,
    epoch_start: Callable[[int], None] | None = None,
    on_epoch: Callable[[Epoch], None] | None = None,
    checkpoints: Path | None = None,
) -> FitResult:
    """Train ``model`` with EWTA from n = ``n_start``; return the best validation weights.

    ``model.loss(batch, n)`` gives per-sample losses (a model without hypotheses ignores n;
    n_start = 1 then only leaves the stopping rule). weights: optional (N_train,)
    per-sample loss weights; a weight-0 sample has no effect. n_schedule: n as a function
    of the epoch (from 1), replacing the plateau rule (FEND). epoch_start: called with the
    epoch before it trains. checkpoints: the directory of resumable training states (see
    the module's docstring); a resumed training first passes its saved epochs to
    ``on_epoch``. The validation split is not in the fingerprint: it must come with its
    training split, and ``epoch_start``'s state is the caller's, so the two exclude
    each other.
    """
    if checkpoints is not None and epoch_start is not None:
        raise ValueError("fit: checkpoints cannot resume the caller's epoch_start state")
    per_epoch = len(train) // cfg.batch_size
    if per_epoch == 0:
        raise ValueError(f"{len(train)} training samples make no batch of {cfg.batch_size}")
    torch.manual_seed(seed)  # dropout
    generator = torch.Generator().manual_seed(seed)  # order and augmentation, on the CPU
    device = resolve_device(cfg.device)
    model.to(device)
    train = train.to(device)  # once, not per batch
    weights = None if weights is None else weights.to(device)
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    scheduler = torch.optim.lr_scheduler.ExponentialLR(optimizer, gamma=cfg.lr_decay)
    progress = _Progress(n_start, copy.deepcopy(model.state_dict()))
    path = None
    if checkpoints is not None:
        # the device is left out: a training may go on on another device
        settings = {"cfg": cfg.model_dump(exclude={"device"}), "seed": seed, "n_start": n_start}
        settings |= {"augment_deg": augment_deg, "n_schedule": n_schedule is not None}
        path = checkpoints / f"{_fingerprint(model, train, weights, **settings)}.pt"
    if path is not None and path.exists():
        state = load_checkpoint(path)
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        scheduler.load_state_dict(state["scheduler"])
        generator.set_state(state["generator"])
        torch.set_rng_state(state["rng"])
        history = [Epoch(**epoch) for epoch in state["progress"].pop("history")]
        progress = _Progress(**state["progress"], history=history)
        log.info("resuming %s after epoch %d", path, len(history))
        if on_epoch is not None:
            for record in history:
                on_epoch(record)
    for epoch in range(len(progress.history) + 1, math.ceil(cfg.max_steps / per_epoch) + 1):
        start = time.perf_counter()
        if n_schedule is not None:
            progress.n = n_schedule(epoch)
        if epoch_start is not None:
            epoch_start(epoch)
        n, lr = progress.n, optimizer.param_groups[0]["lr"]
        with tqdm(total=per_epoch, desc=f"epoch {epoch}", leave=False, mininterval=1) as bar:
            steps = _shuffled(train, cfg.batch_size, generator, augment_deg)
            loss = _train_epoch(model, steps, optimizer, scheduler, cfg, n, weights, bar)
            val = validate(model)
            bar.set_postfix(loss=f"{loss:.3f}", n=n, **{k: f"{v:.3f}" for k, v in val.items()})
        record = Epoch(epoch, loss, n, lr, time.perf_counter() - start, val)
        stop = progress.record(record, model, cfg, plateau=n_schedule is None)
        if path is not None and not stop:
            _save(path, model, optimizer, scheduler, generator, progress)
        if on_epoch is not None:
            on_epoch(record)
        if stop:
            break
    if path is not None:
        path.unlink(missing_ok=True)
    best = {key: value.cpu() for key, value in progress.best_state.items()}
    return FitResult(best, progress.best_epoch, progress.history)


def _save(
    path: Path,
    model: nn.Module,
    optimizer: torch.optim.Optimizer,
    scheduler: torch.optim.lr_scheduler.LRScheduler,
    generator: torch.Generator,
    progress: _Progress,
) -> None:
    """Everything ``fit`` needs to go on after ``progress.history``, written atomically."""
    state = {
        "model": model.state_dict(),
        "optimizer": optimizer.state_dict(),
        "scheduler": scheduler.state_dict(),
        "generator": generator.get_state(),
        "rng": torch.get_rng_state(),
        "progress": {**vars(progress), "history": [asdict(e) for e in progress.history]},
    }
    save_torch(path, state)
