#!/bin/bash
# Submits a sharded `passim sweep` to Slurm: a job array of N shards (shard.sbatch) and a
# merge job (merge.sbatch) that runs once every shard has succeeded (afterok). The merged
# output, OUT/merged, is byte for byte what `passim sweep SWEEP.toml --out DIR` writes on
# one machine. See docs/sweeps.md.
#
#   deploy/slurm/submit.sh [--shards N] [--cpus C] [--no-plots] SWEEP.toml OUT
#
#   --shards N   array tasks = shards (default 4)
#   --cpus C     --cpus-per-task of each shard; passim runs that many threads (default 1)
#   --no-plots   no figures, in the shards or the merge
#
# The passim binary is $PASSIM (default: `passim` on PATH), resolved to an absolute path:
# on a cluster it, SWEEP.toml, its base scenario and OUT must be on a file system every node
# sees at the same path. Other sbatch options come from sbatch's own environment variables
# (SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT, ...). Prints the two job ids,
# "ARRAY_JOB MERGE_JOB", on the last line of stdout.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
usage() {
    echo "usage: $0 [--shards N] [--cpus C] [--no-plots] SWEEP.toml OUT" >&2
    exit 2
}
shards=4 cpus=1 extra=()
while [[ $# -gt 0 ]]; do
    case $1 in
    --shards) shards=${2:-}; shift 2 || usage ;;
    --cpus) cpus=${2:-}; shift 2 || usage ;;
    --no-plots) extra+=(--no-plots); shift ;;
    -*) usage ;;
    *) break ;;
    esac
done
[[ $# -eq 2 ]] || usage
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "$0: --shards $shards: expected an integer >= 1" >&2; exit 2; }
[[ $cpus =~ ^[1-9][0-9]*$ ]] || { echo "$0: --cpus $cpus: expected an integer >= 1" >&2; exit 2; }
sweep=$(realpath -e "$1") || { echo "$0: $1: no such sweep file" >&2; exit 2; }
out=$(realpath -m "$2")
passim=$(command -v "${PASSIM:-passim}") || { echo "$0: no passim binary: put it on PATH or set PASSIM" >&2; exit 2; }
passim=$(realpath -e "$passim")
if compgen -G "$out/shard-*" >/dev/null; then
    echo "$0: $out already holds shard directories (of an earlier submission?): remove them or choose another OUT" >&2
    exit 2
fi
mkdir -p "$out/logs"
array=$(sbatch --parsable --array="1-$shards" --export="ALL,PASSIM_SHARDS=$shards" --cpus-per-task="$cpus" \
    --output="$out/logs/shard-%a.out" --chdir="$out" \
    "$here/shard.sbatch" "$passim" "$sweep" "$out" "${extra[@]}")
array=${array%%;*} # --parsable prints "jobid[;cluster]"
merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
    --output="$out/logs/merge.out" --chdir="$out" \
    "$here/merge.sbatch" "$passim" "$out" "${extra[@]}")
merge=${merge%%;*}
echo "submitted: shards = job array $array (1-$shards, $cpus CPUs each), merge = job $merge (after every shard succeeded)" >&2
echo "$array $merge"
