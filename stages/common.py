"""What every stage does the same way: logging, errors, params, seeding, MLflow context.

This is the only place that reads environment variables: ``DVC_ROOT``,
``DVC_EXP_NAME``, ``MLFLOW_TRACKING_URI`` and ``AMEND_DATA_MIRROR``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import os
import subprocess
import sys
from pathlib import Path
from types import TracebackType

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
os.environ.setdefault("DVC_NO_ANALYTICS", "true")

from amend.config import Params, load_params  # noqa: E402
from amend.errors import InputError  # noqa: E402
from amend.tracking import Tracking, default_uri  # noqa: E402

PARAMS = Path("params.yaml")
CHECKPOINTS = Path("checkpoints")  # resumable training states (amend.train), not in git
THREADS = 2  # benchmarks/train_speed.py: 2 threads beat 1 on the 2-core machine


def _excepthook(
    kind: type[BaseException], error: BaseException, traceback: TracebackType | None
) -> None:
    """``sys.excepthook``: an input error (a params.yaml key, a data file) as the one line
    that names it, for the user to fix; anything else is a bug and keeps its traceback."""
    if isinstance(error, InputError):
        print(f"error: {error}", file=sys.stderr)
    else:
        sys.__excepthook__(kind, error, traceback)


def parse_args(description: str, *arguments: str) -> tuple[argparse.Namespace, Params]:
    """Parse ``--name value`` arguments (paths as Path, ``--fold`` and ``--method`` as
    str, each checked against params.yaml); load params. From here on an uncaught
    ``InputError`` ends the stage with its message alone (exit status 1)."""
    sys.excepthook = _excepthook
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    parser = argparse.ArgumentParser(description=description)
    for argument in arguments:
        kind = str if argument in ("fold", "method") else Path
        parser.add_argument(f"--{argument}", required=True, type=kind)
    args = parser.parse_args()
    params = load_params(PARAMS)
    if getattr(args, "fold", None) is not None and args.fold not in params.folds:
        raise InputError(f"--fold {args.fold}: not in params.yaml folds {params.folds}")
    methods = params.baselines.methods
    if getattr(args, "method", None) is not None and args.method not in methods:
        raise InputError(f"--method {args.method}: not in params.yaml baselines.methods {methods}")
    return args, params


def data_mirror() -> Path | None:
    mirror = os.environ.get("AMEND_DATA_MIRROR")
    return Path(mirror).resolve() if mirror else None


def _git(root: Path, *args: str) -> str:
    result = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)
    return result.stdout.strip() if result.returncode == 0 else "unknown"


def tracking(params: Params) -> Tracking:
    """The MLflow context of this pipeline execution (see README, "Tracking")."""
    root = Path(os.environ.get("DVC_ROOT", Path.cwd())).resolve()
    commit = _git(Path.cwd(), "rev-parse", "HEAD")
    experiment_name = os.environ.get("DVC_EXP_NAME", "")
    digest = hashlib.sha256(json.dumps(params.model_dump(), sort_keys=True).encode()).hexdigest()
    return Tracking(
        uri=os.environ.get("MLFLOW_TRACKING_URI", default_uri(root)),
        root=root,
        experiment=params.tracking.experiment,
        # the same experiment name on a later baseline commit is a new pipeline execution
        pipeline="-".join(filter(None, (experiment_name, commit[:7], digest[:8]))),
        tags={"mlflow.source.git.commit": commit, "amend.dvc_exp": experiment_name},
    )


def seed_everything(seed: int) -> None:
    """Seed torch, fix the thread count (2 measured fastest on the 2-core machine) and
    flush denormal floats to zero.

    The flush is set before the first parallel operation, so the worker threads inherit
    it: the CVAE's mixture over 25 rollouts underflows into denormals, which made its
    later epochs 1.6 times as slow. The EWTA backbone's training is bit-identical with it.
    """
    import torch

    torch.set_flush_denormal(True)
    torch.manual_seed(seed)
    torch.set_num_threads(THREADS)
