"""Ctrl-C interrupts long calls: SIGINT during a call raises
KeyboardInterrupt, and after the sweep service the process's own signal
handlers are back (iceoryx2 would otherwise keep Ctrl-C, Ctrl-Z and
SIGPROF for good)."""

import os
import signal
import threading

import pytest

import hapf
from conftest import EXPERIMENTS


def sigint_after(seconds):
    threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT)).start()


def sigint_when(ready, timeout=120.0):
    """SIGINT once ready() holds (polled every 10 ms), not after a fixed
    delay: a sweep that finishes before the delay would take the signal
    in whatever runs next (the smoke sweep once took over 1 s, now 0.6 s)."""

    def poll():
        waited = 0.0
        while not ready() and waited < timeout:
            threading.Event().wait(0.01)
            waited += 0.01
        os.kill(os.getpid(), signal.SIGINT)

    threading.Thread(target=poll, daemon=True).start()


def rows_written(runs):
    try:
        return len(runs.read_text().splitlines()) > 1
    except OSError:
        return False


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
        # The thesis sweep (21 jobs, several seconds on one worker),
        # interrupted once its first job's rows are in runs.csv.
        sigint_when(lambda: rows_written(tmp_path / "out" / "runs.csv"))
        with pytest.raises(KeyboardInterrupt, match="interrupted by a signal"):
            hapf.run(EXPERIMENTS / "thesis.toml", tmp_path / "out", workers=1)
        # The kernel's handler is Python's again (iceoryx2 catches SIGUSR1 too).
        os.kill(os.getpid(), signal.SIGUSR1)
        threading.Event().wait(0.2)
        assert got == [signal.SIGUSR1]
    finally:
        signal.signal(signal.SIGUSR1, previous)
    assert rows_written(tmp_path / "out" / "runs.csv"), "the journal keeps what finished"
    # Python's own Ctrl-C works again.
    sigint_after(0.05)
    with pytest.raises(KeyboardInterrupt):
        threading.Event().wait(5)
