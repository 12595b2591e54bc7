"""torch's CPU kernels pinned to one instruction set, set before torch loads.

ATen, MKL and oneDNN pick their code paths by the widest instructions the CPU has, so the
same training gives other bits on an AVX-512 machine than on an AVX2 one. ``pin`` runs
when ``amend`` is imported (``amend/__init__.py``), before any of its modules imports
torch, and sets every choice to AVX2, which every x86-64 CPU of the last decade has.
Only the variable ``AMEND_KERNELS`` is read here: ``native`` leaves the three libraries to
the CPU's own choice (benchmarks/train_speed.py ``--kernels`` compares the two).

MKL documents its AVX2 branch for Intel CPUs and runs its AUTO branch (fixed cache sizes,
deterministic reductions) on others; COMPATIBLE, its one cross-vendor branch, trains the
backbone at about 0.6× the speed (docs/method.md).
"""

from __future__ import annotations

import os
import platform
import sys
from importlib import metadata
from pathlib import Path

PINNED = {
    "ATEN_CPU_CAPABILITY": "avx2",  # ATen's vectorised kernels
    "MKL_CBWR": "AVX2,STRICT",  # MKL's conditional numerical reproducibility
    "ONEDNN_MAX_CPU_ISA": "AVX2",  # oneDNN's kernels
}
SWITCH = "AMEND_KERNELS"  # pinned (default) | native
CPUINFO = Path("/proc/cpuinfo")


class KernelError(RuntimeError):
    """torch was loaded before its kernels could be pinned."""


def _field(name: str, cpuinfo: Path) -> str | None:
    """The first ``name : value`` of /proc/cpuinfo, or None where it says nothing."""
    try:
        lines = cpuinfo.read_text().splitlines()
    except OSError:
        return None
    return next((ln.split(":", 1)[1].strip() for ln in lines if ln.startswith(name)), None)


def has_avx2(cpuinfo: Path = CPUINFO) -> bool:
    """Whether the CPU has AVX2 and FMA (ATen's AVX2 kernels need both); False where
    /proc/cpuinfo does not say (not Linux, not x86-64)."""
    flags = (_field("flags", cpuinfo) or "").split()
    return "avx2" in flags and "fma" in flags


def setting() -> str:
    """``pinned`` when this process runs the AVX2 kernels, else ``native``."""
    return "pinned" if all(os.environ.get(k) == v for k, v in PINNED.items()) else "native"


def machine() -> dict[str, str]:
    """What a result was computed on: the CPU's model, the kernels and torch's version."""
    return {
        "cpu": _field("model name", CPUINFO) or platform.processor() or platform.machine(),
        "kernels": setting(),
        "torch": metadata.version("torch"),
    }


def pin() -> None:
    """Set the pins (unless ``AMEND_KERNELS=native``); one line on stderr and the CPU's
    own kernels where it has no AVX2; an error if torch was loaded unpinned before."""
    choice = os.environ.get(SWITCH, "pinned")
    if choice not in ("pinned", "native"):
        raise KernelError(f"{SWITCH}={choice}: expected pinned or native")
    if choice == "native" or setting() == "pinned":
        return
    if not has_avx2():
        print(
            "amend: this CPU has no AVX2 (or does not say so in /proc/cpuinfo): torch runs "
            "its own kernels, whose last bits differ from the committed results",
            file=sys.stderr,
        )
        return
    if "torch" in sys.modules:
        raise KernelError(
            "torch was imported before amend, so its CPU kernels are not pinned: import "
            f"amend first, or set {' '.join(f'{k}={v}' for k, v in PINNED.items())}"
        )
    os.environ.update(PINNED)
