#!/usr/bin/env python3
"""Runs OMPL's RRT* on a hapf sweep file's workspace, goal and starts, under
hapf's common functional (DESIGN.md section 8), and writes rows in runs.csv's
columns with method `ompl_rrt_star`, so both can go in one table.

    pip install ompl            # 2.0.1 installed and ran here (Python 3.11)
    python3 experiments/peers/ompl_rrtstar.py experiments/thesis.toml \
        --out ompl_runs.csv [--iterations 20000 | --time 5] [--seeds 0 1 2]

Settings are OMPL's RRTstar defaults (k-nearest, rewire factor 1.1, range =
0.2 x maximum extent, goal bias 0.05), as hapf's `rrt_star` uses. The goal is
p0 exactly (a GoalState with OMPL's default threshold).

Cost: the Python bindings never call a Python `stateCost` override on
StateCostIntegralObjective (the cost silently becomes path length), so the
objective here subclasses OptimizationObjective and overrides both stateCost
and motionCost; motionCost is the exact segment integral of c(p) (a port of
algorithms/src/cost.rs). Collision checks: a Python MotionValidator doing the
same exact segment tests as hapf (disks: point-segment distance; polygons and
the boundary: segment intersection).

Caveat: every cost and collision callback crosses into Python, so this peer
is several times slower per iteration than OMPL's C++ (Debian libompl-dev);
compare costs at equal iterations, not iterations per second. Not in CI.

Measured here (ompl 2.0.1 from pip, thesis.toml, beta = rho = u_max = 1,
20000 iterations, one run each): costs 54.9985, 16.2043, 46.3341, 77.8072
for the four starts, 10-12 s per start (about 1.8k iterations/s, Python
callbacks). hapf's rrt_star at 20000 iterations, mean of seeds 0-4: 55.011,
16.214, 46.3333, 77.900, at about 27k iterations/s.
"""
import argparse
import csv
import math
import pathlib
import sys
import time
import tomllib

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

COLUMNS = ["job", "config", "workspace", "method", "seed", "grid", "overlap", "beta", "gamma", "rho", "u_max",
           "samples", "learning_rate", "k_floor", "k_cap", "barrier", "start_index", "start_x", "start_y", "goal_x", "goal_y", "status", "reason",
           "reached", "cost", "cost_flown", "cost_native", "path_length", "min_clearance", "final_distance",
           "max_speed", "sim_time", "iterations", "train_s", "plan_s"]


class Quadratic:
    """J_path = integral of c(p) ds, c = 2 sqrt(br) r below r_cap = u sqrt(r/b), b r^2/u + r u above."""

    def __init__(self, beta, rho, u_max, goal):
        self.beta, self.rho, self.u, self.goal = beta, rho, u_max, goal
        self.k = 2.0 * math.sqrt(beta * rho)
        self.rc = u_max * math.sqrt(rho / beta) if beta > 0 else math.inf

    @staticmethod
    def int_r(lo, hi, h):
        if hi <= lo:
            return 0.0
        if h * h == 0.0:
            return 0.5 * (hi * abs(hi) - lo * abs(lo))
        f = lambda t: 0.5 * (t * math.hypot(t, h) + h * h * math.asinh(t / h))
        return f(hi) - f(lo)

    def capped(self, lo, hi, h):
        if hi <= lo:
            return 0.0
        n = hi - lo
        return self.beta * (n * (lo * lo + lo * hi + hi * hi) / 3.0 + h * h * n) / self.u + self.rho * self.u * n

    def segment(self, a, b):
        dx, dy = b[0] - a[0], b[1] - a[1]
        n = math.hypot(dx, dy)
        if n == 0.0:
            return 0.0
        ex, ey = dx / n, dy / n
        px, py = a[0] - self.goal[0], a[1] - self.goal[1]
        t1 = px * ex + py * ey
        t2 = t1 + n
        h = abs(ex * py - ey * px)
        if h >= self.rc:
            return self.capped(t1, t2, h)
        tc = math.sqrt(self.rc * self.rc - h * h) if math.isfinite(self.rc) else math.inf
        lo, hi = max(t1, -tc), min(t2, tc)
        if hi <= lo:
            return self.capped(t1, t2, h)
        return self.k * self.int_r(lo, hi, h) + self.capped(t1, min(t2, lo), h) + self.capped(max(t1, hi), t2, h)


def seg_intersect(a, b, c, d):
    o = lambda p, q, r: (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    d1, d2, d3, d4 = o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True
    inb = lambda p, q, r: min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])
    return (d1 == 0 and inb(c, d, a)) or (d2 == 0 and inb(c, d, b)) or (d3 == 0 and inb(a, b, c)) or (d4 == 0 and inb(a, b, d))


def point_seg_dist(p, a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    l2 = dx * dx + dy * dy
    t = 0.0 if l2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def in_poly(p, poly):
    inside = False
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        if (a[1] > p[1]) != (b[1] > p[1]) and p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]):
            inside = not inside
    return inside


def edges(poly):
    return [(poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly))]


class World:
    def __init__(self, ws):
        self.boundary = ws["boundary"]["polygon"]
        self.disks = [(o["disk"]["center"], o["disk"]["radius"]) for o in ws.get("obstacle", []) if "disk" in o]
        self.polys = [o["polygon"] for o in ws.get("obstacle", []) if "polygon" in o]

    def point_free(self, p):
        if not in_poly(p, self.boundary) or any(math.dist(p, c) <= r for c, r in self.disks):
            return False
        return not any(in_poly(p, q) for q in self.polys)

    def segment_free(self, a, b):
        if not in_poly(a, self.boundary) or any(seg_intersect(a, b, c, d) for c, d in edges(self.boundary)):
            return False
        if any(point_seg_dist(c, a, b) <= r for c, r in self.disks):
            return False
        for q in self.polys:
            if in_poly(a, q) or in_poly(b, q) or any(seg_intersect(a, b, c, d) for c, d in edges(q)):
                return False
        return True

    def clearance(self, a, b):
        def seg_seg(c, d):
            return 0.0 if seg_intersect(a, b, c, d) else min(point_seg_dist(a, c, d), point_seg_dist(b, c, d),
                                                             point_seg_dist(c, a, b), point_seg_dist(d, a, b))
        c = min(seg_seg(*e) for e in edges(self.boundary))
        c = min([c] + [point_seg_dist(o, a, b) - r for o, r in self.disks])
        for q in self.polys:
            c = min([c] + [seg_seg(*e) for e in edges(q)])
        return c


def xy(s):
    return (s[0], s[1])


class Objective(ob.OptimizationObjective):
    def __init__(self, si, q):
        super().__init__(si)
        self.q = q

    def stateCost(self, s):
        return ob.Cost(0.0)

    def motionCost(self, s1, s2):
        return ob.Cost(self.q.segment(xy(s1), xy(s2)))


class Validator(ob.MotionValidator):
    def __init__(self, si, world):
        super().__init__(si)
        self.world = world

    def checkMotion(self, s1, s2):
        return self.world.segment_free(xy(s1), xy(s2))


def run_one(world, bbox, q, start, goal, seed, iterations, seconds):
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, bbox[0]); bounds.setLow(1, bbox[1]); bounds.setHigh(0, bbox[2]); bounds.setHigh(1, bbox[3])
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: world.point_free(xy(s)))
    validator = Validator(si, world)
    si.setMotionValidator(validator)
    si.setup()
    s0, s1 = space.allocState(), space.allocState()
    s0[0], s0[1] = start
    s1[0], s1[1] = goal
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(s0, s1)
    objective = Objective(si, q)
    pdef.setOptimizationObjective(objective)
    planner = og.RRTstar(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    t0 = time.perf_counter()
    if iterations:
        ptc = ob.PlannerTerminationCondition(lambda: planner.numIterations() >= iterations)
        status = planner.solve(ptc)
    else:
        status = planner.solve(seconds)
    wall = time.perf_counter() - t0
    its = planner.numIterations()
    if not pdef.hasExactSolution():
        return dict(status="ok", reason=f"no exact solution ({status})", reached="false", iterations=its, plan_s=wall)
    path = pdef.getSolutionPath()
    pts = [xy(path.getState(i)) for i in range(path.getStateCount())]
    cost = sum(q.segment(a, b) for a, b in zip(pts, pts[1:]))
    return dict(status="ok", reason="", reached="true", cost=cost,
                path_length=sum(math.dist(a, b) for a, b in zip(pts, pts[1:])),
                min_clearance=min(world.clearance(a, b) for a, b in zip(pts, pts[1:])),
                final_distance=math.dist(pts[-1], goal), iterations=its, plan_s=wall)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=pathlib.Path)
    ap.add_argument("--out", type=pathlib.Path, required=True)
    ap.add_argument("--iterations", type=int, default=0, help="iteration budget (default: the sweep's [rrt_star].iterations)")
    ap.add_argument("--time", type=float, default=0.0, help="time budget [s] instead of iterations")
    ap.add_argument("--seeds", type=int, nargs="*", help="default: the sweep's seeds")
    a = ap.parse_args()
    sweep = tomllib.loads(a.sweep.read_text())
    ws_path = (a.sweep.parent / sweep["workspace"]).resolve()
    ws = tomllib.loads(ws_path.read_text())
    world = World(ws)
    b = ws["boundary"]["polygon"]
    bbox = (min(p[0] for p in b), min(p[1] for p in b), max(p[0] for p in b), max(p[1] for p in b))
    iterations = a.iterations or (0 if a.time else sweep.get("rrt_star", {}).get("iterations", 20000))
    goal = tuple(sweep["goal"])
    seeds = a.seeds if a.seeds is not None else sweep.get("seeds", [0])
    cost = sweep.get("cost", {})
    # OMPL seeds its RNG once per process (0 is rejected), so the runs form one
    # deterministic sequence given the seed list; `seed` in a row is a label.
    ou.RNG.setSeed(seeds[0] + 1 if seeds else 1)
    with a.out.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS, restval="")
        w.writeheader()
        for beta in cost.get("beta", [1.0]):
            for rho in cost.get("rho", [1.0]):
                for u in cost.get("u_max", [1.0]):
                    q = Quadratic(beta, rho, u, goal)
                    config = f"ompl_b{beta:g}_r{rho:g}_u{u:g}"
                    for seed in seeds:
                        for i, s in enumerate(sweep["starts"]):
                            row = run_one(world, bbox, q, tuple(s), goal, seed, iterations, a.time)
                            row.update(job=f"ompl-{seed}", config=config, workspace=ws["name"], method="ompl_rrt_star",
                                       seed=seed, beta=beta, rho=rho, u_max=u, start_index=i, start_x=s[0], start_y=s[1],
                                       goal_x=goal[0], goal_y=goal[1])
                            w.writerow(row)
                            fh.flush()
                            print(f"seed {seed} start {i}: cost {row.get('cost', float('nan')):.4f} "
                                  f"iterations {row['iterations']} in {row['plan_s']:.2f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
