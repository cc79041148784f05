#!/usr/bin/env python3
"""Safety and reach of every row of a runs.csv, per method (issue 28: 1,000
random starts on OMPL's workspace for ceiling and harmonic).

    python3 experiments/checks/safety.py DIR/runs.csv [--methods ceiling,harmonic]

Prints, per method, how many rows reached the goal, how many ended with a
reason (grouped by its first words), and the least clearance. Exit 1 when a
row has clearance <= 0 or ended without a reason, else 0.
"""
import argparse
import collections
import csv
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs")
    ap.add_argument("--methods", default="")
    a = ap.parse_args()
    want = set(filter(None, a.methods.split(",")))
    rows = [r for r in csv.DictReader(open(a.runs, newline="")) if not want or r["method"] in want]
    bad = 0
    by = collections.defaultdict(list)
    for r in rows:
        by[r["method"]].append(r)
    for m, rs in sorted(by.items()):
        reached = sum(r["reached"] == "1" for r in rs)
        reasons = collections.Counter(" ".join(r["reason"].split()[:2]) for r in rs if r["reached"] != "1")
        clear = [float(r["min_clearance"]) for r in rs if r["min_clearance"] not in ("", "nan")]
        least = min(clear) if clear else float("nan")
        touching = sum(c <= 0 for c in clear)
        silent = sum(1 for r in rs if r["reached"] != "1" and not r["reason"].strip())
        bad += touching + silent
        print(f"{m}: {reached}/{len(rs)} reached, least clearance {least:.4g} m, {touching} at clearance <= 0, {silent} unreached without a reason")
        for why, n in reasons.most_common():
            print(f"    {n:5d}  {why} ...")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
