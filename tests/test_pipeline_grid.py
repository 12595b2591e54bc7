"""amend.grid on the reproduced tiny project (tests/pipeline.py; after test_pipeline.py,
whose tests need the project as the DAG left it): the same grid on a Dask LocalCluster,
with a worker killed mid-task, and on a real single-node SLURM, where a stranger gets into
neither its scheduler nor its MLflow server; every stage logs to the one ``mlflow server``
the grid starts, every experiment comes back as a record."""

from __future__ import annotations

import base64
import configparser
import os
import re
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest
import yaml
from distributed import Client
from distributed.security import Security

from amend.grid.services import LOGIN, MLFLOW_USER
from tests import slurm
from tests.pipeline import DVC, check, execute, mlflow_runs, table_page

GIT = ["git", "-c", "user.name=amend-tests", "-c", "user.email=tests@amend.invalid"]
NAMES = ["alpha0.0-univ-s0", "alpha1.0-univ-s0"]  # the tiny run has α 0.5, the record test 0.25


def _grid(name: str) -> dict:
    """An α sweep of AMEND on the tiny run's pretraining (shared), and an experiment that
    fails."""
    return {
        "name": name,
        "params": {"expert.alpha": [0.0, 1.0]},
        "experiments": [{"name": "broken", "targets": ["no-such-stage"]}],
        "folds": ["univ"],
        "seeds": [0],
        "targets": ["evaluate@{fold}"],
        "into": [f"sweeps/{name}-alpha"],
        "key": "expert.alpha",
        "shared": ["pretrain"],
        "retries": 1,
        "local": {"workers": 2},
        "slurm": {
            "jobs": 2,
            "cores": 1,
            "memory": "2GiB",
            "walltime": "00:30:00",
            "host": "127.0.0.1",
        },
    }


@pytest.fixture(scope="module")
def committed(amend_run: dict, tmp_path_factory: pytest.TempPathFactory) -> dict:
    """The tiny run committed (the grid runs clones of HEAD), and an environment without
    MLFLOW_TRACKING_URI, so the grid starts its own server on the project's mlflow.db."""
    root, env = amend_run["root"], dict(amend_run["env"])
    check(execute([*GIT, "add", "-A"], root, env))
    execute([*GIT, "commit", "-q", "-m", "the tiny run, for the grid"], root, env)
    env.pop("MLFLOW_TRACKING_URI")
    return {"root": root, "env": env, "files": tmp_path_factory.mktemp("grids")}


def _ancestor(pid: int, marker: str) -> int | None:
    """The nearest ancestor of ``pid`` whose command line holds ``marker``."""
    while pid > 1:
        pid = int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
        if marker in Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace"):
            return pid
    return None


def _processes(holding: str, working_in: Path) -> list[int]:
    """The processes working in ``working_in`` whose command line holds ``holding``."""
    found = []
    for proc in Path("/proc").iterdir():
        try:
            cmdline = (proc / "cmdline").read_bytes().decode(errors="replace")
            cwd = Path(os.readlink(proc / "cwd"))
        except OSError:  # gone, or not a process
            continue
        if proc.name.isdigit() and holding in cmdline and cwd.is_relative_to(working_in):
            found.append(int(proc.name))
    return found


def _start(
    committed: dict,
    name: str,
    cluster: str,
    env: dict,
    background: bool = False,
    spec: dict | None = None,
) -> subprocess.Popen:
    path = committed["files"] / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec or _grid(name)))
    command = [sys.executable, "-m", "amend.grid", str(path), "--cluster", cluster]
    out = (committed["files"] / f"{name}.out").open("w")
    # as a terminal's job: a session of its own, whose whole group Ctrl-C signals; SIGINT
    # not ignored in the foreground, ignored in the background (``make grid &``)
    disposition = signal.SIG_IGN if background else signal.SIG_DFL
    return subprocess.Popen(
        command,
        cwd=committed["root"],
        env=env,
        stdout=out,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, disposition),
    )


def _kill_a_worker_mid_task(root: Path, grid: subprocess.Popen) -> int:
    """SIGKILL the Dask worker training experts; returns the stage's pid."""
    stage = _wait_for_stage(root, "local", "experts", grid)
    supervisor = _ancestor(stage, "amend.grid.supervise")
    worker = _ancestor(supervisor, "multiprocessing")
    assert worker is not None and _ancestor(worker, "amend.grid") == grid.pid
    os.kill(worker, signal.SIGKILL)
    return stage


def _check_grid(committed: dict, name: str, code: int) -> None:
    root = committed["root"]
    out = (committed["files"] / f"{name}.out").read_text()
    assert code == 1, out  # the broken experiment, reported with its log
    log = root / f".dvc/tmp/grid/{name}/logs/{name}-broken-univ-s0.log"
    assert f"FAILED {name}-broken-univ-s0: `dvc exp run` exited" in out and str(log) in out
    assert log.read_text().count(f"--- {name}-broken-univ-s0 on ") == 2  # retried once
    names = [f"{name}-{n}" for n in NAMES]
    refs = check(
        execute(["git", "for-each-ref", "--format=%(refname)"], root, committed["env"])
    ).stdout
    assert (
        sorted(r.rsplit("/", 1)[1] for r in refs.split() if "/exps/" in r and f"/{name}-" in r)
        == names
    )
    assert "refs/amend-grid" not in refs  # the shared results are let go
    logs = root / f".dvc/tmp/grid/{name}/logs"
    for record in names:  # the pretraining is the tiny run's: restored, not run
        assert "Stage 'pretrain@univ' didn't change" in (logs / f"{record}.log").read_text()
    assert not [p for p in logs.iterdir() if "Running stage 'pretrain@" in p.read_text()]
    index = yaml.safe_load((root / "experiments/index.yaml").read_text())
    sweep = index["sweeps"][f"{name}-alpha"]  # in the order they finished
    assert sweep["key"] == "expert.alpha" and sorted(sweep["records"]) == names
    for alpha, record in zip((0.0, 1.0), names, strict=True):
        meta = yaml.safe_load((root / "experiments" / record / "record.yaml").read_text())
        assert meta["params"] == {"expert.alpha": alpha}
        assert meta["targets"] == ["evaluate@univ"]
        assert (root / "experiments" / record / "folds/univ/amend.json").is_file()
    assert not list((root / "experiments").glob(".*.tmp"))
    runs = mlflow_runs(f"sqlite:///{root / 'mlflow.db'}")  # written through the server only
    for record in names:
        stages = {
            r.info.run_name
            for r in runs
            if r.data.tags.get("amend.dvc_exp") == record and r.info.status == "FINISHED"
        }
        assert "evaluate@univ" in stages, record  # its outputs are never in the run-cache
    assert (
        check(
            execute(
                ["git", "status", "--porcelain", "--untracked-files=no"], root, committed["env"]
            )
        ).stdout
        == " M experiments/index.yaml\n"
    )


@pytest.mark.slow
def test_a_grid_on_a_local_cluster_survives_a_killed_worker(committed: dict) -> None:
    grid = _start(committed, "local", "local", committed["env"])
    stage = _kill_a_worker_mid_task(committed["root"], grid)
    deadline = time.monotonic() + 30
    while Path(f"/proc/{stage}").exists():  # the supervisor ended the stage with its worker
        assert time.monotonic() < deadline, "the killed worker's stage went on"
        time.sleep(0.2)
    _check_grid(committed, "local", grid.wait(900))


def _wait_for_stage(root: Path, name: str, stage: str, grid: subprocess.Popen) -> int:
    """A running ``python -m stages.<stage>`` in one of grid ``name``'s clones."""
    deadline = time.monotonic() + 600
    while not (found := _processes(f"stages.{stage}", root / ".dvc/tmp/grid" / name)):
        assert grid.poll() is None and time.monotonic() < deadline, f"no {stage} ran"
        time.sleep(0.2)
    return found[0]


@pytest.mark.slow
@pytest.mark.parametrize("background", [False, True], ids=["ctrl-c", "kill"])
def test_an_interrupted_grid_stops_at_once_and_records_nothing(
    committed: dict, background: bool
) -> None:
    """Ctrl-C on a grid in the foreground, SIGTERM on one in the background (which ignores
    Ctrl-C as a whole): the running experiments are cancelled, not failed and retried, their
    stages end their MLflow runs, the server stops, and nothing is recorded."""
    root = committed["root"]
    name = "killed" if background else "interrupted"
    grid = _start(committed, name, "local", committed["env"], background)
    stage = _wait_for_stage(root, name, "evaluate", grid)  # the local grid's experts are cached
    os.killpg(grid.pid, signal.SIGINT)
    if background:
        time.sleep(1)  # the tiny evaluate takes longer than that
        assert grid.poll() is None and Path(f"/proc/{stage}").exists(), "Ctrl-C stopped a part"
        grid.send_signal(signal.SIGTERM)
    assert grid.wait(120) != 0
    out = (committed["files"] / f"{name}.out").read_text()
    assert "interrupted" in out
    assert not _processes("", root / ".dvc/tmp/grid" / name)  # supervisors, dvc, stages
    uri = re.search(r"MLflow on (\S+): ", out)[1]
    with pytest.raises(OSError):
        urllib.request.urlopen(f"{uri}/health", timeout=5)
    logs = root / f".dvc/tmp/grid/{name}/logs"
    started = [p for p in logs.iterdir() if "-alpha" in p.name]
    assert started and all(p.read_text().count(f"--- {p.stem} on ") == 1 for p in started)
    runs = mlflow_runs(f"sqlite:///{root / 'mlflow.db'}")
    assert (
        not [  # the stopped stages ended theirs while the server was up
            r.info.run_name
            for r in runs
            if r.data.tags.get("amend.dvc_exp", "").startswith(f"{name}-")
            and r.info.status == "RUNNING"
        ]
    )
    assert not list((root / "experiments").glob(f"*{name}*"))
    assert not (root / f".dvc/tmp/grid/{name}/clones").exists()
    kept = {p.name for p in (root / f".dvc/tmp/grid/{name}/stopped").iterdir()}
    assert kept and kept <= {p.stem for p in started}  # the clones to resume from


@pytest.mark.slow
def test_a_stopped_grid_resumes_its_experiments_where_they_stopped(committed: dict) -> None:
    """An experiment stopped in the second of two stages that DVC's run-cache does not hold
    runs again from its stopped clone: the first is not run again, the second is."""
    root, name = committed["root"], "resumed"
    spec = {key: value for key, value in _grid(name).items() if key != "experiments"}
    spec["params"] = {"expert.alpha": [1.0]}
    spec["targets"] = ["evaluate@{fold}", "soft-router@{fold}"]
    record = f"{name}-{NAMES[1]}"
    log = root / f".dvc/tmp/grid/{name}/logs/{record}.log"
    stages = {"evaluate": "evaluate@univ", "soft_router": "soft-router@univ"}
    grid = _start(committed, name, "local", committed["env"], spec=spec)
    clones, deadline = root / ".dvc/tmp/grid" / name, time.monotonic() + 600
    while not (first := [s for s in stages if _processes(f"stages.{s}", clones)]):
        assert grid.poll() is None and time.monotonic() < deadline, "neither stage ran"
        time.sleep(0.2)  # DVC runs the two in either order
    (second,) = set(stages) - set(first)
    _wait_for_stage(root, name, second, grid)  # so the first has ended
    os.killpg(grid.pid, signal.SIGINT)
    assert grid.wait(120) != 0
    stopped = clones / "stopped" / record
    assert stopped.is_dir() and not list((root / "experiments").glob(f"{name}-*"))
    grid = _start(committed, name, "local", committed["env"], spec=spec)
    assert grid.wait(900) == 0, (committed["files"] / f"{name}.out").read_text()
    rerun = log.read_text().rsplit(f"--- {record} on ", 1)[1]
    assert f"Stage '{stages[first[0]]}' didn't change" in rerun, rerun
    assert f"Running stage '{stages[first[0]]}'" not in rerun
    assert f"Running stage '{stages[second]}'" in rerun
    shared = root / f".dvc/tmp/grid/{name}/logs/{name}-shared-pretrain-0.log"
    assert shared.read_text().count("--- ") == 1  # the stopped clone holds its results
    assert (root / "experiments" / record / "record.yaml").is_file()
    assert not stopped.exists()  # resumed and recorded: let go


@pytest.fixture(scope="module")
def slurm_conf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    reason = slurm.missing()
    if reason:
        pytest.skip(reason)
    with slurm.single_node(tmp_path_factory.mktemp("slurm")) as conf:
        yield conf


def _job_scripts(root: Path, env: dict) -> dict[str, str]:
    """The batch script of each SLURM job queued or running, by job id."""
    jobs = check(execute(["squeue", "-h", "-o", "%i"], root, env)).stdout.split()
    return {
        job: check(execute(["scontrol", "write", "batch_script", job, "-"], root, env)).stdout
        for job in jobs
    }


def _written(root: Path, slurm_folder: Path) -> list[bytes]:
    """Every file the finished grid left (logs, records, the MLflow store) but its login and
    key files, which hold its secrets by design, and the SLURM daemons' logs."""
    folders = [root / ".dvc/tmp/grid/slurm", root / "experiments", root / "mlruns"]
    files = [p for folder in folders for p in folder.rglob("*") if p.is_file()]
    files += [root / "mlflow.db", *slurm_folder.glob("*.log")]
    return [
        p.read_bytes()
        for p in files
        if p.name != LOGIN and not p.name.startswith(".dask-jobqueue.")
    ]


def _strangers_are_refused(
    committed: dict, grid: subprocess.Popen, env: dict, slurm_folder: Path
) -> dict:
    """While the grid runs on SLURM: a Dask client without its certificate gets no
    connection, an MLflow request without its password a 401. Returns the grid's secrets
    (the password, the lines of the key) and what its jobs were given (their scripts, and
    the files SLURM keeps of them while they run: scripts and environments)."""
    root, out = committed["root"], committed["files"] / "slurm.out"
    workdir = root / ".dvc/tmp/grid/slurm"
    deadline = time.monotonic() + 300
    while len(scripts := _job_scripts(root, env)) < 2 or "MLflow on " not in out.read_text():
        assert grid.poll() is None and time.monotonic() < deadline, out.read_text()
        time.sleep(0.5)
    jobs = [
        p.read_bytes()
        for pattern in ("state/hash.*/job.*/*", "spool/job*/*")  # scripts, environments
        for p in slurm_folder.glob(pattern)
    ]
    assert jobs
    files = {
        part: next(workdir.glob(f".dask-jobqueue.worker.{part}.*"))
        for part in ("ca_file", "cert", "key")
    }
    assert workdir.stat().st_mode & 0o777 == 0o700
    for path in (*files.values(), workdir / LOGIN):
        assert path.stat().st_mode & 0o777 == 0o600, path
    address = re.search(r"dask_worker (tls://\S+)", next(iter(scripts.values())))[1]
    own = Security(
        require_encryption=True,
        tls_ca_file=str(files["ca_file"]),
        tls_client_cert=str(files["cert"]),
        tls_client_key=str(files["key"]),
    )
    with Client(address, security=own, timeout=30):
        pass  # the grid's certificate gets in: the address is right
    with pytest.raises(OSError, match="TLS certificate does not match"):
        Client(address, security=Security.temporary(), timeout=10)  # a certificate of its own
    with pytest.raises(OSError):
        Client(address.replace("tls://", "tcp://"), timeout=10)  # none
    uri = re.search(r"MLflow on (\S+): ", out.read_text())[1]
    wrong = base64.b64encode(f"{MLFLOW_USER}:not-the-password".encode()).decode()
    for headers in ({}, {"Authorization": f"Basic {wrong}"}):
        for path in ("experiments/search", "experiments/delete"):  # a read, a write
            request = urllib.request.Request(
                f"{uri}/api/2.0/mlflow/{path}",
                data=b"{}",
                headers={"Content-Type": "application/json", **headers},
            )
            with pytest.raises(urllib.error.HTTPError) as refused:
                urllib.request.urlopen(request, timeout=10)
            assert refused.value.code == 401, path
    login = configparser.ConfigParser()
    login.read(workdir / LOGIN)
    key = files["key"].read_text().splitlines()
    return {
        "secrets": [login["mlflow"]["admin_password"], *(k for k in key if "-----" not in k)],
        "given": [text.encode() for text in scripts.values()] + jobs,
    }


@pytest.mark.slow
def test_the_same_grid_runs_on_slurm_for_the_grid_alone(committed: dict, slurm_conf: Path) -> None:
    env = {**committed["env"], "SLURM_CONF": str(slurm_conf)}
    grid = _start(committed, "slurm", "slurm", env)
    probe = _strangers_are_refused(committed, grid, env, slurm_conf.parent)
    _check_grid(committed, "slurm", grid.wait(900))
    root = committed["root"]
    assert len(list((root / ".dvc/tmp/grid/slurm/slurm").glob("*.err"))) >= 2  # SLURM jobs
    outputs = [p.read_bytes() for p in committed["files"].iterdir()]  # the grids' output
    seen = probe["given"] + _written(root, slurm_conf.parent) + outputs
    for secret in probe["secrets"]:
        assert not [text for text in seen if secret.encode() in text]
    # the report reads both grids' records: a sweep table each
    check(execute([DVC, "repro", "-s", "report"], root, committed["env"]))
    sweeps = table_page(root / "reports/sweeps.md")
    assert all(f"| {grid}-{name} |" in sweeps for grid in ("local", "slurm") for name in NAMES)
