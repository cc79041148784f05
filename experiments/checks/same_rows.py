#!/usr/bin/env python3
"""Whether two runs.csv files hold the same rows, column by column by name.

Used to check that a change of code leaves the results of a sweep alone
(issue 18: runs.csv of experiments/thesis.toml is identical before and after
the registry redesign): rows are matched by (config, method, start_index,
seed); every column the two files share is compared as text, except the
wall-clock columns (train_s, plan_s) and the job id (a content hash of the
job's encoding, which changes whenever the job's wire shape does). Columns
only one file has are listed, and must be empty in the file that has them
unless --allow-new names them.

    python3 experiments/checks/same_rows.py OLD/runs.csv NEW/runs.csv [--allow-new circulation,...]

Exit 0 when the rows are the same, 1 with the differences listed.
"""
import argparse
import csv
import sys

SKIP = {"job", "train_s", "plan_s", "_end"}


def rows(path):
    with open(path, newline="") as f:
        r = list(csv.DictReader(f))
    return {(x["config"], x["method"], x["start_index"], x["seed"]): x for x in r}, (list(r[0].keys()) if r else [])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--allow-new", default="", help="comma-separated columns the new file may fill")
    a = ap.parse_args()
    old, old_cols = rows(a.old)
    new, new_cols = rows(a.new)
    allowed = set(filter(None, a.allow_new.split(",")))
    problems = []
    if old.keys() != new.keys():
        problems.append(f"rows only in old: {sorted(old.keys() - new.keys())[:5]}; only in new: {sorted(new.keys() - old.keys())[:5]}")
    shared = [c for c in old_cols if c in new_cols and c not in SKIP]
    for c in [c for c in new_cols if c not in old_cols and c not in allowed]:
        filled = [k for k, v in new.items() if v[c] != ""]
        if filled:
            problems.append(f"new column `{c}` is filled in {len(filled)} rows, e.g. {filled[0]}")
    for c in [c for c in old_cols if c not in new_cols and c not in SKIP]:
        filled = [k for k, v in old.items() if v[c] != ""]
        if filled:
            problems.append(f"column `{c}` is gone but was filled in {len(filled)} rows")
    diffs = 0
    for k in sorted(old.keys() & new.keys()):
        for c in shared:
            if old[k][c] != new[k][c]:
                diffs += 1
                if diffs <= 20:
                    problems.append(f"{k} {c}: {old[k][c]!r} -> {new[k][c]!r}")
    print(f"{len(old)} rows old, {len(new)} new, {len(shared)} shared columns compared, {diffs} differing cells")
    for p in problems:
        print("  " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
