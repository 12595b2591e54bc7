"""What every stage does the same way: logging, errors, params, seeding, MLflow context.

This is the only place that reads environment variables: ``DVC_ROOT``,
``DVC_EXP_NAME``, ``MLFLOW_TRACKING_URI`` and ``AMEND_DATA_MIRROR`` (and, in
``amend/kernels.py``, ``AMEND_KERNELS``).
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

import yaml  # noqa: E402

from amend.config.core import FOLDS, validate  # noqa: E402
from amend.config.stage import StageParams, stage_params  # noqa: E402
from amend.config.tracking import TrackingConfig  # noqa: E402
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


def stage_name(fold: str | None, method: str | None) -> str:
    """The DVC stage this process runs: its script's name, ``@<fold>``, ``-<method>``."""
    script = Path(sys.argv[0]).stem.replace("_", "-")
    return script + (f"@{fold}" if fold else "") + (f"-{method}" if method else "")


def parse_args(description: str, *arguments: str) -> tuple[argparse.Namespace, StageParams]:
    """Parse ``--name value`` arguments (paths as Path, ``--fold`` and ``--method`` as
    str); load the params that dvc.yaml declares for this stage, and only those. From
    here on an uncaught ``InputError`` ends the stage with its message alone (exit 1)."""
    import dvc.api

    sys.excepthook = _excepthook
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    parser = argparse.ArgumentParser(description=description)
    for argument in arguments:
        kind = str if argument in ("fold", "method") else Path
        parser.add_argument(f"--{argument}", required=True, type=kind)
    args = parser.parse_args()
    fold, method = getattr(args, "fold", None), getattr(args, "method", None)
    if fold is not None and fold not in FOLDS:
        raise InputError(f"--fold {fold}: not one of the folds {list(FOLDS)}")
    stage = stage_name(fold, method)
    try:
        declared = dvc.api.params_show(stages=[stage])
    except Exception as error:  # DVC's own errors: no such stage, no dvc.yaml
        raise InputError(f"stage {stage}: its params in dvc.yaml: {error}") from None
    return args, stage_params(stage, PARAMS, declared)


def data_mirror() -> Path | None:
    mirror = os.environ.get("AMEND_DATA_MIRROR")
    return Path(mirror).resolve() if mirror else None


def _git(root: Path, *args: str) -> str:
    result = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)
    return result.stdout.strip() if result.returncode == 0 else "unknown"


def tracking() -> Tracking:
    """The MLflow context of this pipeline execution (see README, "Tracking"): the
    experiment of params.yaml's ``tracking`` section, and one parent run per commit and
    whole params.yaml. No stage declares these: they group runs, and change no output."""
    root = Path(os.environ.get("DVC_ROOT", Path.cwd())).resolve()
    commit = _git(Path.cwd(), "rev-parse", "HEAD")
    experiment_name = os.environ.get("DVC_EXP_NAME", "")
    raw = yaml.safe_load(PARAMS.read_text()) or {}
    section = validate(TrackingConfig, raw.get("tracking"), "tracking", str(PARAMS))
    digest = hashlib.sha256(json.dumps(raw, sort_keys=True).encode()).hexdigest()
    return Tracking(
        uri=os.environ.get("MLFLOW_TRACKING_URI", default_uri(root)),
        root=root,
        experiment=section.experiment,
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
