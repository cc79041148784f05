#!/usr/bin/env python3
"""A fresh random disk field and a sweep over it (issue 28's held-out
workspaces: 140 disks in 20 m, 400 in 40 m, gaps >= 0.09 m).

    python3 experiments/random_disk_field.py --seed S --side 20 --disks 140 --gap 0.09 --out DIR [--starts 8]

Disks of radius in [0.25, 0.6] m by rejection sampling, every pair and
every disk and wall at least GAP apart (the distribution of
hapf_proto::fixtures::random_disk_field, drawn here with Python's own
generator, so its fields are not the tests' ones). Writes DIR/workspace.toml
and DIR/sweep.toml: harmonic, ceiling, roadmap, energy and optimal from
STARTS seeded random starts to a random free goal, seed 0.
"""
import argparse
import math
import os
import random


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--side", type=float, default=20.0)
    ap.add_argument("--disks", type=int, default=140)
    ap.add_argument("--gap", type=float, default=0.09)
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    h = a.side / 2
    disks = []
    for _ in range(10_000_000):
        if len(disks) == a.disks:
            break
        r = rng.uniform(0.25, 0.6)
        x, y = rng.uniform(-h + r + a.gap, h - r - a.gap), rng.uniform(-h + r + a.gap, h - r - a.gap)
        if all(math.hypot(x - u, y - v) - r - s >= a.gap for u, v, s in disks):
            disks.append((x, y, r))
    if len(disks) < a.disks:
        raise SystemExit(f"only {len(disks)} disks fit")
    while True:
        g = (rng.uniform(-h + 0.5, h - 0.5), rng.uniform(-h + 0.5, h - 0.5))
        if all(math.hypot(g[0] - u, g[1] - v) - s >= 0.5 for u, v, s in disks):
            break
    os.makedirs(a.out, exist_ok=True)
    name = f"disks{a.disks}_side{a.side:g}_seed{a.seed}"
    with open(os.path.join(a.out, "workspace.toml"), "w") as f:
        f.write(f'name = "{name}"\n[boundary]\npolygon = [[{-h}, {-h}], [{h}, {-h}], [{h}, {h}], [{-h}, {h}]]\n')
        for x, y, r in disks:
            f.write(f"[[obstacle]]\ndisk = {{ center = [{x!r}, {y!r}], radius = {r!r} }}\n")
    with open(os.path.join(a.out, "sweep.toml"), "w") as f:
        f.write(f'''name = "{name}"
workspace = "workspace.toml"
goal = [{g[0]!r}, {g[1]!r}]
methods = ["harmonic", "ceiling", "roadmap", "energy", "optimal"]
seeds = [0]

[random_starts]
count = {a.starts}
seed = {a.seed}
min_clearance = 0.1

[cost]
beta = [1.0]
rho = [1.0]
u_max = [1.0]
''')
    print(f"{a.out}: {len(disks)} disks, goal {g[0]:.3f}, {g[1]:.3f}")


if __name__ == "__main__":
    main()
