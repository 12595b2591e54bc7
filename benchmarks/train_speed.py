"""Training and inference samples/s of a backbone at batch 256 on real fold data.

    python benchmarks/train_speed.py --data data/folds/eth [--threads 1 2] [--parallel 2 3]
        [--backbone ewta|trajectron_cvae|contrastive|fend]

Needs ``dvc repro fold-split@eth`` first. Data are in-memory tensors, as in the
training loop; the figures include augmentation and the optimiser step.
"""

from __future__ import annotations

import argparse
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import torch

from amend.config import BackboneConfig, TrainConfig
from amend.data.batches import augment, load_split
from amend.models.registry import build_backbone
from amend.train import predict


def train_speed(data, name: str, threads: int, n_batches: int, batch_size: int = 256) -> float:
    torch.set_flush_denormal(True)  # as the stages (stages.common.seed_everything)
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    model = build_backbone(BackboneConfig(name=name))
    model.train()
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    generator = torch.Generator().manual_seed(0)
    chunks = [data.select(slice(i * batch_size, (i + 1) * batch_size)) for i in range(n_batches)]
    start = time.perf_counter()
    for batch in chunks:
        loss = model.loss(augment(batch, 15, generator), 20).mean()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_value_(model.parameters(), TrainConfig().clip_value)
        optimizer.step()
    return n_batches * batch_size / (time.perf_counter() - start)


def parallel_speed(data, name: str, processes: int, n_batches: int) -> float:
    """Total train samples/s of ``processes`` single-thread trainings side by side."""
    context = multiprocessing.get_context("spawn")
    job = partial(train_speed, data, name, 1)
    with ProcessPoolExecutor(processes, mp_context=context) as pool:
        return sum(pool.map(job, [n_batches] * processes))


def inference_speed(data, name: str, threads: int, batch_size: int) -> float:
    torch.set_num_threads(threads)
    model = build_backbone(BackboneConfig(name=name))
    predict(model, data.select(slice(0, batch_size)), batch_size)  # warm-up
    start = time.perf_counter()
    predict(model, data, batch_size)
    return len(data) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, default=Path("data/folds/eth"))
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--parallel", type=int, nargs="*", default=[2, 3])
    parser.add_argument("--batches", type=int, default=60)
    parser.add_argument("--backbone", default="ewta", help="a backbone.name")
    args = parser.parse_args()
    torch.set_flush_denormal(True)  # before the thread pool starts, as the stages
    name = BackboneConfig(name=args.backbone).name
    train = load_split(args.data / "train.npz")
    test = load_split(args.data / "val.npz")
    print(f"{name} on {args.data}: {len(train)} train / {len(test)} val, torch {torch.__version__}")
    print("threads | train samples/s (B=256) | inference best-of-20 samples/s (B=256) | (B=4096)")
    for threads in args.threads:
        trained = train_speed(train, name, threads, args.batches)
        small = inference_speed(test, name, threads, 256)
        large = inference_speed(test, name, threads, 4096)
        print(f"{threads:7d} | {trained:23.0f} | {small:39.0f} | {large:8.0f}")
    print("single-thread trainings side by side | total train samples/s (B=256)")
    for processes in args.parallel:
        total = parallel_speed(train, name, processes, args.batches)
        print(f"{processes:36d} | {total:29.0f}")


if __name__ == "__main__":
    main()
