"""A record and its index entry land together: stop signals wait for the block."""

from __future__ import annotations

import os
import signal

import pytest

from amend.grid.run import uninterrupted


def test_a_stop_signal_in_the_block_takes_effect_when_it_ends() -> None:
    before = signal.getsignal(signal.SIGINT)
    finished = False
    with pytest.raises(KeyboardInterrupt), uninterrupted():
        os.kill(os.getpid(), signal.SIGINT)
        sum(range(1000))  # the handler runs here, between bytecodes, and defers it
        finished = True
    assert finished
    assert signal.getsignal(signal.SIGINT) is before


def test_an_ignored_stop_signal_stays_ignored() -> None:
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with uninterrupted():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGINT)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)
