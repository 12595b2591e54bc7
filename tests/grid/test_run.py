"""A record and its index entry land together: stop signals wait for the block; a stopped
grid leaves no run RUNNING."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from amend.grid.run import end_left_runs, uninterrupted


def test_a_stop_signal_in_the_block_takes_effect_when_it_ends() -> None:
    # Python's own handler, also where a shell started the tests in the background (SIG_IGN)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    finished = False
    try:
        with pytest.raises(KeyboardInterrupt), uninterrupted():
            os.kill(os.getpid(), signal.SIGINT)
            sum(range(1000))  # the handler runs here, between bytecodes, and defers it
            finished = True
        assert finished
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, before)


def test_an_ignored_stop_signal_stays_ignored() -> None:
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with uninterrupted():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGINT)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)


def test_the_runs_a_stopped_grid_left_running_end_killed(tmp_path: Path, monkeypatch) -> None:
    """Only this grid's experiments' RUNNING runs, tagged as the stages tag them."""
    from mlflow.tracking import MlflowClient

    from stages.common import tracking

    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    monkeypatch.setenv("DVC_ROOT", str(tmp_path))
    client = MlflowClient(uri)
    experiment = client.create_experiment("grid")
    runs = {}
    for name, finished in [("grid-a", False), ("grid-b", True), ("other", False)]:
        monkeypatch.setenv("DVC_EXP_NAME", name)
        runs[name] = client.create_run(experiment, tags=tracking().tags).info.run_id
        if finished:
            client.set_terminated(runs[name])
    assert end_left_runs(uri, experiment, {"grid-a", "grid-b"}) == [runs["grid-a"]]
    status = {name: client.get_run(run).info.status for name, run in runs.items()}
    assert status == {"grid-a": "KILLED", "grid-b": "FINISHED", "other": "RUNNING"}
