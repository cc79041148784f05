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
# Usage (from the repository root, after `cargo build --release`):
#
#   export SWEEP=experiments/thesis.toml OUT=$PWD/results/thesis SHARDS=8
#   array=$(sbatch --parsable --array=0-$((SHARDS-1)) \
#             --export=ALL,SWEEP,OUT,SHARDS experiments/slurm/sweep.sbatch)
#   sbatch --dependency=afterok:$array --export=ALL,SWEEP,OUT,SHARDS,MERGE=1 \
#          --ntasks=1 --cpus-per-task=1 experiments/slurm/sweep.sbatch
#
# A task that died (node failure, wall-time limit) is resumed by
# resubmitting that array index: the script passes --resume when the
# shard's folder already exists, and only missing jobs run again. The
# merge job then needs `afterany` plus a rerun, or a manual `sbatch` once
# every shard is complete.
#
# Settings: one worker per allocated CPU (--workers $SLURM_CPUS_PER_TASK).
# The per-job time limit and retries are in the sweep file ([service]
# job_timeout_s, retries). Output folders must be on a shared file system.
#
#SBATCH --job-name=hapf-sweep
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=16
#SBATCH --time=12:00:00
#SBATCH --output=hapf-%A_%a.log

set -euo pipefail
: "${SWEEP:?set SWEEP to the sweep file}"
: "${OUT:?set OUT to the output folder (shards go to OUT.shards/)}"
: "${SHARDS:?set SHARDS to the number of array tasks}"
BIN=${HAPF_BIN:-./target/release}

if [[ "${MERGE:-0}" == 1 ]]; then
    # The merge step: every shard folder, in order.
    dirs=()
    for ((i = 0; i < SHARDS; i++)); do dirs+=("$OUT.shards/$i"); done
    exec "$BIN/coordinator" merge "${dirs[@]}" --out "$OUT"
fi

i=${SLURM_ARRAY_TASK_ID:?run as an array job (sbatch --array=0-N-1)}
dir="$OUT.shards/$i"
mkdir -p "$OUT.shards"
resume=()
if [[ -e "$dir/sweep.toml" ]]; then resume=(--resume); fi
exec "$BIN/coordinator" run "$SWEEP" --out "$dir" --shard "$i/$SHARDS" \
    --workers "${SLURM_CPUS_PER_TASK:-1}" ${resume[@]+"${resume[@]}"}
