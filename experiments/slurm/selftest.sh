#!/usr/bin/env bash
# Checks experiments/slurm/sweep.sbatch on a real, single-node Slurm of
# this machine, before a cluster run.
#
#   experiments/slurm/selftest.sh [--keep]
#
# Needs Slurm and MUNGE installed (it installs nothing; on Debian or Ubuntu:
# `sudo apt-get install slurm-wlm munge`) and `cargo build --release`
# (or HAPF_BIN, the folder with `coordinator` and `worker`). It touches no
# system Slurm: everything lives in one scratch folder (kept with --keep or
# on failure): a MUNGE key and socket of its own, and a slurm.conf for this
# machine (CPUs from nproc, select/cons_tres, proctrack/linuxproc,
# task/none, no accounting, daemons on loopback, free ports, requeued
# jobs held back 10 s instead of 120 s and scheduled within 2 s). It starts
# munged, slurmctld and slurmd, and stops them afterwards by their PIDs.
#
# What it checks, submitting from a folder other than the repository and
# exactly as the header of sweep.sbatch says (experiments/smoke.toml,
# 2 shards, then the dependent merge):
#   1. the merged runs.csv equals that of `coordinator plan` (timing
#      columns aside);
#   2. `scontrol requeue` of one array task mid-run: the task resumes, its
#      log keeps both runs, and the merge still gives identical rows
#      (the jobs are slowed by the test hook HAPF_TEST_JOB_DELAY_MS so that
#      the requeue lands mid-run);
#   3. the merge job submitted again into the existing folder succeeds and
#      gives identical rows.
# Exit status 0 when all hold, 1 when one fails, 2 when something needed
# is missing. Runs as root or as an ordinary user (then the daemons run as
# that user and only its jobs can run).
set -euo pipefail

keep=0
[[ "${1:-}" == --keep ]] && keep=1
repo=$(cd "$(dirname "$0")/../.." && pwd)
template="$repo/experiments/slurm/sweep.sbatch"
BIN=${HAPF_BIN:-$repo/target/release}
PATH="$PATH:/usr/sbin:/sbin"
t_start=$(date +%s)

say() { echo "selftest: $*"; }
die() { echo "selftest: FAILED: $*" >&2; exit 1; }

missing=()
for c in sbatch squeue scontrol slurmctld slurmd munged; do
    command -v "$c" >/dev/null || missing+=("$c")
done
if ((${#missing[@]})); then
    echo "selftest: Slurm is not installed here (missing: ${missing[*]})." >&2
    echo "  On Debian or Ubuntu: sudo apt-get install slurm-wlm munge" >&2
    echo "  On RHEL-like systems: sudo dnf install slurm slurm-slurmctld slurm-slurmd munge (EPEL)" >&2
    exit 2
fi
command -v python3 >/dev/null || { echo "selftest: python3 is needed to compare runs.csv files" >&2; exit 2; }
if [[ ! -x "$BIN/coordinator" || ! -x "$BIN/worker" ]]; then
    echo "selftest: no coordinator and worker in $BIN: run \`cargo build --release\` first (or set HAPF_BIN)" >&2
    exit 2
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/hapf-slurm-selftest.XXXXXX")
chmod 755 "$work"
user=$(id -un)
node=$(hostname -s)
cpus=$(nproc)
pids=()
ok=0

cleanup() {
    set +e
    if [[ -n "${SLURM_CONF:-}" && -f "$SLURM_CONF" ]]; then
        scancel --user="$user" >/dev/null 2>&1
    fi
    # Stop the daemons by PID, newest first, and wait for each.
    for ((k = ${#pids[@]} - 1; k >= 0; k--)); do
        kill "${pids[k]}" 2>/dev/null
    done
    for p in "${pids[@]}"; do
        for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$p" 2>/dev/null
        wait "$p" 2>/dev/null
    done
    if ((ok && !keep)); then
        rm -rf "$work"
    else
        echo "selftest: its files (logs, slurm.conf, results) are in $work" >&2
    fi
}
trap cleanup EXIT

# A free TCP port on loopback, at or above $1.
free_port() {
    local p=$1
    while (echo >"/dev/tcp/127.0.0.1/$p") 2>/dev/null; do p=$((p + 1)); done
    echo "$p"
}

# --- MUNGE, private to this test -----------------------------------------
mkdir -p "$work/munge" && chmod 700 "$work/munge"
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$work/munge/munge.key"
munge_socket="$work/munge/munge.socket"
munged --foreground --force --socket="$munge_socket" --key-file="$work/munge/munge.key" \
    --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" \
    --seed-file="$work/munge/munged.seed" >"$work/munge/stdout.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do [[ -S "$munge_socket" ]] && break; sleep 0.1; done
[[ -S "$munge_socket" ]] || { cat "$work/munge/"*.log >&2; die "munged did not start"; }

# --- slurm.conf for one node ---------------------------------------------
ctld_port=$(free_port 16817)
slurmd_port=$(free_port $((ctld_port + 1)))
mkdir -p "$work/state" "$work/spool" "$work/log"
export SLURM_CONF="$work/slurm.conf"
cat >"$SLURM_CONF" <<EOF
# Written by experiments/slurm/selftest.sh: one node, this machine.
ClusterName=hapfselftest
SlurmctldHost=$node(127.0.0.1)
SlurmUser=$user
SlurmdUser=$user
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
# cred_expire is also how long a requeued job waits (default 120 s).
AuthInfo=socket=$munge_socket,cred_expire=10
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
KillWait=5
MinJobAge=600
SchedulerType=sched/builtin
# Test pending jobs every 2 s, not 60 s: a requeued job starts soon after its wait.
SchedulerParameters=sched_interval=2
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=selftest Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld -D -i -f "$SLURM_CONF" >"$work/log/slurmctld.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.2; done
scontrol ping 2>/dev/null | grep -q UP || { tail -20 "$work/log/slurmctld.log" >&2; die "slurmctld did not start"; }
slurmd -D -N "$node" -f "$SLURM_CONF" >"$work/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 150); do [[ "$(sinfo -h -n "$node" -o %T 2>/dev/null)" == idle ]] && break; sleep 0.2; done
[[ "$(sinfo -h -n "$node" -o %T 2>/dev/null)" == idle ]] || { tail -20 "$work/log/slurmd.log" >&2; sinfo >&2; die "slurmd did not register"; }
say "single-node Slurm up: $node, $cpus CPUs, ports $ctld_port/$slurmd_port ($(($(date +%s) - t_start)) s)"

# --- helpers ------------------------------------------------------------
# JobState of a job (the first line for an array: all tasks are listed).
job_states() { scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p'; }

# Waits until every task of job $1 has ended; fails unless all COMPLETED.
wait_done() {
    local id=$1 what=$2 t0 states
    t0=$(date +%s)
    while :; do
        states=$(job_states "$id" | sort -u | tr '\n' ' ')
        if [[ -n "$states" ]] && ! grep -qE 'PENDING|RUNNING|CONFIGURING|COMPLETING|REQUEUED|SUSPENDED' <<<"$states"; then
            break
        fi
        if (($(date +%s) - t0 > 600)); then
            squeue >&2
            die "$what: still not done after 600 s (states: $states)"
        fi
        sleep 1
    done
    if [[ "$states" != "COMPLETED " ]]; then
        scontrol show job "$id" >&2
        for f in "$submit"/hapf-*.log; do echo "== $f" >&2; tail -20 "$f" >&2; done
        die "$what ended $states"
    fi
}

# Compares two runs.csv, the timing columns aside.
same_rows() {
    python3 - "$1" "$2" <<'PY'
import csv, sys
def rows(path):
    with open(path, newline="") as f:
        r = list(csv.reader(f))
    keep = [i for i, h in enumerate(r[0]) if h not in ("train_s", "plan_s")]
    return [[row[i] for i in keep] for row in r]
a, b = rows(sys.argv[1]), rows(sys.argv[2])
if a != b:
    diff = next((k for k, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
    sys.exit(f"{sys.argv[1]} and {sys.argv[2]} differ: {len(a)} vs {len(b)} lines, first difference at line {diff + 1}")
PY
}

# The two commands of the template's header, from $submit. Sets $array, $merge.
submit_sweep() {
    array=$(sbatch --parsable --array=0-$((SHARDS - 1)) --cpus-per-task="$CPUS" \
        --export=ALL,SWEEP,OUT,SHARDS "$template")
    merge=$(sbatch --parsable --dependency=afterok:"$array" --export=ALL,SWEEP,OUT,SHARDS,MERGE=1 \
        --job-name=hapf-merge --output=hapf-merge-%j.log \
        --cpus-per-task=1 "$template")
}

# --- the reference ------------------------------------------------------
"$BIN/coordinator" plan "$repo/experiments/smoke.toml" --out "$work/plan" 2>"$work/plan.log" \
    || { cat "$work/plan.log" >&2; die "coordinator plan failed"; }
say "reference: plan, $(($(wc -l <"$work/plan/runs.csv") - 1)) rows"

# Submitting from a folder that is not the repository: the template must
# find the binaries by itself. The job environment must not carry a HAPF_BIN.
submit="$work/submit"
mkdir -p "$submit"
cd "$submit"
unset HAPF_BIN HAPF_TEST_JOB_DELAY_MS HAPF_WORKER_THREADS
export SWEEP="$repo/experiments/smoke.toml" SHARDS=2 CPUS=1

# 1. As the header says.
export OUT="$work/results/smoke"
t=$(date +%s)
submit_sweep
wait_done "$array" "array job $array"
wait_done "$merge" "merge job $merge"
same_rows "$work/plan/runs.csv" "$OUT/runs.csv" || die "merged rows differ from plan"
say "1. array $array + merge $merge: merged runs.csv = plan ($(($(date +%s) - t)) s)"

# 2. scontrol requeue of task 0 mid-run.
export OUT="$work/results/requeue" HAPF_TEST_JOB_DELAY_MS=1500
t=$(date +%s)
submit_sweep
task="${array}_0"
shard="$OUT.shards/0"
t0=$(date +%s)
until [[ "$(job_states "$task" | head -n 1)" == RUNNING && -f "$shard/runs.csv" && $(wc -l <"$shard/runs.csv") -ge 2 ]]; do
    (($(date +%s) - t0 < 300)) || die "task $task never journalled a row"
    sleep 0.2
done
grep -q complete "$shard/shard.txt" && die "task $task finished before it could be requeued: raise the delay"
before=$(($(wc -l <"$shard/runs.csv") - 1))
scontrol requeue "$task"
say "2. requeued $task with $before rows journalled"
wait_done "$array" "array job $array after the requeue"
wait_done "$merge" "merge job $merge after the requeue"
unset HAPF_TEST_JOB_DELAY_MS
same_rows "$work/plan/runs.csv" "$OUT/runs.csv" || die "after a requeue, merged rows differ from plan"
log="$submit/hapf-${array}_0.log"
starts=$(grep -c '^hapf run: .* jobs, shard' "$log" || true)
((starts >= 2)) || { cat "$log" >&2; die "$log does not hold both runs of the requeued task (open-mode=append)"; }
grep -qE '\(([1-9][0-9]*) already done\)' "$log" || { cat "$log" >&2; die "the requeued task did not resume its journal"; }
say "2. requeued task resumed (log holds $starts runs); merged runs.csv = plan ($(($(date +%s) - t)) s)"

# 3. The merge again, into the existing folder.
merge=$(sbatch --parsable --export=ALL,SWEEP,OUT,SHARDS,MERGE=1 --job-name=hapf-merge \
    --output=hapf-merge-%j.log --cpus-per-task=1 "$template")
wait_done "$merge" "second merge job $merge"
same_rows "$work/plan/runs.csv" "$OUT/runs.csv" || die "a second merge changed the rows"
[[ -f "$submit/hapf-merge-$merge.log" ]] || die "the merge log is not hapf-merge-$merge.log"
say "3. merge run again into $OUT: ok"

ok=1
say "PASSED in $(($(date +%s) - t_start)) s"
