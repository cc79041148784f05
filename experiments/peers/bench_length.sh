#!/usr/bin/env bash
# Side-by-side benchmark of issue 30 ("peers under length"): hapf's rrt_star
# and prm_star against OMPL's C++ RRTstar and PRMstar (Debian libompl-dev)
# on OMPL's 2-D circles problem under path length, the same queries, seeds
# and budgets, one single-threaded process at a time, alternating.
#
#     apt-get install -y libompl-dev libboost-dev libeigen3-dev   # once
#     experiments/peers/bench_length.sh [SEEDS="1 2 3"] [QUERIES=10] [RRT_N=20000] [PRM_N=20000] [ONLY=rrt|prm] [PRM_MODE=circles|circles-fresh]
#
# Problem: the 70 disks of tests/fixtures/ompl_circles/, bounds their
# bounding box grown by 1 m; hapf reads the import
# (experiments/workspaces/ompl_circles.toml), OMPL the raw files
# (ompl_circles_problem.h); queries 0 .. QUERIES-1 of circle_queries.txt.
# Objective: length (hapf PathLength, OMPL PathLengthOptimizationObjective).
# Exact segment-disk checks on both sides.
# - RRT*: OMPL's RRTstar defaults on both sides (k-nearest, rewire factor
#   1.1, range 0.2 x extent, goal bias 0.05), exactly RRT_N iterations; one
#   process per (query, seed), OMPL then hapf. Seconds: the planning call
#   (OMPL solve, hapf rrt_star::plan). Cost: the best cost found.
# - PRM*: multi-query. OMPL: one process per seed grows one roadmap to PRM_N
#   milestones (growRoadmap), then answers every query on it (a
#   ProblemDefinition per query; the query's goal and start join the roadmap
#   as milestones, A* between them). hapf: one process per seed answers every
#   query as a sweep does in one worker: each query has its own goal, so its
#   own job, whose roadmap is the same PRM_N milestones (from the seed alone)
#   plus that goal and the lazy Dijkstra from it, queried by the start. The
#   first job draws and joins the milestones; the process keeps them, with
#   the edge checks done, and every later job only joins its goal and runs
#   its Dijkstra (Roadmap::shared; PRM_MODE=circles-fresh builds each from
#   nothing, as before, with the same answers). build_s is each job's
#   roadmap time: the build ratio below is of those means, and the total
#   column compares the whole multi-query work (OMPL: 1 build + QUERIES
#   queries; hapf: QUERIES roadmaps + QUERIES queries).
# ONLY=rrt or ONLY=prm runs one planner's part alone.
# Both processes are pinned to CPU 0 (taskset) and alternate run by run, so
# background load hits both alike; the ratios are from the same run.
# Output: raw rows in $OUT/length_rrt.csv and $OUT/length_prm.csv, then a
# table per query and pooled (over queries x seeds) for each planner.
# Not part of CI or cargo test; build products go to $OUT (default /tmp).
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-/tmp/hapf_bench}
SEEDS=${SEEDS:-"1 2 3"}          # OMPL's RNG refuses seed 0
QUERIES=${QUERIES:-10}
RRT_N=${RRT_N:-20000}
PRM_N=${PRM_N:-20000}
ONLY=${ONLY:-}
PRM_MODE=${PRM_MODE:-circles}
FIX=tests/fixtures/ompl_circles
WS=experiments/workspaces/ompl_circles.toml
mkdir -p "$OUT"

echo "== build" >&2
for b in rrtstar prmstar; do
  nice g++ -O2 -std=c++17 -I/usr/include/ompl-1.5 -I/usr/include/eigen3 \
      "experiments/peers/ompl_${b}_bench.cpp" -o "$OUT/ompl_${b}_bench" -lompl
done
nice cargo build --release -q -p hapf-algorithms --example rrt_bench --example prm_bench
cp target/release/examples/rrt_bench target/release/examples/prm_bench "$OUT/"   # immune to concurrent rebuilds

echo "== check: the scene on both sides" >&2
"$OUT/ompl_rrtstar_bench" --circles-check "$FIX" >&2
echo "hapf workspace $WS: boundary $(grep -m1 '^polygon' "$WS")" >&2

echo "== machine: $(nproc) cores, $(uptime)" >&2
echo "== OMPL $(dpkg-query -W -f='${Version}' libompl-dev 2>/dev/null || echo '?'), $(g++ --version | head -1), $(rustc --version)" >&2

echo "side,query,start_x,start_y,goal_x,goal_y,seed,iterations,seconds,cost" > "$OUT/length_rrt.csv"
for ((q = 0; q < QUERIES; q++)); do
  [[ "$ONLY" == prm ]] && break
  for s in $SEEDS; do
    echo "ompl,$(taskset -c 0 "$OUT/ompl_rrtstar_bench" --circles "$FIX" "$q" "$s" "$RRT_N")" >> "$OUT/length_rrt.csv"
    echo "ours,$(taskset -c 0 "$OUT/rrt_bench" --circles "$WS" "$FIX/circle_queries.txt" "$q" "$s" "$RRT_N")" >> "$OUT/length_rrt.csv"
  done
done
echo "== load after RRT*: $(uptime)" >&2

echo "side,query,start_x,start_y,goal_x,goal_y,seed,milestones,build_s,query_s,cost,edges" > "$OUT/length_prm.csv"
for s in $SEEDS; do
  [[ "$ONLY" == rrt ]] && break
  taskset -c 0 "$OUT/ompl_prmstar_bench" --circles "$FIX" "$s" "$PRM_N" "$QUERIES" | sed 's/^/ompl,/' >> "$OUT/length_prm.csv"
  taskset -c 0 "$OUT/prm_bench" "--$PRM_MODE" "$WS" "$FIX/circle_queries.txt" "$s" "$PRM_N" "$QUERIES" | sed 's/^/ours,/' >> "$OUT/length_prm.csv"
done
echo "== load after PRM*: $(uptime)" >&2

python3 - "$OUT/length_rrt.csv" "$OUT/length_prm.csv" <<'PY'
import csv, math, statistics as st, sys

def se(xs): return st.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else float("nan")

def by_query(path):
    g = {}
    for r in csv.DictReader(open(path)):
        g.setdefault(int(r["query"]), {"ours": [], "ompl": []})[r["side"]].append(r)
    for q, d in g.items():  # the same query on both sides
        a, b = d["ours"][0], d["ompl"][0]
        assert all(abs(float(a[k]) - float(b[k])) < 1e-4 for k in ("start_x", "start_y", "goal_x", "goal_y")), (q, a, b)
    return dict(sorted(g.items()))

def cost_cols(g):
    """Per query: means and the relative difference; pooled over queries x
    seeds: the mean cost of every run per side (equal runs per query), its
    relative difference, and that difference's standard error from the
    within-query spread over seeds."""
    rows, var, ours_all, ompl_all = [], 0.0, [], []
    for q, d in g.items():
        a, b = [float(r["cost"]) for r in d["ours"]], [float(r["cost"]) for r in d["ompl"]]
        ours_all += a; ompl_all += b
        var += se(a) ** 2 + se(b) ** 2
        rows.append((q, a, b, st.mean(a) / st.mean(b) - 1, math.hypot(se(a), se(b)) / st.mean(b)))
    pooled = st.mean(ours_all) / st.mean(ompl_all) - 1
    pooled_se = math.sqrt(var) / len(g) / st.mean(ompl_all)
    return rows, (ours_all, ompl_all, pooled, pooled_se)

def fmt_cost(xs): return f"{st.mean(xs):>9.4f}±{se(xs):.4f}"

def has_rows(path): return sum(1 for _ in open(path)) > 1

if has_rows(sys.argv[1]):
  rrt = by_query(sys.argv[1])
  def ips(rs): return sum(int(r["iterations"]) for r in rs) / sum(float(r["seconds"]) for r in rs)
  rows, (oa, ob, pooled, pooled_se) = cost_cols(rrt)
  n = rrt[0]["ours"][0]["iterations"]
  print(f"RRT* under length, {n} iterations, {len(rrt[0]['ours'])} seeds per query")
  print(f"{'query':>5} | {'ours it/s':>9} {'OMPL it/s':>9} {'ratio':>6} | {'ours cost':>16} {'OMPL cost':>16} | cost ours/OMPL-1")
  for q, a, b, rel, rel_se in rows:
      d = rrt[q]
      print(f"{q:>5} | {ips(d['ours']):>9.0f} {ips(d['ompl']):>9.0f} {ips(d['ours'])/ips(d['ompl']):>6.2f} | "
            f"{fmt_cost(a)} {fmt_cost(b)} | {100*rel:+.3f}% ± {100*rel_se:.3f}%")
  all_ours = [r for d in rrt.values() for r in d["ours"]]; all_ompl = [r for d in rrt.values() for r in d["ompl"]]
  print(f"{'all':>5} | {ips(all_ours):>9.0f} {ips(all_ompl):>9.0f} {ips(all_ours)/ips(all_ompl):>6.2f} | "
        f"{st.mean(oa):>16.4f} {st.mean(ob):>16.4f} | {100*pooled:+.3f}% ± {100*pooled_se:.3f}% (pooled, {len(oa)} runs a side)")
  print("(it/s: total iterations / total seconds of the planning call; ±: standard error of the mean over seeds)")
  print()

if has_rows(sys.argv[2]):
  prm = by_query(sys.argv[2])
  rows, (oa, ob, pooled, pooled_se) = cost_cols(prm)
  n = prm[0]["ours"][0]["milestones"]
  seeds = sorted({r["seed"] for d in prm.values() for r in d["ompl"]})
  print(f"PRM* under length, {n} milestones, multi-query, {len(seeds)} seeds, {len(prm)} queries")
  print(f"{'query':>5} | {'ours build s':>12} {'ours query s':>12} {'OMPL query s':>12} | {'ours cost':>16} {'OMPL cost':>16} | cost ours/OMPL-1")
  for q, a, b, rel, rel_se in rows:
      d = prm[q]
      m = lambda rs, k: st.mean(float(r[k]) for r in rs)
      print(f"{q:>5} | {m(d['ours'], 'build_s'):>12.4f} {m(d['ours'], 'query_s'):>12.6f} {m(d['ompl'], 'query_s'):>12.6f} | "
            f"{fmt_cost(a)} {fmt_cost(b)} | {100*rel:+.3f}% ± {100*rel_se:.3f}%")
  print(f"{'all':>5} | {'':>12} {'':>12} {'':>12} | {st.mean(oa):>16.4f} {st.mean(ob):>16.4f} | "
        f"{100*pooled:+.3f}% ± {100*pooled_se:.3f}% (pooled, {len(oa)} answers a side)")
  # Builds: OMPL one per seed (the value repeated on its lines), hapf one per query.
  ompl_build = [float(prm[0]["ompl"][i]["build_s"]) for i in range(len(seeds))]
  ours_build = [float(r["build_s"]) for d in prm.values() for r in d["ours"]]
  per_seed = lambda side, k: [sum(float(r[k]) for d in prm.values() for r in d[side] if r["seed"] == s) for s in seeds]
  ompl_total = [b + q for b, q in zip(ompl_build, per_seed("ompl", "query_s"))]
  ours_total = [b + q for b, q in zip(per_seed("ours", "build_s"), per_seed("ours", "query_s"))]
  print(f"build per roadmap: ours {st.mean(ours_build):.4f} s (mean of {len(ours_build)}), OMPL {st.mean(ompl_build):.4f} s "
        f"(mean of {len(ompl_build)}); OMPL/ours {st.mean(ompl_build)/st.mean(ours_build):.2f}")
  print(f"all {len(prm)} queries (builds + queries) per seed: ours {st.mean(ours_total):.4f} s, OMPL {st.mean(ompl_total):.4f} s; "
        f"OMPL/ours {st.mean(ompl_total)/st.mean(ours_total):.2f}")
  print("(±: standard error of the mean over seeds; pooled ±: from the within-query spreads)")
PY
