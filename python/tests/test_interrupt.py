"""Ctrl-C interrupts long calls: SIGINT during a call raises
KeyboardInterrupt, and after the sweep service the process's own signal
handlers are back (iceoryx2 would otherwise keep Ctrl-C, Ctrl-Z and
SIGPROF for good)."""

import os
import signal
import threading

import pytest

import hapf
from conftest import EXPERIMENTS, SMOKE


def sigint_after(seconds):
    threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT)).start()


def test_sigint_interrupts_a_plan():
    # An energy job of the thesis sweep (map, 2000 samples, training) takes
    # far longer than the 50 ms before the signal.
    sigint_after(0.05)
    with pytest.raises(KeyboardInterrupt):
        hapf.plan(EXPERIMENTS / "thesis.toml", "energy", (-4.0, 0.0))


def test_sigint_stops_the_service_and_restores_the_handlers(tmp_path):
    got = []
    previous = signal.signal(signal.SIGUSR1, lambda s, f: got.append(s))
    try:
        sigint_after(1.0)
        with pytest.raises(KeyboardInterrupt, match="interrupted by a signal"):
            hapf.run(SMOKE, tmp_path / "out", workers=1)
        # The kernel's handler is Python's again (iceoryx2 catches SIGUSR1 too).
        os.kill(os.getpid(), signal.SIGUSR1)
        threading.Event().wait(0.2)
        assert got == [signal.SIGUSR1]
    finally:
        signal.signal(signal.SIGUSR1, previous)
    assert (tmp_path / "out" / "runs.csv").exists(), "the journal keeps what finished"
    # Python's own Ctrl-C works again.
    sigint_after(0.05)
    with pytest.raises(KeyboardInterrupt):
        threading.Event().wait(5)
