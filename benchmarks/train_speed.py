"""Training and inference samples/s of a backbone at batch 256 on real fold data.

    python benchmarks/train_speed.py --data data/folds/eth [--threads 1 2] [--parallel 2 3]
        [--backbone ewta|trajectron_cvae|contrastive|fend|all ...] [--device cpu|cuda] [--bf16]
        [--profile]

Needs ``dvc repro fold-split@eth`` first. Data are in-memory tensors on the device (moved
once, as in the training loop); the figures include augmentation and the optimiser step.
``--device cuda --backbone all`` gives every model's samples/s on a GPU (``--bf16``: under
bfloat16 autocast, as ``train.bf16``); side-by-side trainings are measured on the CPU only.
``--profile`` prints the torch profiler's operators by their own time in each training.
"""

from __future__ import annotations

import argparse
import contextlib
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import torch

from amend.config import BackboneConfig, TrainConfig
from amend.data.batches import augment, load_split
from amend.models.registry import BACKBONES, build_backbone
from amend.train import predict, resolve_device


def _synchronize(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize()


def _profiled(enabled: bool):
    """The torch profiler over the CPU's operators, or nothing."""
    if not enabled:
        return contextlib.nullcontext()
    return torch.profiler.profile(activities=[torch.profiler.ProfilerActivity.CPU])


def train_speed(
    data,
    name: str,
    threads: int,
    n_batches: int,
    batch_size: int = 256,
    device: str = "cpu",
    bf16: bool = False,
) -> float:
    torch.set_flush_denormal(True)  # as the stages (stages.common.seed_everything)
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    where = resolve_device(device)
    model = build_backbone(BackboneConfig(name=name)).to(where)
    data = data.to(where)
    model.train()
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    generator = torch.Generator().manual_seed(0)
    chunks = [data.select(slice(i * batch_size, (i + 1) * batch_size)) for i in range(n_batches)]
    _synchronize(where)
    start = time.perf_counter()
    for batch in chunks:
        with torch.autocast(where.type, dtype=torch.bfloat16, enabled=bf16):
            loss = model.loss(augment(batch, 15, generator), 20).float().mean()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_value_(model.parameters(), TrainConfig().clip_value)
        optimizer.step()
    _synchronize(where)
    return n_batches * batch_size / (time.perf_counter() - start)


def parallel_speed(data, name: str, processes: int, n_batches: int) -> float:
    """Total train samples/s of ``processes`` single-thread trainings side by side."""
    context = multiprocessing.get_context("spawn")
    job = partial(train_speed, data, name, 1)
    with ProcessPoolExecutor(processes, mp_context=context) as pool:
        return sum(pool.map(job, [n_batches] * processes))


def inference_speed(data, name: str, threads: int, batch_size: int, device: str = "cpu") -> float:
    torch.set_num_threads(threads)
    where = resolve_device(device)
    model = build_backbone(BackboneConfig(name=name)).to(where)
    data = data.to(where)
    predict(model, data.select(slice(0, batch_size)), batch_size)  # warm-up
    _synchronize(where)
    start = time.perf_counter()
    predict(model, data, batch_size)
    _synchronize(where)
    return len(data) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, default=Path("data/folds/eth"))
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--parallel", type=int, nargs="*", default=[2, 3])
    parser.add_argument("--batches", type=int, default=60)
    parser.add_argument("--backbone", nargs="+", default=["ewta"], help="backbone.names or all")
    parser.add_argument("--device", default="cpu", choices=["cpu", "cuda"])
    parser.add_argument("--bf16", action="store_true", help="bfloat16 autocast in training")
    parser.add_argument("--profile", action="store_true", help="operators' times in training")
    args = parser.parse_args()
    torch.set_flush_denormal(True)  # before the thread pool starts, as the stages
    names = list(BACKBONES) if args.backbone == ["all"] else args.backbone
    train = load_split(args.data / "train.npz")
    test = load_split(args.data / "val.npz")
    device = resolve_device(args.device)
    where = torch.cuda.get_device_name() if device.type == "cuda" else "cpu"
    print(f"{args.data}: {len(train)} train / {len(test)} val, torch {torch.__version__}, {where}")
    for name in (BackboneConfig(name=n).name for n in names):
        print(
            f"{name} | threads | train samples/s (B=256) | best-of-20 samples/s (B=256) | (B=4096)"
        )
        for threads in args.threads:
            with _profiled(args.profile) as profile:
                trained = train_speed(
                    train, name, threads, args.batches, 256, args.device, args.bf16
                )
            if profile is not None:
                print(profile.key_averages().table(sort_by="self_cpu_time_total", row_limit=20))
            small = inference_speed(test, name, threads, 256, args.device)
            large = inference_speed(test, name, threads, 4096, args.device)
            print(f"{name} | {threads:7d} | {trained:23.0f} | {small:28.0f} | {large:8.0f}")
        if device.type == "cpu":
            print(f"{name} | single-thread trainings side by side | total train samples/s")
            for processes in args.parallel:
                total = parallel_speed(train, name, processes, args.batches)
                print(f"{name} | {processes:36d} | {total:21.0f}")


if __name__ == "__main__":
    main()
