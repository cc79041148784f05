#!/usr/bin/env bash
# Side-by-side benchmark of issue 4: hapf's rrt_star against OMPL's C++
# RRTstar (Debian libompl-dev) on the thesis scenario, same starts, seeds and
# iteration budgets, one single-threaded process at a time, interleaved.
#
#     apt-get install -y libompl-dev libboost-dev libeigen3-dev   # once
#     experiments/peers/bench_rrt.sh [SEEDS="1 2 3"] [BUDGETS="20000 5000"]
#
# Both sides: beta = rho = u_max = 1, exact segment costs and collision checks,
# k-nearest, rewire factor 1.1, range 0.2 x extent, goal bias 0.05, goal p0.
# Seconds: wall time of the planning call only (OMPL `solve`, hapf `plan`).
# Both processes are pinned to CPU 0 (taskset) and alternate run by run, so
# background load hits both alike; still, run it on a quiet machine.
# Output: raw rows in $OUT/runs.csv and a table per budget and start:
# iterations/s and mean cost (± standard error over seeds) for each side,
# ours/OMPL iterations/s, and cost ours/OMPL - 1 of the means.
# Not part of CI or cargo test; build products go to $OUT (default /tmp).
#
# Known differences from OMPL 1.5.2's RRTstar (checked by `--check`):
# - OMPL connects a k-nearest neighbour only if it is closer than the range;
#   hapf's rrt_star connects any of the k nearest (so it can find the exact
#   straight line from (1,-4), cost 139/3, which OMPL approaches from above).
# - OMPL stops goal-biased sampling once the goal vertex is in the tree
#   (GoalState::maxSampleCount() = 1); hapf's rrt_star keeps drawing the goal
#   with probability 0.05 and skips those draws as duplicates (cheap, but
#   counted as iterations, as OMPL counts every loop).
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-/tmp/hapf_bench}
SEEDS=${SEEDS:-"1 2 3"}          # OMPL's RNG refuses seed 0
BUDGETS=${BUDGETS:-"20000 5000"}
mkdir -p "$OUT"

echo "== build" >&2
g++ -O2 -std=c++17 -I/usr/include/ompl-1.5 -I/usr/include/eigen3 \
    experiments/peers/ompl_rrtstar_bench.cpp -o "$OUT/ompl_rrtstar_bench" -lompl
cargo build --release -q -p hapf-algorithms --example rrt_bench
cp target/release/examples/rrt_bench "$OUT/rrt_bench"   # immune to concurrent rebuilds
OURS=$OUT/rrt_bench

echo "== check: OMPL objective on a straight line vs the closed form" >&2
"$OUT/ompl_rrtstar_bench" --check >&2

echo "== machine: $(nproc) cores, $(uptime)" >&2
echo "== OMPL $(dpkg-query -W -f='${Version}' libompl-dev 2>/dev/null || echo '?'), $(g++ --version | head -1), $(rustc --version)" >&2

STARTS=("-4 0" "0 4" "1 -4" "4 -4")
echo "side,budget,start_x,start_y,seed,iterations,seconds,cost" > "$OUT/runs.csv"
for n in $BUDGETS; do
  for i in 0 1 2 3; do
    read -r sx sy <<< "${STARTS[$i]}"
    for s in $SEEDS; do
      echo "ompl,$n,$(taskset -c 0 "$OUT/ompl_rrtstar_bench" "$sx" "$sy" "$s" "$n")" >> "$OUT/runs.csv"
      echo "ours,$n,$(taskset -c 0 "$OURS" "$i" "$s" "$n")" >> "$OUT/runs.csv"
    done
  done
done
echo "== load after: $(uptime)" >&2

python3 - "$OUT/runs.csv" <<'EOF'
import csv, math, statistics as st, sys
rows = list(csv.DictReader(open(sys.argv[1])))
groups = {}
for r in rows:
    groups.setdefault((int(r["budget"]), r["start_x"], r["start_y"]), {"ours": [], "ompl": []})[r["side"]].append(r)
def ips(rs): return sum(int(r["iterations"]) for r in rs) / sum(float(r["seconds"]) for r in rs)
def costs(rs): return [float(r["cost"]) for r in rs]
def se(xs): return st.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else float("nan")
print(f"{'N':>6} {'start':>8} | {'ours it/s':>9} {'OMPL it/s':>9} {'ratio':>5} | {'ours cost':>16} {'OMPL cost':>16} | cost ours/OMPL-1")
for (n, x, y), g in sorted(groups.items(), key=lambda kv: (-kv[0][0], list(groups).index(kv[0]))):
    a, b = costs(g["ours"]), costs(g["ompl"])
    rel, rel_se = st.mean(a) / st.mean(b) - 1, math.hypot(se(a), se(b)) / st.mean(b)
    print(f"{n:>6} {'('+x+','+y+')':>8} | {ips(g['ours']):>9.0f} {ips(g['ompl']):>9.0f} {ips(g['ours'])/ips(g['ompl']):>5.2f} | "
          f"{st.mean(a):>8.4f}±{se(a):.4f} {st.mean(b):>8.4f}±{se(b):.4f} | {100*rel:+.3f}% ± {100*rel_se:.3f}%")
print("(it/s: total iterations / total seconds per cell; ±: standard error of the mean over seeds)")
EOF
