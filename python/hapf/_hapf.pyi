"""Type stubs of hapf._hapf, the extension module behind the package ``hapf``.

Points are float64 arrays of shape (N, 2) (any array-like of numbers is
converted). Bad input raises ValueError with the command line's message;
I/O raises OSError; a numerical failure of training raises RuntimeError;
Ctrl-C during a call raises KeyboardInterrupt.
"""

import os
import pathlib
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, "os.PathLike[str]"]
_Points = npt.ArrayLike
_Array = npt.NDArray[np.float64]

METHODS: List[str]
"""Every method's name, in the registry's order."""
POLICY_METHODS: List[str]
"""The methods ``Policy.train`` accepts."""
RUN_COLUMNS: List[str]
"""runs.csv's columns, in order (without the ``_end`` marker)."""
COUNT_COLUMNS: List[str]
"""The setting columns of runs.csv that hold counts (from the registry's columns), in order."""
SUMMARY_COLUMNS: List[str]
"""summary.csv's columns, in order."""
TIMING_COLUMNS: List[str]
"""The columns that hold wall times (they differ between runs)."""

class Workspace:
    """A workspace: an outer boundary polygon and disk or polygon obstacles."""

    @staticmethod
    def from_toml(path: _Path) -> "Workspace":
        """Reads and validates a workspace TOML file."""
    @property
    def name(self) -> str:
        """The workspace's name."""
    @property
    def boundary(self) -> _Array:
        """The outer boundary, counter-clockwise, shape (K, 2)."""
    @property
    def obstacles(self) -> List[Dict[str, Any]]:
        """``{"kind": "disk", "center": (x, y), "radius": r}`` or ``{"kind": "polygon", "vertices": (K, 2)}``."""
    @property
    def bbox(self) -> Tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the boundary."""
    def clearance(self, points: _Points) -> _Array:
        """Signed clearance at points (N, 2), shape (N,): negative outside the free space."""

class Sweep:
    """A sweep file, loaded and validated as ``coordinator run`` loads it."""

    @staticmethod
    def load(path: _Path) -> "Sweep":
        """Loads and validates a sweep file (and its workspace)."""
    @property
    def name(self) -> str:
        """The sweep's name."""
    @property
    def file(self) -> pathlib.Path:
        """The sweep file's path."""
    @property
    def workspace(self) -> Workspace:
        """Its workspace."""
    @property
    def goal(self) -> Tuple[float, float]:
        """The goal p0 (with ``queries``: the first query's)."""
    @property
    def goals(self) -> _Array:
        """The distinct goals in order of first appearance, shape (G, 2)."""
    @property
    def starts(self) -> _Array:
        """The starts, listed then drawn (or the queries'), shape (N, 2): row i is ``start_index`` i."""
    @property
    def queries(self) -> _Array:
        """(start x, start y, goal x, goal y) of each ``start_index``, shape (N, 4)."""
    @property
    def methods(self) -> List[str]:
        """The methods the sweep runs."""
    @property
    def seeds(self) -> List[int]:
        """The seeds."""
    def configs(self, method: str) -> List[str]:
        """The configuration names of ``method``, the first values of every axis first."""

class HarmonicMap:
    """The harmonic map q: W -> punctured unit disk (panel method), as ``coordinator probe`` evaluates it."""

    def __init__(self, workspace: Workspace, boundary_panels: Optional[int] = None) -> None:
        """Builds the map at ``[map]``'s defaults, as ``coordinator probe``: panels sized by the local feature size, at most perimeter / ``boundary_panels`` long (default 800)."""
    def map(self, points: _Points) -> Tuple[_Array, _Array]:
        """(q, J): q of shape (N, 2), J of shape (N, 2, 2), J[i, a, b] = dq_a/dp_b; NaN outside the free space."""
    @property
    def punctures(self) -> _Array:
        """The punctures Q_k, one per obstacle, shape (M, 2)."""
    @property
    def workspace(self) -> Workspace:
        """The workspace the map was built for."""
    @property
    def panel_count(self) -> int:
        """Panels on the boundary and the obstacles."""

class PlanResult:
    """One row of runs.csv and its path: what ``plan`` and ``Policy.rollout`` return."""

    @property
    def cost(self) -> float:
        """J_path of the path under the common functional."""
    @property
    def cost_native(self) -> float:
        """The method's own cost (HAPF: the integral of Q + gamma W; optimal: T(start)); NaN where none."""
    @property
    def grid_error(self) -> float:
        """optimal's estimate of the error of its J*: abs(T_h - T_2h) for fast marching with extrapolation, 0 when exact (under length); NaN otherwise."""
    @property
    def cost_flown(self) -> float:
        """J with the controller's own u(t) (HAPF methods), else NaN."""
    @property
    def reached(self) -> bool:
        """Whether the path reached the goal."""
    @property
    def status(self) -> str:
        """"ok", "failed" or "timeout"."""
    @property
    def reason(self) -> str:
        """Why the row failed or stopped short; empty otherwise."""
    @property
    def min_clearance(self) -> float:
        """Exact minimum clearance along the path [m]."""
    @property
    def path_length(self) -> float:
        """The path's length [m]."""
    @property
    def plan_s(self) -> float:
        """Wall time of planning this start [s]."""
    @property
    def train_s(self) -> float:
        """Wall time of the method's preparation [s]; NaN where none."""
    @property
    def path(self) -> _Array:
        """The path, shape (N, 2)."""
    @property
    def times(self) -> Optional[_Array]:
        """Simulated times along a rollout, shape (N,); None for the baselines."""
    @property
    def method(self) -> str:
        """The method's name."""
    @property
    def config(self) -> str:
        """The configuration's name."""
    @property
    def seed(self) -> int:
        """The row's seed."""
    @property
    def start_index(self) -> int:
        """The start's index in the sweep (0 for a start it does not list)."""
    @property
    def row(self) -> Dict[str, str]:
        """The whole row as runs.csv writes it: column -> cell text."""

class Policy:
    """A trained policy k(p) of the safe controller u = P(p) k (+ R(p) w with circulation): one of ``POLICY_METHODS``."""

    @staticmethod
    def train(
        sweep: _Path, method: str, seed: int = 0, config: Optional[str] = None, goal: Optional[Sequence[float]] = None
    ) -> "Policy":
        """Trains ``method``'s policy for the sweep's job of ``config`` (default the first), ``seed`` and ``goal`` (default the first)."""
    def velocity(self, points: _Points) -> _Array:
        """u = P(p) k(p) (+ R(p) w(p) with circulation) at points (N, 2), shape (N, 2); NaN outside the free space."""
    def gains(self, points: _Points) -> _Array:
        """k(p) at points (N, 2), shape (N, M + 1): the goal's gain, then one per obstacle."""
    def weights(self, points: _Points) -> Optional[_Array]:
        """The vortex weights w(p), shape (N, M + 1); None without circulation."""
    @property
    def circulation(self) -> bool:
        """Whether the class has the vortex columns R (``[ceiling]``/``[energy] circulation`` > 0)."""
    def value(self, points: _Points) -> _Array:
        """The critic's value relative to the goal, shape (N,); NaN for harmonic and roadmap."""
    def rollout(self, start: Sequence[float]) -> PlanResult:
        """A closed-loop rollout from ``start``: what ``plan`` returns, timings aside."""
    @property
    def method(self) -> str:
        """The method's name."""
    @property
    def config(self) -> str:
        """The configuration's name."""
    @property
    def seed(self) -> int:
        """The seed of its job."""
    @property
    def train_s(self) -> float:
        """Training's wall time [s]; NaN for harmonic."""
    @property
    def goal(self) -> Tuple[float, float]:
        """The goal p0."""
    @property
    def workspace(self) -> Workspace:
        """The workspace."""

def plan(
    sweep: _Path,
    method: str,
    start: Sequence[float],
    seed: int = 0,
    config: Optional[str] = None,
    goal: Optional[Sequence[float]] = None,
) -> PlanResult:
    """Plans one start as ``coordinator plan`` does for that configuration, seed and goal (default: the start's query's)."""

def _run(
    sweep: _Path, out: _Path, workers: Optional[int] = None, resume: bool = False, worker: Optional[List[str]] = None
) -> Dict[str, Any]:
    """The sweep service with workers started as ``worker``; use ``hapf.run``."""

def worker_main(args: List[str]) -> int:
    """The worker's job loop in this process; returns its exit status."""

def _check_results(dir: _Path) -> int:
    """Checks runs.csv in ``dir``; returns its row count."""

def _bench_map_rust(map: HarmonicMap, points: _Points) -> float:
    """Seconds the Rust map loop takes on ``points`` without the binding."""
