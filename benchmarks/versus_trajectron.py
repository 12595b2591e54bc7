"""Samples/s of the original Trajectron++ code against our backbones on one fold, same CPU.

    python benchmarks/versus_trajectron.py --trajectron-repo PATH [--fold eth] [--threads 2]
        [--steps 30] [--repeats 3] [--pickles DIR] [--out FILE.json]

PATH is a clone of github.com/StanfordASL/Trajectron-plus-plus at commit 1031c7b. It is
copied to a temporary folder and patched there for current Python and numpy (the
checkout is never written); its ``experiments/pedestrians/process_data.py`` makes the
fold's environment pickles (some minutes; ``--pickles DIR`` keeps them for the next run).
It runs in a subprocess of this interpreter, its own modules on the path, and reports JSON.

Original, with its pedestrian model (``experiments/pedestrians/models/<fold>_attention_
radius_3/config.json``, batch 256, rotation augmentation on, as its README trains it):
train samples/s of ``train.py``'s step (model, clipping, Adam, learning-rate decay) on
``--steps`` batches loaded beforehand, and with that loading (its DataLoader, no workers)
added; best-of-20 samples/s on the val split as ``evaluate.py``'s "best of 20" block
predicts (10 timesteps per call, z drawn from p(z|x) and positions drawn from the
Gaussians: ``z_mode=False, gmm_mode=False, full_dist=False``), with and without its data
preparation. Ours (``trajectron`` and ``ewta``): train samples/s at batch 256 on
``data/folds/<fold>`` (augmentation, clipping, Adam, decay, as amend.train), best-of-20
samples/s on val at B=256 and B=4096. Weights are freshly initialised on both sides.
Each figure is measured ``--repeats`` times, the sides alternating (the original's repeat,
then ours, then the original's...), so each ratio, ours ÷ original repeat by repeat,
compares neighbouring runs.
"""

from __future__ import annotations

from amend import kernels  # first: pins torch's CPU kernels (amend/kernels.py)

# isort: split
import argparse
import contextlib
import itertools
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import torch

from amend.config.backbone import BackboneConfig
from amend.config.train import TrainConfig
from amend.data.batches import Batch, augment, load_split
from amend.io import write_json
from amend.models.registry import build_backbone
from amend.train import predict

COMMIT = "1031c7b"
BATCH = 256
OURS = ("trajectron", "ewta")
# evaluate.py's "best of 20" block: z drawn from p(z|x), positions from the Gaussians.
BEST_OF_20 = {"num_samples": 20, "z_mode": False, "gmm_mode": False, "full_dist": False}
ORIGINAL = (
    "original train",
    "original train + data loading",
    "original best-of-20 (evaluate.py loop)",
    "original best-of-20 (model only)",
)
# (file, old, new): the fewest edits that let its pedestrian code run here.
PATCHES = (
    # Python 3.10 removed the ABC aliases from collections.
    (
        "trajectron/environment/data_structures.py",
        "from collections import Sequence, OrderedDict",
        "from collections import OrderedDict\nfrom collections.abc import Sequence",
    ),
    # numpy 1.24 removed np.float (scene-graph distances).
    ("trajectron/environment/scene_graph.py", "dtype=np.float)", "dtype=float)"),
    # ncls serves MultiNode only (nuScenes' robot): imported where it is used.
    ("trajectron/environment/node.py", "from ncls import NCLS\n", ""),
    (
        "trajectron/environment/node.py",
        "        self.interval_tree = NCLS(",
        "        from ncls import NCLS\n        self.interval_tree = NCLS(",
    ),
    # Only the fold asked for, train and val: the other 14 pickles are not read.
    (
        "experiments/pedestrians/process_data.py",
        "for desired_source in ['eth', 'hotel', 'univ', 'zara1', 'zara2']:",
        "for desired_source in sys.argv[1:]:",
    ),
    (
        "experiments/pedestrians/process_data.py",
        "for data_class in ['train', 'val', 'test']:",
        "for data_class in ['train', 'val']:",
    ),
)


def _config(repo: Path, fold: str) -> Path:
    """The original's pedestrian model with dynamics integration, as our CVAE integrates."""
    return repo / f"experiments/pedestrians/models/{fold}_attention_radius_3/config.json"


def check_checkout(repo: Path, fold: str) -> None:
    """Stop unless ``repo`` is a Trajectron++ checkout; warn unless it is at COMMIT."""
    needed = [repo / "trajectron/model/trajectron.py", _config(repo, fold)]
    needed.append(repo / "experiments/pedestrians/process_data.py")
    if missing := [str(path) for path in needed if not path.is_file()]:
        sys.exit(f"{repo}: not a Trajectron++ checkout (missing {', '.join(missing)})")
    head = subprocess.run(
        ["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    if not head.startswith(COMMIT):
        warnings.warn(f"{repo} is at {head or 'an unknown commit'}, not {COMMIT}", stacklevel=2)


def patched_copy(repo: Path, dest: Path) -> Path:
    """A copy of ``repo`` under ``dest`` with PATCHES applied; the checkout is untouched."""
    copy = dest / "trajectron-plus-plus"
    shutil.copytree(repo, copy, ignore=shutil.ignore_patterns(".git", "processed"))
    for name, old, new in PATCHES:
        path = copy / name
        text = path.read_text()
        if old not in text:
            sys.exit(f"{repo / name}: patch target {old!r} not found; is it at {COMMIT}?")
        path.write_text(text.replace(old, new))
    return copy


def _original_env(copy: Path, threads: int) -> dict[str, str]:
    path = os.pathsep.join(filter(None, [str(copy / "trajectron"), os.environ.get("PYTHONPATH")]))
    return {**os.environ, "PYTHONPATH": path, "OMP_NUM_THREADS": str(threads)}


def environment_pickles(copy: Path, fold: str, cache: Path | None, threads: int) -> Path:
    """The folder with ``<fold>_train.pkl`` and ``<fold>_val.pkl``, made by process_data.py."""
    names = [f"{fold}_{split}.pkl" for split in ("train", "val")]
    if cache is not None and all((cache / name).is_file() for name in names):
        return cache
    print(f"making {fold}'s environment pickles (process_data.py)...", file=sys.stderr)
    script = copy / "experiments/pedestrians"
    env = _original_env(copy, threads)
    command = [sys.executable, "process_data.py", fold]
    done = subprocess.run(command, cwd=script, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"{script / 'process_data.py'} failed:\n{done.stderr[-3000:]}")
    made = copy / "experiments/processed"
    if cache is None:
        return made
    cache.mkdir(parents=True, exist_ok=True)
    for name in names:
        shutil.copy2(made / name, cache / name)
    return cache


def start_original(copy: Path, pickles: Path, args: argparse.Namespace) -> subprocess.Popen:
    """The original's worker, a subprocess on its own module path (``original_worker``)."""
    command = [sys.executable, __file__, "--original-worker", str(copy), "--pickles", str(pickles)]
    for flag in ("fold", "threads", "steps"):
        command += [f"--{flag}", str(getattr(args, flag))]
    env = _original_env(copy, args.threads)
    pipes = {"stdin": subprocess.PIPE, "stdout": subprocess.PIPE, "text": True}
    return subprocess.Popen(command, cwd=copy / "trajectron", env=env, **pipes)


def run_original(worker: subprocess.Popen) -> dict[str, float]:
    """One repeat of the original's figures, measured by ``worker``."""
    worker.stdin.write("\n")
    worker.stdin.flush()
    line = worker.stdout.readline()
    if not line:
        sys.exit("the original's run failed (its error above)")
    return json.loads(line)


def _load_environment(path: Path, hyperparams: dict):
    """Its environment pickle with the scene graphs computed once (``--offline_scene_graph``)."""
    import dill  # the original's dependency: the pickles are dill's

    with path.open("rb") as f:
        env = dill.load(f, encoding="latin1")
    for scene in env.scenes:
        scene.calculate_scene_graph(
            env.attention_radius,
            hyperparams["edge_addition_filter"],
            hyperparams["edge_removal_filter"],
        )
    return env


def _original_model(env, hyperparams: dict):
    from model.model_registrar import ModelRegistrar
    from model.trajectron import Trajectron

    registrar = ModelRegistrar(None, "cpu")
    trajectron = Trajectron(registrar, hyperparams, None, "cpu")
    trajectron.set_environment(env)
    trajectron.set_annealing_params()
    return trajectron, registrar


def original_train(env, hyperparams: dict, steps: int) -> tuple[float, float]:
    """train.py's loop on ``steps`` preloaded batches: (train, train + loading) samples/s."""
    from model.dataset import EnvironmentDataset, collate

    lengths = {"min_history_timesteps": hyperparams["minimum_history_length"]}
    lengths["min_future_timesteps"] = hyperparams["prediction_horizon"]
    states = (hyperparams["state"], hyperparams["pred_state"])
    multipliers = (hyperparams["node_freq_mult_train"], hyperparams["scene_freq_mult_train"])
    dataset = EnvironmentDataset(env, *states, *multipliers, hyperparams, **lengths)
    dataset.augment = hyperparams["augment"]
    (node_data,) = dataset  # pedestrians only
    loader = torch.utils.data.DataLoader(node_data, BATCH, shuffle=True, collate_fn=collate)
    start = time.perf_counter()
    loaded = list(itertools.islice(loader, steps))
    load_s = time.perf_counter() - start
    trajectron, registrar = _original_model(env, hyperparams)
    # train.py's second parameter group (the map encoder's) is empty without maps
    optimizer = torch.optim.Adam(registrar.parameters(), lr=hyperparams["learning_rate"])
    decay = torch.optim.lr_scheduler.ExponentialLR(optimizer, hyperparams["learning_decay_rate"])
    start = time.perf_counter()
    for step, batch in enumerate(loaded):
        trajectron.set_curr_iter(step)
        trajectron.step_annealers(node_data.node_type)
        optimizer.zero_grad()
        trajectron.train_loss(batch, node_data.node_type).backward()
        torch.nn.utils.clip_grad_value_(registrar.parameters(), hyperparams["grad_clip"])
        optimizer.step()
        decay.step()
    train_s = time.perf_counter() - start
    return steps * BATCH / train_s, steps * BATCH / (load_s + train_s)


def original_best_of_20(env, hyperparams: dict) -> tuple[float, float]:
    """evaluate.py's best-of-20 over the split: (with its data preparation, model only)."""
    from model.dataset import get_timesteps_data

    trajectron, _ = _original_model(env, hyperparams)
    node_type = env.NodeType[0]
    model = trajectron.node_models_dict[node_type]
    spec = (node_type, trajectron.state, trajectron.pred_state, model.edge_types)
    chunks = [(s, np.arange(t, t + 10)) for s in env.scenes for t in range(0, s.timesteps, 10)]
    prepare_s = model_s = 0.0
    n_samples = 0
    for index, (scene, steps) in enumerate([chunks[0], *chunks]):  # the first: warm-up
        start = time.perf_counter()
        # evaluate.py's call: 8 observed points (min_ht=7 before the current one), 12 future
        batch = get_timesteps_data(
            env, scene, steps, *spec, 7, trajectron.max_ht, 12, 12, hyperparams
        )
        prepared = time.perf_counter()
        if batch is None:
            continue
        (first, x, _, x_st, _, neighbours, edges, robot, scene_map), nodes, _ = batch
        with torch.no_grad():
            inputs = (x, x_st, first, neighbours, edges, robot, scene_map, 12)
            model.predict(*inputs, **BEST_OF_20).numpy()
        if index > 0:
            prepare_s += prepared - start
            model_s += time.perf_counter() - prepared
            n_samples += len(nodes)
    return n_samples / (prepare_s + model_s), n_samples / model_s


def original_worker(args: argparse.Namespace) -> None:
    """In the subprocess: for each line on stdin, one repeat of the original's figures as a
    line of JSON on stdout; the environments are loaded once, before the first."""
    torch.set_num_threads(args.threads)
    torch.manual_seed(123)  # train.py's default --seed
    warnings.filterwarnings("ignore", message=".*does not define `arg_constraints`")
    config = json.loads(_config(args.original_worker, args.fold).read_text())
    hyperparams = {**config, "batch_size": BATCH}  # the saved config says 257
    with contextlib.redirect_stdout(sys.stderr):
        train = _load_environment(args.pickles / f"{args.fold}_train.pkl", hyperparams)
        val = _load_environment(args.pickles / f"{args.fold}_val.pkl", hyperparams)
    for _ in sys.stdin:
        with contextlib.redirect_stdout(sys.stderr):
            measured = original_train(train, hyperparams, args.steps)
            measured += original_best_of_20(val, hyperparams)
        print(json.dumps(dict(zip(ORIGINAL, measured, strict=True))), flush=True)


def ours_train(train: Batch, name: str, steps: int) -> float:
    """Our training step, as amend.train runs it, on ``steps`` batches of 256."""
    torch.manual_seed(0)
    model = build_backbone(BackboneConfig(name=name)).train()
    cfg = TrainConfig()
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    decay = torch.optim.lr_scheduler.ExponentialLR(optimizer, cfg.lr_decay)
    generator = torch.Generator().manual_seed(0)
    chunks = [train.select(slice(i * BATCH, (i + 1) * BATCH)) for i in range(steps)]
    start = time.perf_counter()
    for batch in chunks:
        loss = model.loss(augment(batch, 15, generator), 20).mean()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_value_(model.parameters(), cfg.clip_value)
        optimizer.step()
        decay.step()
    return steps * BATCH / (time.perf_counter() - start)


def ours_best_of_20(val: Batch, name: str, batch_size: int) -> float:
    model = build_backbone(BackboneConfig(name=name))
    predict(model, val.select(slice(0, batch_size)), batch_size)  # warm-up
    start = time.perf_counter()
    predict(model, val, batch_size)
    return len(val) / (time.perf_counter() - start)


def run_ours(train: Batch, val: Batch, steps: int) -> dict[str, float]:
    """One repeat of our figures."""
    figures: dict[str, float] = {}
    for name in OURS:
        figures[f"{name} train"] = ours_train(train, name, steps)
        for size in (BATCH, 4096):
            figures[f"{name} best-of-20 (B={size})"] = ours_best_of_20(val, name, size)
    return figures


def alternate(
    worker: subprocess.Popen, train: Batch, val: Batch, args: argparse.Namespace
) -> dict[str, list[float]]:
    """Every figure of ``args.repeats`` repeats, each the original's, then ours."""
    figures: dict[str, list[float]] = {}
    for repeat in range(args.repeats):
        print(f"repeat {repeat + 1} of {args.repeats}", file=sys.stderr)
        measured = run_original(worker)
        measured |= run_ours(train, val, args.steps)
        for label, value in measured.items():
            figures.setdefault(label, []).append(value)
    return figures


def ratios(figures: dict[str, list[float]]) -> dict[str, list[float]]:
    """Ours ÷ original, repeat by repeat, for each pair of like figures."""
    pairs = [
        (f"{name} {what}", reference)
        for name in OURS
        for what, reference in [
            ("train", ORIGINAL[0]),
            ("train", ORIGINAL[1]),
            (f"best-of-20 (B={BATCH})", ORIGINAL[2]),
            ("best-of-20 (B=4096)", ORIGINAL[2]),
            (f"best-of-20 (B={BATCH})", ORIGINAL[3]),
        ]
    ]
    return {
        f"{ours} ÷ {reference}": [
            a / b for a, b in zip(figures[ours], figures[reference], strict=True)
        ]
        for ours, reference in pairs
    }


def table(title: str, rows: dict[str, list[float]], digits: int) -> str:
    lines = [f"| {title} | min | median | max |", "| --- | ---: | ---: | ---: |"]
    for label, values in rows.items():
        cells = (min(values), statistics.median(values), max(values))
        lines.append(f"| {label} | " + " | ".join(f"{v:.{digits}f}" for v in cells) + " |")
    return "\n".join(lines)


def machine(threads: int) -> dict[str, str | int]:
    return {**kernels.machine(), "cores": os.cpu_count() or 0, "threads": threads}


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawTextHelpFormatter
    )
    parser.add_argument("--trajectron-repo", type=Path, help="a Trajectron++ checkout at 1031c7b")
    parser.add_argument("--fold", default="eth", choices=["eth", "hotel", "univ", "zara1", "zara2"])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--steps", type=int, default=30, help="training batches per measurement")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--pickles", type=Path, help="keeps the original's environment pickles")
    parser.add_argument("--out", type=Path, help="every figure as JSON")
    parser.add_argument("--original-worker", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.original_worker is not None:
        original_worker(args)
        return
    if args.trajectron_repo is None:
        parser.error("--trajectron-repo is required")
    folder = Path("data/folds") / args.fold
    if not all((folder / f"{split}.npz").is_file() for split in ("train", "val")):
        sys.exit(f"{folder}: no train.npz/val.npz; run `dvc repro fold-split@{args.fold}` first")
    check_checkout(args.trajectron_repo, args.fold)
    train, val = load_split(folder / "train.npz"), load_split(folder / "val.npz")
    if args.steps * BATCH > len(train):
        sys.exit(f"--steps {args.steps}: {folder} has {len(train) // BATCH} batches of {BATCH}")
    torch.set_flush_denormal(True)  # as our stages (stages.common.seed_everything)
    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory(prefix="versus-trajectron-") as temp:
        copy = patched_copy(args.trajectron_repo, Path(temp))
        pickles = environment_pickles(copy, args.fold, args.pickles, args.threads)
        with start_original(copy, pickles, args) as worker:
            figures = alternate(worker, train, val, args)
    report = {"machine": machine(args.threads), "fold": args.fold, "steps": args.steps}
    report |= {"figures": figures, "ratios": ratios(figures)}
    print(", ".join(f"{key}: {value}" for key, value in report["machine"].items()))
    print(f"fold {args.fold}, {args.steps} training steps of {BATCH}, {args.repeats} repeats\n")
    print(table("samples/s", figures, 0) + "\n\n" + table("ours ÷ original", report["ratios"], 2))
    if args.out is not None:
        write_json(args.out, report)


if __name__ == "__main__":
    main()
