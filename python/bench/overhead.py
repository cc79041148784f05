"""The bindings' overhead, as ratios measured in one run (not a test).

1. HarmonicMap.map on 10^6 points against the Rust map on the same points:
   `_bench_map_rust` times the same parallel loop inside the extension
   without numpy conversion or the call's thread (target: within 1.2x).
   Alternated, 3 pairs after a warm-up, medians.
2. One `plan` of `ceiling` from Python against `coordinator plan`'s plan_s
   for the same start (target: within 10%): the row's plan_s (measured by
   the same code around the rollout) and the Python call's wall time beyond
   its train_s, against runs.csv's plan_s of a `coordinator plan` of the
   same sweep with only `ceiling`.

    python python/bench/overhead.py [--points N]
"""

import argparse
import re
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import hapf

ROOT = Path(__file__).resolve().parents[2]
SWEEP = ROOT / "experiments" / "thesis.toml"


def bench_map(n: int) -> None:
    ws = hapf.Workspace.from_toml(ROOT / "experiments" / "workspaces" / "thesis_square.toml")
    m = hapf.HarmonicMap(ws)
    rng = np.random.default_rng(7)
    pts = rng.uniform(-5, 5, size=(n, 2))
    m.map(pts[:1000])
    py_t, rs_t = [], []
    for _ in range(3):
        t = time.perf_counter()
        m.map(pts)
        py_t.append(time.perf_counter() - t)
        rs_t.append(hapf._hapf._bench_map_rust(m, pts))
    p, r = statistics.median(py_t), statistics.median(rs_t)
    print(f"map, {n} points: Python {p:.3f} s, Rust {r:.3f} s, ratio {p / r:.3f} (pairs: {', '.join(f'{a / b:.3f}' for a, b in zip(py_t, rs_t))})")


def bench_plan() -> None:
    coordinator = ROOT / "target" / "release" / "coordinator"
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "workspaces").mkdir()
        shutil.copy(ROOT / "experiments" / "workspaces" / "thesis_square.toml", d / "workspaces")
        text = SWEEP.read_text()
        text, n = re.subn(r"(?m)^methods = \[.*\]$", 'methods = ["ceiling"]', text)
        assert n == 1, "thesis.toml has one methods line"
        sweep = d / "ceiling.toml"
        sweep.write_text(text)
        subprocess.run([str(coordinator), "plan", str(sweep), "--out", str(d / "out")], check=True, capture_output=True)
        import csv

        rows = list(csv.DictReader(open(d / "out" / "runs.csv")))
        starts = hapf.Sweep.load(sweep).starts
        hapf.plan(sweep, "ceiling", starts[0])  # warm-up: the map
        for i, row in enumerate(rows):
            t = time.perf_counter()
            r = hapf.plan(sweep, "ceiling", starts[i])
            wall = time.perf_counter() - t
            cli = float(row["plan_s"])
            print(
                f"ceiling from ({starts[i][0]:g}, {starts[i][1]:g}): coordinator plan_s {cli * 1e3:.1f} ms; "
                f"Python row plan_s {r.plan_s * 1e3:.1f} ms (ratio {r.plan_s / cli:.3f}); "
                f"Python call {wall * 1e3:.0f} ms = train_s {r.train_s * 1e3:.0f} ms + plan_s + {1e3 * (wall - r.train_s - r.plan_s):.0f} ms else "
                f"(wall - train_s over plan_s: {(wall - r.train_s) / cli:.3f})"
            )


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=1_000_000)
    a = ap.parse_args()
    bench_map(a.points)
    bench_plan()
