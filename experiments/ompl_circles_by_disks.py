#!/usr/bin/env python3
"""Reach and median gap of `harmonic` and `ceiling` on OMPL's circles with
10, 20, 35 and all 70 disks (issue 28's scaling table).

    python3 experiments/ompl_circles_by_disks.py [--queries 20] [--disks 10,20,35,70] [--coordinator PATH]

Imports tests/fixtures/ompl_circles/ with `coordinator import ompl-circles`
(1 m margin), keeps the first N disks of the workspace (the bounds stay
those of all 70, so every query stays inside them), runs the first Q
queries that are free in every subset with harmonic, ceiling and optimal,
and prints one line per (N, method): reached, median and worst gap to
T(start) (optimal's cost_native, as the report's gap), median plan_s.
"""
import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--disks", default="10,20,35,70")
    ap.add_argument("--coordinator", default=os.path.join(ROOT, "target/release/coordinator"))
    ap.add_argument("--workers", default="2")
    a = ap.parse_args()
    fx = os.path.join(ROOT, "tests/fixtures/ompl_circles")
    tmp = tempfile.mkdtemp(prefix="hapf-by-disks-")
    imp = os.path.join(tmp, "import")
    subprocess.run([a.coordinator, "import", "ompl-circles", f"{fx}/circle_obstacles.txt", f"{fx}/circle_queries.txt", "--out", imp], check=True)
    ws = tomllib.load(open(os.path.join(imp, "workspace.toml"), "rb"))
    sweep = tomllib.load(open(os.path.join(imp, "sweep.toml"), "rb"))
    disks = [o["disk"] for o in ws["obstacle"]]
    queries = sweep["queries"][: a.queries]
    print("disks method reached median_gap worst_gap median_plan_s")
    for n in [int(x) for x in a.disks.split(",")]:
        d = os.path.join(tmp, f"n{n}")
        os.makedirs(d)
        with open(os.path.join(d, "workspace.toml"), "w") as f:
            f.write(f'name = "ompl-circles-{n}"\n[boundary]\npolygon = {ws["boundary"]["polygon"]}\n')
            for o in disks[:n]:
                f.write(f'[[obstacle]]\ndisk = {{ center = {o["center"]}, radius = {o["radius"]} }}\n')
        with open(os.path.join(d, "sweep.toml"), "w") as f:
            f.write(f'name = "by_disks_{n}"\nworkspace = "workspace.toml"\nmethods = ["harmonic", "ceiling", "optimal"]\nseeds = [0]\n')
            f.write("queries = [\n" + "".join(f"    {q},\n" for q in queries) + "]\n")
            f.write("[cost]\nbeta = [1.0]\nrho = [1.0]\nu_max = [1.0]\n[optimal]\nresolution = 0.03\n[ceiling]\ncirculation = [3.0e7]\n")
        out = os.path.join(d, "out")
        subprocess.run([a.coordinator, "run", os.path.join(d, "sweep.toml"), "--out", out, "--workers", a.workers], check=True, stdout=subprocess.DEVNULL)
        rows = list(csv.DictReader(open(os.path.join(out, "runs.csv"), newline="")))
        jstar = {r["start_index"]: float(r["cost_native"]) for r in rows if r["method"] == "optimal" and r["cost_native"]}
        for m in ["harmonic", "ceiling"]:
            rs = [r for r in rows if r["method"] == m]
            gaps = sorted(float(r["cost"]) / jstar[r["start_index"]] - 1 for r in rs if r["reached"] == "1" and r["start_index"] in jstar)
            med = f"{100 * statistics.median(gaps):.2f}%" if gaps else "-"
            worst = f"{100 * gaps[-1]:.2f}%" if gaps else "-"
            plan = statistics.median(float(r["plan_s"]) for r in rs) if rs else float("nan")
            print(f"{n} {m} {sum(r['reached'] == '1' for r in rs)}/{len(rs)} {med} {worst} {plan:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
