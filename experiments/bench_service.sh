#!/usr/bin/env bash
# The service benchmark (issue 5). Not a test: it prints numbers for the
# README's Performance section.
#
#   experiments/bench_service.sh [SWEEP]      (default experiments/bench.toml)
#
# 1. throughput: `run --workers 1` against `run --workers 2` on a CPU-bound
#    sweep (target >= 1.8x on 2 cores);
# 2. per-job overhead of the coordinator: its busy time (decode, hand-off
#    to the journal, encode, send, worker checks; from the summary line) per
#    job, against the mean job time, and the time of the journal's writer
#    thread (side files and rows, synced; off the event loop), its wall
#    and CPU time against the job time; and `run --workers 2`
#    against `plan` (the same jobs in one process, rayon across 2 cores);
# 3. overhead without compute: 40 jobs that only sleep 50 ms
#    (HAPF_TEST_JOB_DELAY_MS) with 1 worker: (wall - 40 x 50 ms) / 40;
# 4. round-trip latency of one message: `worker --ping` (heartbeat + ack)
#    against a running coordinator.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bins >/dev/null
BIN=./target/release
SWEEP=${1:-experiments/bench.toml}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

elapsed() { grep -o '[0-9.]* s -> ' "$1" | tail -1 | cut -d' ' -f1; }
busy() { grep -o 'coordinator busy [0-9.]* ms' "$1" | tail -1 | cut -d' ' -f3; }
journal() { grep -o '([0-9.]* ms journal)' "$1" | tail -1 | tr -d '(' | cut -d' ' -f1; }
writer() { grep -o 'journal writer [0-9.]* ms' "$1" | tail -1 | cut -d' ' -f3; }
writer_cpu() { grep -o 'journal writer [0-9.]* ms (cpu [0-9.]* ms)' "$1" | tail -1 | cut -d' ' -f6; }
jobs() { grep -o 'hapf run: [0-9]* jobs' "$1" | tail -1 | cut -d' ' -f3; }

echo "== machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
# One rayon thread per worker in both runs (a single worker would
# otherwise use every core, see HAPF_WORKER_THREADS in service.rs).
for w in 1 2; do
    HAPF_WORKER_THREADS=1 $BIN/coordinator run "$SWEEP" --out "$tmp/w$w" --workers $w 2> "$tmp/w$w.log"
    echo "run --workers $w: $(elapsed "$tmp/w$w.log") s, coordinator busy $(busy "$tmp/w$w.log") ms (journal $(journal "$tmp/w$w.log") ms), journal writer $(writer "$tmp/w$w.log") ms (cpu $(writer_cpu "$tmp/w$w.log") ms) for $(jobs "$tmp/w$w.log") jobs"
done
t1=$(elapsed "$tmp/w1.log"); t2=$(elapsed "$tmp/w2.log")
echo "throughput 2 workers / 1 worker: $(echo "scale=3; $t1 / $t2" | bc)x"
n=$(jobs "$tmp/w1.log"); b=$(busy "$tmp/w1.log"); j=$(journal "$tmp/w1.log"); wr=$(writer "$tmp/w1.log"); wc=$(writer_cpu "$tmp/w1.log")
echo "coordinator time per job: $(echo "scale=3; $b / $n" | bc) ms, of which handing results to the journal $(echo "scale=3; $j / $n" | bc) ms"
echo "job time $(echo "scale=1; $t1 * 1000 / $n" | bc) ms: IPC + bookkeeping = $(echo "scale=4; 100 * ($b - $j) / ($t1 * 1000)" | bc) % of job time, with the journal hand-off $(echo "scale=4; 100 * $b / ($t1 * 1000)" | bc) %"
echo "journal writer (side files + rows, synced; plan writes the same files): $(echo "scale=3; $wr / $n" | bc) ms a job = $(echo "scale=4; 100 * $wr / ($t1 * 1000)" | bc) % of job time; its CPU $(echo "scale=3; $wc / $n" | bc) ms a job = $(echo "scale=4; 100 * $wc / ($t1 * 1000)" | bc) %"
echo "tree files: $(ls "$tmp/w1/trees" | wc -l) of $(ls "$tmp/w1/anytime" | wc -l) RRT* rows, $(du -sk "$tmp/w1/trees" | cut -f1) KB"
t0=$(date +%s.%N)
$BIN/coordinator plan "$SWEEP" --out "$tmp/plan" 2>/dev/null
echo "plan (in-process, rayon over 2 cores): $(echo "scale=1; $(date +%s.%N) - $t0" | bc) s (incl. reports) against run --workers 2: $t2 s"

# 3. pure overhead: jobs that only sleep.
cat > "$tmp/ws.toml" <<'WS'
name = "bench-square"
[boundary]
polygon = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]
[[obstacle]]
disk = { center = [-2.0, 0.5], radius = 1.0 }
WS
cat > "$tmp/sleep.toml" <<'SW'
name = "bench-sleep"
workspace = "ws.toml"
goal = [1.0, 1.0]
starts = [[-4.0, 0.0]]
methods = ["rrt_star"]
seeds = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39]
[cost]
beta = [1.0]
rho = [1.0]
u_max = [1.0]
[rrt_star]
iterations = 1
SW
HAPF_TEST_JOB_DELAY_MS=50 $BIN/coordinator run "$tmp/sleep.toml" --out "$tmp/sleep" --workers 1 2> "$tmp/sleep.log"
ts=$(elapsed "$tmp/sleep.log")
echo "40 jobs of 50 ms sleep + 1-iteration RRT*, 1 worker: $ts s, overhead $(echo "scale=2; ($ts - 2.0) * 1000 / 40" | bc) ms per job (incl. worker start), coordinator busy $(busy "$tmp/sleep.log") ms"

# 4. latency: ping a live coordinator.
HAPF_TEST_JOB_DELAY_MS=10000 $BIN/coordinator run "$tmp/sleep.toml" --out "$tmp/ping" --workers 1 2>/dev/null &
coord=$!
for _ in $(seq 100); do
    w=$(pgrep -P $coord worker || true)
    [[ -n "$w" ]] && break
    sleep 0.05
done
args=$(tr '\0' ' ' < /proc/$w/cmdline)
prefix=$(echo "$args" | sed 's/.*--prefix \([^ ]*\).*/\1/')
service=$(echo "$args" | sed 's/.*--service \([^ ]*\).*/\1/')
sleep 0.2
echo "round trip of one message (heartbeat + ack), 5000 samples: $($BIN/worker --prefix "$prefix" --service "$service" --worker-id 99 --ping 5000)"
kill $coord; wait $coord 2>/dev/null || true
