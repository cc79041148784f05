#!/usr/bin/env python3
"""Fast marching against scikit-fmm on the same grid (DESIGN.md section 9).

The peer: scikit-fmm's second-order solver (`skfmm.travel_time(..., order=2)`)
on the thesis square of experiments/workspaces/thesis_square.toml (10 m, three
disks) with the speed 1/c(p) of DESIGN.md section 8, beta = rho = u_max = 1 and
goal (1, 1):

    c = 2 r            for r <= 1 (= u_max sqrt(rho/beta)),
    c = r^2 + 1        otherwise,       r = |p - goal|.

Same grid as hapf's `eikonal::solve` at spacing h: the nodes x0 + i h of the
workspace's bounding box, obstacles and the outer boundary masked. The front
starts on the circle of radius 3h around the goal (hapf seeds that disk with
the exact value). Only the `travel_time` call is timed (the numpy set-up is
reported apart); hapf's time is the criterion median of
`fast_marching/solve_h<h>` from algorithms/benches/baselines.rs, which includes
building the free-space mask and the rate, so the comparison is conservative
for hapf.

Usage (quiet machine; nothing else building):
    pip install scikit-fmm numpy
    python3 experiments/peers/bench_fmm.py            # runs the cargo bench too
    python3 experiments/peers/bench_fmm.py --no-cargo # reuse target/criterion
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np
import skfmm

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# experiments/workspaces/thesis_square.toml, copied: (centre x, centre y, radius).
DISKS = [(-2.0, 0.5, 1.0), (0.5, 2.5, 0.8), (2.5, -1.5, 1.0)]
BOX = (-5.0, -5.0, 5.0, 5.0)
GOAL = (1.0, 1.0)


def problem(h):
    """phi (masked), speed and the node coordinates, as hapf's grid has them."""
    x0, y0, x1, y1 = BOX
    nx = int(np.ceil((x1 - x0) / h)) + 1
    ny = int(np.ceil((y1 - y0) / h)) + 1
    x = x0 + np.arange(nx) * h
    y = y0 + np.arange(ny) * h
    X, Y = np.meshgrid(x, y)  # row-major, y outer, like Field::t
    r = np.hypot(X - GOAL[0], Y - GOAL[1])
    c = np.where(r <= 1.0, 2.0 * r, r * r + 1.0)
    speed = 1.0 / np.maximum(c, h)  # finite inside the seeded disk, where it does not matter
    blocked = (X <= x0) | (X >= x1) | (Y <= y0) | (Y >= y1)
    for cx, cy, rad in DISKS:
        blocked |= np.hypot(X - cx, Y - cy) <= rad
    phi = np.ma.MaskedArray(r - 3.0 * h, mask=blocked)
    return phi, speed, X, Y


def bench_skfmm(h, repeats):
    setup, solve = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        phi, speed, X, Y = problem(h)
        t1 = time.perf_counter()
        tt = skfmm.travel_time(phi, speed, dx=h, order=2)
        t2 = time.perf_counter()
        setup.append(t1 - t0)
        solve.append(t2 - t1)
    # Sanity: T from the start (-4, 0) plus the seeded disk's r^2 is near hapf's 54.8.
    i, j = int(round((-4.0 - BOX[0]) / h)), int(round((0.0 - BOX[1]) / h))
    return statistics.median(setup), statistics.median(solve), float(tt[j, i]) + (3.0 * h) ** 2, phi.shape


def hapf_median(h, run_cargo):
    name = f"solve_h{h}"
    if run_cargo:
        env = dict(os.environ)
        subprocess.run(
            ["cargo", "bench", "-p", "hapf-algorithms", "--bench", "baselines", "--", f"fast_marching/{name}$"],
            cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL,
        )
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    path = os.path.join(target, "criterion", "fast_marching", name, "new", "estimates.json")
    with open(path) as f:
        return json.load(f)["median"]["point_estimate"] * 1e-9


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", type=float, default=0.01)
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--no-cargo", action="store_true", help="read the last criterion result instead of running the bench")
    args = ap.parse_args()
    setup, peer, t_start, shape = bench_skfmm(args.h, args.repeats)
    ours = hapf_median(args.h, not args.no_cargo)
    print(f"grid {shape[1]} x {shape[0]} nodes, h = {args.h} m, thesis square, goal {GOAL}")
    print(f"scikit-fmm {skfmm.__version__} travel_time order=2: median {peer:.3f} s over {args.repeats} (numpy set-up {setup:.3f} s apart)")
    print(f"scikit-fmm T(-4, 0) + (3h)^2 = {t_start:.3f}  (sanity; hapf's extrapolated T is 54.81)")
    print(f"hapf eikonal::solve (criterion median, mask and rate included): {ours:.3f} s")
    print(f"ratio hapf / scikit-fmm = {ours / peer:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
