"""A real single-node SLURM (Debian's slurmctld, slurmd and munge) for the grid tests.

Its configuration, state and logs live in a temporary folder; the daemons listen on free
ports of 127.0.0.1 and are stopped afterwards. It needs the packages
(``apt-get install slurmctld slurmd slurm-client munge``) and root, as a cluster's daemons do.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

DAEMONS = ("slurmctld", "slurmd", "munged", "munge", "sbatch")
CONFIG = """\
ClusterName=amend-tests
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={d_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation={folder}/state
SlurmdSpoolDir={folder}/spool
SlurmctldPidFile={folder}/slurmctld.pid
SlurmdPidFile={folder}/slurmd.pid
SlurmctldLogFile={folder}/slurmctld.log
SlurmdLogFile={folder}/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
NodeName={host} NodeAddr=127.0.0.1 CPUs=2 RealMemory=8000 State=UNKNOWN
PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


def missing() -> str | None:
    """Why SLURM cannot run here, or None."""
    if os.geteuid() != 0:
        return "SLURM's daemons need root"
    absent = [name for name in DAEMONS if shutil.which(name) is None]
    return (
        f"not installed: {', '.join(absent)} (apt-get install slurmctld slurmd munge)"
        if absent
        else None
    )


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _munge_works() -> bool:
    return subprocess.run(["munge", "-n"], capture_output=True).returncode == 0


def _munge(log: Path) -> subprocess.Popen | None:
    """munged, unless one answers; as the munge user, as Debian's service does."""
    if _munge_works():
        return None
    Path("/run/munge").mkdir(exist_ok=True)
    shutil.chown("/run/munge", "munge", "munge")
    with log.open("ab") as out:
        munged = subprocess.Popen(
            ["runuser", "-u", "munge", "--", "munged", "--foreground"],
            stdout=out,
            stderr=subprocess.STDOUT,
        )
    deadline = time.monotonic() + 30
    while not _munge_works():
        if munged.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"munged did not start; its output: {log}")
        time.sleep(0.2)
    return munged


@contextmanager
def single_node(folder: Path) -> Iterator[Path]:
    """slurmctld and slurmd of one 2-CPU node; yields the slurm.conf (for SLURM_CONF)."""
    for sub in ("state", "spool"):
        (folder / sub).mkdir(parents=True)
    conf = folder / "slurm.conf"
    host = socket.gethostname().split(".")[0]
    conf.write_text(
        CONFIG.format(host=host, folder=folder, ctld_port=_free_port(), d_port=_free_port())
    )
    munge = _munge(folder / "munged.out")
    env = {**os.environ, "SLURM_CONF": str(conf)}
    with (folder / "daemons.out").open("ab") as out:
        daemons = [
            subprocess.Popen(
                [name, "-D", "-f", str(conf)], env=env, stdout=out, stderr=subprocess.STDOUT
            )
            for name in ("slurmctld", "slurmd")
        ]
    try:
        deadline = time.monotonic() + 60
        while (
            "idle"
            not in subprocess.run(
                ["sinfo", "-h", "-o", "%t"], env=env, capture_output=True, text=True
            ).stdout
        ):
            if time.monotonic() > deadline:
                raise RuntimeError(f"SLURM's node never came up; logs in {folder}")
            time.sleep(0.5)
        yield conf
    finally:
        subprocess.run(["scancel", "--full", "--user", "root"], env=env, capture_output=True)
        for process in [*daemons, munge]:
            if process is not None:
                process.send_signal(signal.SIGTERM)
                process.wait(30)
