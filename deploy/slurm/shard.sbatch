#!/bin/bash
# One task of the job array of a sharded `passim sweep`: array task K of N runs shard K/N of
# the sweep (shards count from 1, so the array is 1-N; see docs/sweeps.md). Submitted by
# submit.sh as
#
#   sbatch --array=1-N --export=ALL,PASSIM_SHARDS=N shard.sbatch PASSIM SWEEP.toml OUT [--no-plots]
#
# and writes OUT/shard-K. N is $PASSIM_SHARDS, else the array's task count; giving it lets one
# failed task be run again alone: PASSIM_SHARDS=N sbatch --array=K shard.sbatch ... (a `%M`
# throttle is fine). Threads: the CPUs Slurm gave the task (--cpus-per-task).
#SBATCH --job-name=passim-shard
#SBATCH --cpus-per-task=1
#SBATCH --ntasks=1
set -euo pipefail
if [[ $# -lt 3 ]]; then
    echo "usage: sbatch --array=1-N shard.sbatch PASSIM SWEEP.toml OUT [--no-plots]" >&2
    exit 2
fi
passim=$1 sweep=$2 out=$3
shift 3
: "${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=1-N}"
k=$SLURM_ARRAY_TASK_ID
if [[ -n ${PASSIM_SHARDS:-} ]]; then
    n=$PASSIM_SHARDS
elif ((SLURM_ARRAY_TASK_MIN == 1 && SLURM_ARRAY_TASK_MAX == SLURM_ARRAY_TASK_COUNT)); then
    n=$SLURM_ARRAY_TASK_COUNT
else
    echo "shard.sbatch: array ${SLURM_ARRAY_TASK_MIN}-${SLURM_ARRAY_TASK_MAX} of ${SLURM_ARRAY_TASK_COUNT} tasks: shards count from 1, submit --array=1-N (or set PASSIM_SHARDS=N)" >&2
    exit 2
fi
if ! ((k >= 1 && k <= n)); then
    echo "shard.sbatch: array task $k outside 1-$n: shards count from 1, submit --array=1-$n" >&2
    exit 2
fi
threads=${SLURM_CPUS_PER_TASK:-1}
echo "passim shard ${k}/${n} on $(hostname) with ${threads} threads (job ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID})" >&2
# --force: a requeued or resubmitted task replaces its own shard directory.
exec "$passim" sweep "$sweep" --out "$out/shard-$k" --shard "$k/$n" --threads "$threads" --force "$@"
