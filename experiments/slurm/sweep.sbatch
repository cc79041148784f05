#!/usr/bin/env bash
# hapf on Slurm: one shard of a sweep per array task, then one merge.
#
# iceoryx2 is shared memory, so one `coordinator run` (with its workers)
# lives on one node; a sweep outgrows a machine by sharding. Each array
# task runs shard I of N (`--shard I/N`, chosen by the stable content-hash
# job id, so every task computes a disjoint, deterministic set of jobs)
# into its own folder; a final job, which depends on the whole array,
# merges the shards into one folder and one report. `merge` refuses
# incomplete, overlapping or mismatched shards (exit status 2).
#
# Usage (after `cargo build --release`; from any folder):
#
#   export SWEEP=$PWD/experiments/thesis.toml OUT=$PWD/results/thesis SHARDS=8 CPUS=16
#   array=$(sbatch --parsable --array=0-$((SHARDS-1)) --cpus-per-task=$CPUS \
#             --export=ALL,SWEEP,OUT,SHARDS experiments/slurm/sweep.sbatch)
#   sbatch --dependency=afterok:$array --export=ALL,SWEEP,OUT,SHARDS,MERGE=1 \
#          --job-name=hapf-merge --output=hapf-merge-%j.log \
#          --cpus-per-task=1 experiments/slurm/sweep.sbatch
#
# CPUS is the CPUs of one task (one worker each). It must fit on one node
# (`sinfo -N -o '%N %c'` lists them): a task asking for more pends forever
# (Reason=PartitionConfig). Without --cpus-per-task a task gets 1 CPU.
# experiments/slurm/selftest.sh runs exactly these two commands on a
# single-node Slurm of this machine.
#
# Paths: SWEEP and OUT are best absolute; relative ones are relative to the
# folder you submit from (the job's working folder). The binaries are
# found in this order: $HAPF_BIN (the folder holding `coordinator` and
# `worker`, e.g. HAPF_BIN=$HOME/hapf/target/release), then target/release
# of the repository that holds this script (from `scontrol show job`,
# since Slurm runs a copy of it), then $SLURM_SUBMIT_DIR/target/release,
# then `coordinator` on $PATH.
#
# Faults: a task that died (node failure, wall-time limit, scancel, kill,
# `scontrol requeue`) is resumed by resubmitting or requeueing that array
# index: the script passes --resume when the shard's folder exists, and
# only missing jobs run again. Logs are appended to, not truncated, when a
# task runs again. The merge writes into a staging folder beside OUT and
# renames it at the end, so a merge that was killed or is run again
# succeeds; after a failed task, the merge needs `afterany` plus a rerun,
# or a manual `sbatch` once every shard is complete.
#
# Settings: one worker per allocated CPU (--workers $SLURM_CPUS_PER_TASK).
# The per-job time limit and retries are in the sweep file ([service]
# job_timeout_s, retries). Output folders must be on a shared file system.
#
#SBATCH --job-name=hapf-sweep
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --time=12:00:00
#SBATCH --output=hapf-%A_%a.log
#SBATCH --open-mode=append
#SBATCH --requeue

set -euo pipefail
: "${SWEEP:?set SWEEP to the sweep file}"
: "${OUT:?set OUT to the output folder (shards go to OUT.shards/)}"
: "${SHARDS:?set SHARDS to the number of array tasks}"

# The folder of this script as submitted (Slurm runs a spooled copy).
submitted_script() {
    [[ -n "${SLURM_JOB_ID:-}" ]] && command -v scontrol >/dev/null || return 0
    { scontrol show job "$SLURM_JOB_ID" 2>/dev/null || true; } | sed -n 's/^ *Command=\([^ ]*\).*/\1/p' | head -n 1
}

find_bin() {
    if [[ -n "${HAPF_BIN:-}" ]]; then echo "$HAPF_BIN"; return; fi
    local script candidates=()
    script=$(submitted_script)
    if [[ -n "$script" && -f "$script" ]]; then
        candidates+=("$(cd "$(dirname "$script")/../.." && pwd)/target/release")
    fi
    candidates+=("${SLURM_SUBMIT_DIR:-$PWD}/target/release")
    for c in "${candidates[@]}"; do
        if [[ -x "$c/coordinator" ]]; then echo "$c"; return; fi
    done
    if command -v coordinator >/dev/null; then dirname "$(command -v coordinator)"; return; fi
    echo "${candidates[0]}"
}

BIN=$(find_bin)
if [[ ! -x "$BIN/coordinator" || ! -x "$BIN/worker" ]]; then
    echo "hapf: no coordinator and worker in $BIN: run \`cargo build --release\` in the repository," \
        "or set HAPF_BIN to the folder that holds them (e.g. --export=ALL,HAPF_BIN=/path/to/target/release)" >&2
    exit 2
fi

if [[ "${MERGE:-0}" == 1 ]]; then
    # The merge step: every shard folder, in order.
    dirs=()
    for ((i = 0; i < SHARDS; i++)); do dirs+=("$OUT.shards/$i"); done
    exec "$BIN/coordinator" merge "${dirs[@]}" --out "$OUT"
fi

i=${SLURM_ARRAY_TASK_ID:?run as an array job (sbatch --array=0-N-1)}
dir="$OUT.shards/$i"
mkdir -p "$OUT.shards"
# Any existing folder is resumed: `run --resume` takes a folder that a
# killed task left at any point, even before its sweep.toml was written.
resume=()
if [[ -d "$dir" ]]; then resume=(--resume); fi
exec "$BIN/coordinator" run "$SWEEP" --out "$dir" --shard "$i/$SHARDS" \
    --workers "${SLURM_CPUS_PER_TASK:-1}" ${resume[@]+"${resume[@]}"}
