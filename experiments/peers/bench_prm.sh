#!/usr/bin/env bash
# Side-by-side benchmark of issue 18: hapf's prm_star against OMPL's C++
# PRMstar (Debian libompl-dev) on the thesis scenario, same starts, seeds and
# milestone budgets, one single-threaded process at a time, alternating.
#
#     apt-get install -y libompl-dev libboost-dev libeigen3-dev   # once
#     experiments/peers/bench_prm.sh [SEEDS="$(seq 1 24)"] [BUDGETS="2000 5000 20000"]
#
# Both sides: beta = rho = u_max = 1, exact segment costs and collision checks
# (ompl_thesis_problem.h is the RRTstar benchmark's problem), milestones
# uniform in the free space, k = ceil(e (1 + 1/d) ln n) nearest with n
# counting the new milestone, the goal joined after the milestones and the
# start after the goal, the cheapest roadmap path between them.
# Seconds, per process (one start, one seed, one budget):
# - build: OMPL growRoadmap to the budget; hapf Roadmap::build, which also
#   joins the goal and runs the Dijkstra from it (so hapf's build does more
#   than OMPL's: the ratio is conservative);
# - query: OMPL adds goal and start and runs A*; hapf joins the start.
# Both processes are pinned to CPU 0 (taskset) and alternate run by run, so
# background load hits both alike; still, re-measure on a quiet machine.
# Output: raw rows in $OUT/prm_runs.csv and a table per budget and start:
# build seconds (mean) per side and their ratio, mean cost (± standard error
# over seeds) per side, and cost ours/OMPL - 1 of the means; then the same
# pooled over the four starts.
# Not part of CI or cargo test; build products go to $OUT (default /tmp).
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-/tmp/hapf_bench}
SEEDS=${SEEDS:-"$(seq 1 24)"}   # OMPL's RNG refuses seed 0
BUDGETS=${BUDGETS:-"2000 5000 20000"}
mkdir -p "$OUT"

echo "== build" >&2
g++ -O2 -std=c++17 -I/usr/include/ompl-1.5 -I/usr/include/eigen3 \
    experiments/peers/ompl_prmstar_bench.cpp -o "$OUT/ompl_prmstar_bench" -lompl
cargo build --release -q -p hapf-algorithms --example prm_bench
cp target/release/examples/prm_bench "$OUT/prm_bench"   # immune to concurrent rebuilds
OURS=$OUT/prm_bench

echo "== machine: $(nproc) cores, $(uptime)" >&2
echo "== OMPL $(dpkg-query -W -f='${Version}' libompl-dev 2>/dev/null || echo '?'), $(g++ --version | head -1), $(rustc --version)" >&2

STARTS=("-4 0" "0 4" "1 -4" "4 -4")
echo "side,budget,start_x,start_y,seed,milestones,build_s,query_s,cost,edges" > "$OUT/prm_runs.csv"
for n in $BUDGETS; do
  for s in $SEEDS; do
    for i in 0 1 2 3; do
      read -r sx sy <<< "${STARTS[$i]}"
      echo "ompl,$n,$(taskset -c 0 "$OUT/ompl_prmstar_bench" "$sx" "$sy" "$s" "$n")" >> "$OUT/prm_runs.csv"
      echo "ours,$n,$(taskset -c 0 "$OURS" "$i" "$s" "$n")" >> "$OUT/prm_runs.csv"
    done
  done
done
echo "== load after: $(uptime)" >&2

python3 - "$OUT/prm_runs.csv" <<'PY'
import csv, math, statistics as st, sys
rows = list(csv.DictReader(open(sys.argv[1])))
groups = {}
for r in rows:
    groups.setdefault((int(r["budget"]), r["start_x"] + "," + r["start_y"]), {"ours": [], "ompl": []})[r["side"]].append(r)
    groups.setdefault((int(r["budget"]), "all"), {"ours": [], "ompl": []})[r["side"]].append(r)
def se(xs): return st.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else float("nan")
print(f"{'N':>6} {'start':>8} {'runs':>4} | {'ours build s':>12} {'OMPL build s':>12} {'OMPL/ours':>9} | {'ours cost':>16} {'OMPL cost':>16} | cost ours/OMPL-1")
for (n, start), g in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1] == "all")):
    a, b = [float(r["cost"]) for r in g["ours"]], [float(r["cost"]) for r in g["ompl"]]
    ta, tb = st.mean(float(r["build_s"]) for r in g["ours"]), st.mean(float(r["build_s"]) for r in g["ompl"])
    if start == "all":
        # Pooled over starts: the mean of the per-start relative differences.
        rel = st.mean(st.mean(float(r["cost"]) for r in groups[(n, s)]["ours"]) / st.mean(float(r["cost"]) for r in groups[(n, s)]["ompl"]) - 1
                      for (m, s) in groups if m == n and s != "all")
        print(f"{n:>6} {'(all)':>8} {len(a):>4} | {ta:>12.4f} {tb:>12.4f} {tb/ta:>9.2f} | {'':>16} {'':>16} | {100*rel:+.3f}% (mean over starts)")
        continue
    rel, rel_se = st.mean(a) / st.mean(b) - 1, math.hypot(se(a), se(b)) / st.mean(b)
    print(f"{n:>6} {'('+start+')':>8} {len(a):>4} | {ta:>12.4f} {tb:>12.4f} {tb/ta:>9.2f} | "
          f"{st.mean(a):>8.4f}±{se(a):.4f} {st.mean(b):>8.4f}±{se(b):.4f} | {100*rel:+.3f}% ± {100*rel_se:.3f}%")
print("(build s: mean wall seconds per roadmap; ±: standard error of the mean over seeds)")
PY
