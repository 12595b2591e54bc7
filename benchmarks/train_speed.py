"""Training and inference samples/s of a backbone at batch 256 on real fold data.

    python benchmarks/train_speed.py --data data/folds/eth [--threads 1 2] [--parallel 2 3]
        [--parallel-threads 1] [--backbone ewta|trajectron|contrastive|fend|all ...]
        [--device cpu|cuda] [--bf16] [--profile] [--kernels REPEATS]

Needs ``dvc repro fold-split@eth`` first. Data are in-memory tensors on the device (moved
once, as in the training loop); the figures include augmentation and the optimiser step.
``--device cuda --backbone all`` gives every model's samples/s on a GPU (``--bf16``: under
bfloat16 autocast, as ``train.bf16``); side-by-side trainings (``--parallel``, each on
``--parallel-threads`` threads) are measured on the CPU only. OMP_WAIT_POLICY=PASSIVE in the
environment measures OpenMP's threads waiting asleep, as a crowded grid's stages do.
``--profile`` prints the torch profiler's operators by their own time in each training.
``--kernels N`` measures under torch's kernels pinned to AVX2 (amend/kernels.py) and under
the CPU's own, each in a fresh process, N repeats alternating, and prints the ratios.
"""

from __future__ import annotations

from amend.kernels import PINNED, SWITCH, setting  # first: pins torch's kernels

# isort: split
import argparse
import contextlib
import json
import multiprocessing
import os
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import torch

from amend.config.backbone import BackboneConfig
from amend.config.params import load_params
from amend.config.train import TrainConfig
from amend.data.batches import augment, load_split
from amend.models.registry import build_backbone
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
    entry,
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
    model = build_backbone(BackboneConfig(name=name), entry).to(where)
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


def parallel_speed(data, name: str, entry, processes: int, threads: int, n_batches: int) -> float:
    """Total train samples/s of ``processes`` ``threads``-thread trainings side by side."""
    context = multiprocessing.get_context("spawn")
    job = partial(train_speed, data, name, entry, threads)
    with ProcessPoolExecutor(processes, mp_context=context) as pool:
        return sum(pool.map(job, [n_batches] * processes))


def inference_speed(
    data, name: str, entry, threads: int, batch_size: int, device: str = "cpu"
) -> float:
    torch.set_num_threads(threads)
    where = resolve_device(device)
    model = build_backbone(BackboneConfig(name=name), entry).to(where)
    data = data.to(where)
    predict(model, data.select(slice(0, batch_size)), batch_size)  # warm-up
    _synchronize(where)
    start = time.perf_counter()
    predict(model, data, batch_size)
    _synchronize(where)
    return len(data) / (time.perf_counter() - start)


def measure(args: argparse.Namespace) -> list[dict]:
    """Print and return the figures of every backbone and thread count of ``args``."""
    torch.set_flush_denormal(True)  # before the thread pool starts, as the stages
    labels = load_params(Path("params.yaml")).backbones.root
    names = list(labels) if args.backbone == ["all"] else args.backbone
    train = load_split(args.data / "train.npz")
    test = load_split(args.data / "val.npz")
    device = resolve_device(args.device)
    where = torch.cuda.get_device_name() if device.type == "cuda" else "cpu"
    print(
        f"{args.data}: {len(train)} train / {len(test)} val, torch {torch.__version__}, "
        f"{where}, {setting()} kernels"
    )
    results = []
    for name in names:
        entry = labels[name]
        print(
            f"{name} | threads | train samples/s (B=256) | best-of-20 samples/s (B=256) | (B=4096)"
        )
        for threads in args.threads:
            with _profiled(args.profile) as profile:
                trained = train_speed(
                    train, name, entry, threads, args.batches, 256, args.device, args.bf16
                )
            if profile is not None:
                print(profile.key_averages().table(sort_by="self_cpu_time_total", row_limit=20))
            small = inference_speed(test, name, entry, threads, 256, args.device)
            large = inference_speed(test, name, entry, threads, 4096, args.device)
            print(f"{name} | {threads:7d} | {trained:23.0f} | {small:28.0f} | {large:8.0f}")
            results.append({"backbone": name, "threads": threads, "train": trained,
                            "best_of_20_b256": small, "best_of_20_b4096": large})  # fmt: skip
        if device.type == "cpu":
            print(
                f"{name} | {args.parallel_threads}-thread trainings side by side "
                f"(OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY', 'unset')}) "
                "| total train samples/s"
            )
            for processes in args.parallel:
                total = parallel_speed(
                    train, name, entry, processes, args.parallel_threads, args.batches
                )
                print(f"{name} | {processes:36d} | {total:21.0f}")
    return results


def compare_kernels(argv: list[str], repeats: int) -> None:
    """The same measurements under pinned and native kernels, each in a fresh process
    (the pin is set before torch loads), the two alternating repeat by repeat; then the
    median of each figure and the ratio pinned / native."""
    runs: dict[str, list[list[dict]]] = {"pinned": [], "native": []}
    for _ in range(repeats):
        for choice in runs:
            env = {k: v for k, v in os.environ.items() if k not in PINNED}
            env[SWITCH] = choice
            child = [sys.executable, __file__, *argv, "--json", "--parallel"]
            out = subprocess.run(child, env=env, check=True, capture_output=True, text=True)
            runs[choice].append(json.loads(out.stdout.splitlines()[-1]))
    print(f"{repeats} repeats of each, alternating; medians; ratio = pinned / native")
    print("backbone | threads | figure | pinned | native | ratio")
    for i, row in enumerate(runs["pinned"][0]):
        for figure in ("train", "best_of_20_b256", "best_of_20_b4096"):
            median = {c: statistics.median(r[i][figure] for r in runs[c]) for c in runs}
            print(
                f"{row['backbone']} | {row['threads']} | {figure} | {median['pinned']:.0f} | "
                f"{median['native']:.0f} | {median['pinned'] / median['native']:.3f}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", type=Path, default=Path("data/folds/eth"))
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--parallel", type=int, nargs="*", default=[2, 3])
    parser.add_argument("--parallel-threads", type=int, default=1, help="threads of each")
    parser.add_argument("--batches", type=int, default=60)
    parser.add_argument("--backbone", nargs="+", default=["ewta"], help="backbones' names or all")
    parser.add_argument("--device", default="cpu", choices=["cpu", "cuda"])
    parser.add_argument("--bf16", action="store_true", help="bfloat16 autocast in training")
    parser.add_argument("--profile", action="store_true", help="operators' times in training")
    parser.add_argument("--kernels", type=int, metavar="REPEATS", help="pinned against native")
    parser.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.kernels:
        argv = sys.argv[1:]
        at = argv.index("--kernels")
        compare_kernels(argv[:at] + argv[at + 2 :], args.kernels)
        return
    results = measure(args)
    if args.json:
        print(json.dumps(results))


if __name__ == "__main__":
    main()
