#!/bin/bash
# The job after the array of shard.sbatch: merges OUT/shard-* into OUT/merged, which is then
# byte for byte what one `passim sweep` of the whole sweep writes. Submitted by submit.sh
# with --dependency=afterok:<array job>, so it starts only when every shard succeeded:
#
#   sbatch --dependency=afterok:ARRAY_JOB merge.sbatch PASSIM OUT [--no-plots]
#SBATCH --job-name=passim-merge
#SBATCH --cpus-per-task=1
#SBATCH --ntasks=1
set -euo pipefail
if [[ $# -lt 2 ]]; then
    echo "usage: sbatch --dependency=afterok:ARRAY_JOB merge.sbatch PASSIM OUT [--no-plots]" >&2
    exit 2
fi
passim=$1 out=$2
shift 2
shopt -s nullglob
shards=("$out"/shard-*)
if ((${#shards[@]} == 0)); then
    echo "merge.sbatch: no $out/shard-* directories" >&2
    exit 2
fi
exec "$passim" merge "${shards[@]}" --out "$out/merged" --force "$@"
