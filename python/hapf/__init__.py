"""hapf from Python: the harmonic map, every planner and the sweep's results.

hapf plans for a point robot in a known 2-D workspace with a harmonic
potential field whose gains are tuned by reinforcement learning, against
RRT* and the fast-marching optimum, all scored by one cost functional.
This package calls hapf's Rust crates directly (an extension module built
by maturin); it never runs the command-line binaries to plan.

- ``Workspace.from_toml(path)``; ``Workspace.clearance(points)``.
- ``HarmonicMap(workspace)``: ``.map(points) -> (q, J)``, ``.punctures``.
- ``Sweep.load(path)``: a sweep file, its starts, ``goals``, ``queries``
  and ``configs(method)``.
- ``plan(sweep, method, start, seed=0, config=None, goal=None)``: one start,
  the row ``coordinator plan`` writes (timings aside); ``goal`` picks one of
  a ``queries`` sweep's goals (default: the start's query's).
- ``Policy.train(sweep, method, seed=0, config=None, goal=None)``: a trained policy,
  ``.velocity(points)``, ``.gains(points)``, ``.value(points)``,
  ``.rollout(start)``.
- ``run(sweep, out, workers=None, resume=False)``: the sweep service.
- ``read_results(dir) -> (runs, summary)``: pandas DataFrames.

Points are numpy arrays of shape (N, 2). Bad input raises ``ValueError``
with the message the command line prints; I/O raises ``OSError``. Long
calls release the GIL and Ctrl-C interrupts them.
"""

import os
import sys
from typing import Any, Dict, Optional, Tuple, Union

from hapf._hapf import (
    COUNT_COLUMNS,
    METHODS,
    POLICY_METHODS,
    RUN_COLUMNS,
    SUMMARY_COLUMNS,
    TIMING_COLUMNS,
    HarmonicMap,
    PlanResult,
    Policy,
    Sweep,
    Workspace,
    plan,
)
from hapf import _hapf
from hapf.results import read_results

__all__ = [
    "COUNT_COLUMNS",
    "METHODS",
    "POLICY_METHODS",
    "RUN_COLUMNS",
    "SUMMARY_COLUMNS",
    "TIMING_COLUMNS",
    "HarmonicMap",
    "PlanResult",
    "Policy",
    "Sweep",
    "Workspace",
    "plan",
    "run",
    "read_results",
    "worker_command",
]

PathLike = Union[str, "os.PathLike[str]"]


def worker_command() -> Optional[list]:
    """The command the sweep service starts workers with.

    ``[sys.executable, "-m", "hapf.worker"]``: this interpreter running the
    worker's job loop, since a Python install has no ``worker`` executable.
    None when ``$HAPF_WORKER`` is set: the service then starts that
    executable, as ``coordinator run`` does.
    """
    if os.environ.get("HAPF_WORKER"):
        return None
    return [sys.executable, "-m", "hapf.worker"]


def run(sweep: PathLike, out: PathLike, workers: Optional[int] = None, resume: bool = False) -> Dict[str, Any]:
    """Runs a sweep with the service, as ``coordinator run SWEEP --out OUT``.

    ``workers`` worker processes (default one per allocated core) run the
    jobs; progress goes to stderr; results land in ``out`` (runs.csv,
    summary.csv, report.md, plots/). ``resume=True`` continues a sweep
    already in ``out``. Returns the run's summary: jobs, resumed, rows_ok,
    rows_failed, rows_timeout, retries, worker_deaths, timeouts, workers,
    elapsed_s, out.

    Raises ValueError for bad input (the message ``coordinator run`` prints,
    and nothing is written), OSError when results cannot be written or
    workers cannot start, KeyboardInterrupt on Ctrl-C (the sweep stops, its
    workers are ended, finished jobs stay in runs.csv for ``resume=True``).
    """
    return _hapf._run(os.fspath(sweep), os.fspath(out), workers, resume, worker_command())
