#!/bin/bash
# Starts a single-node Slurm cluster on this machine (Debian's packages, no systemd, no
# cgroups), runs a sharded `passim sweep` through it with submit.sh (a job array of shards and
# a dependent merge job), and checks that the merged output is byte for byte what one
# `passim sweep` on this machine writes. Stops the daemons it started (by their process ids)
# and removes its temporary directory on exit.
#
#   deploy/slurm/local-cluster.sh [--install] [--shards N] [--keep] [SWEEP.toml]
#
#   --install   install the packages (apt-get install -y slurmctld slurmd slurm-client munge)
#               when a command is missing
#   --shards N  array tasks (default 4)
#   --keep      keep the temporary directory (configuration, logs, outputs) and print its path
#   SWEEP.toml  default: deploy/slurm/small-sweep.toml (72 short simulations)
#
# The passim binary is $PASSIM (default: target/release/passim of this repository, else
# `passim` on PATH). Needs root: slurmd starts the jobs, munged and slurmctld run as root here.
# Exit codes: 0 the merged output matches, 1 it does not or a job failed or the cluster did
# not work, 2 bad arguments, 77 Slurm cannot be set up here (not root, packages missing and
# not installable): a skip, not a pass.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)

install=0 shards=4 keep=0 sweep=$here/small-sweep.toml
while [[ $# -gt 0 ]]; do
    case $1 in
    --install) install=1; shift ;;
    --shards) shards=${2:-}; shift 2 || { echo "$0: --shards needs a number" >&2; exit 2; } ;;
    --keep) keep=1; shift ;;
    -*) echo "usage: $0 [--install] [--shards N] [--keep] [SWEEP.toml]" >&2; exit 2 ;;
    *) sweep=$1; shift ;;
    esac
done
[[ $shards =~ ^[1-9][0-9]*$ ]] || { echo "$0: --shards $shards: expected an integer >= 1" >&2; exit 2; }
[[ -f $sweep ]] || { echo "$0: $sweep: no such sweep file" >&2; exit 2; }
sweep=$(realpath "$sweep")

skip() {
    echo "local-cluster: SKIPPED: $*" >&2
    exit 77
}
fail() {
    echo "local-cluster: FAILED: $*" >&2
    exit 1
}
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }'; }

if [[ -n ${PASSIM:-} ]]; then
    passim=$(command -v "$PASSIM") || fail "PASSIM=$PASSIM: not found"
elif [[ -x $repo/target/release/passim ]]; then
    passim=$repo/target/release/passim
else
    passim=$(command -v passim) || fail "no passim binary: build it (cargo build --release -p passim-cli) or set PASSIM"
fi
passim=$(realpath "$passim")

[[ $(id -u) -eq 0 ]] || skip "needs root (slurmd starts the jobs; munged and slurmctld run as root here)"
commands=(slurmctld slurmd sbatch squeue scontrol sinfo scancel munged)
missing() {
    local c
    for c in "${commands[@]}"; do command -v "$c" >/dev/null || return 0; done
    return 1
}
install_time=-
if missing; then
    ((install)) || skip "Slurm or munge is not installed (run with --install, or apt-get install slurmctld slurmd slurm-client munge)"
    command -v apt-get >/dev/null || skip "Slurm is not installed and there is no apt-get"
    t0=$(now)
    echo "local-cluster: installing slurmctld slurmd slurm-client munge" >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurmctld slurmd slurm-client munge >/dev/null 2>&1 ||
        { DEBIAN_FRONTEND=noninteractive apt-get update -q >/dev/null 2>&1 &&
            DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurmctld slurmd slurm-client munge >/dev/null 2>&1; } ||
        skip "apt-get install slurmctld slurmd slurm-client munge failed"
    missing && skip "the packages are installed but a command is still missing"
    install_time=$(since "$t0")
fi

tmp=$(mktemp -d /tmp/passim-slurm.XXXXXX)
chmod 700 "$tmp"
pids=()
cleanup() {
    local rc=$? pid i
    trap - EXIT INT TERM
    # Jobs first (while the daemons still run), then the daemons, newest first.
    if [[ -n ${jobs_started:-} ]]; then
        scancel "${jobs_started[@]}" >/dev/null 2>&1 || true
        for ((i = 0; i < 50; i++)); do
            [[ -z $(squeue -h -j "$(IFS=,; echo "${jobs_started[*]}")" 2>/dev/null) ]] && break
            sleep 0.1
        done
    fi
    for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
        kill -TERM "${pids[i]}" 2>/dev/null || true
    done
    for pid in "${pids[@]}"; do
        for ((i = 0; i < 50; i++)); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        kill -KILL "$pid" 2>/dev/null || true
        wait "$pid" 2>/dev/null || true
    done
    if ((rc != 0 && rc != 77)) && [[ -d $tmp/log ]]; then
        for f in "$tmp"/log/*.log "$tmp"/cluster/logs/*.out; do
            [[ -f $f ]] || continue
            echo "---- last lines of $f" >&2
            tail -n 15 "$f" >&2
        done
    fi
    if ((keep)); then
        echo "local-cluster: kept $tmp" >&2
    else
        rm -rf "$tmp"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Two free TCP ports for slurmctld and slurmd (several checks may run at once).
free_port() {
    local p
    while :; do
        p=$((20000 + RANDOM % 20000))
        ss -Hltn "sport = :$p" 2>/dev/null | grep -q . || { echo "$p"; return; }
    done
}
ctld_port=$(free_port)
slurmd_port=$(free_port)
while [[ $slurmd_port == "$ctld_port" ]]; do slurmd_port=$(free_port); done

mkdir -p "$tmp"/{munge,state,spool,log,run}
t_start=$(now)

# munge: a fresh key and a private socket, so that nothing of the machine's own munge is used.
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
munged --foreground --force --key-file="$tmp/munge/munge.key" --socket="$tmp/munge/munge.socket" \
    --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" --seed-file="$tmp/munge/munged.seed" \
    >"$tmp/log/munged.out" 2>&1 &
pids+=($!)
for ((i = 0; i < 100; i++)); do
    [[ -S $tmp/munge/munge.socket ]] && break
    kill -0 "${pids[0]}" 2>/dev/null || fail "munged exited: $(cat "$tmp/log/munged.out")"
    sleep 0.05
done
[[ -S $tmp/munge/munge.socket ]] || fail "munged did not create its socket"

node_line=$(slurmd -C | head -n 1)
node=$(sed -n 's/^NodeName=\([^ ]*\).*/\1/p' <<<"$node_line")
[[ -n $node ]] || fail "slurmd -C printed no NodeName: $node_line"
export SLURM_CONF=$tmp/slurm.conf
cat >"$SLURM_CONF" <<EOF
# Single-node cluster of deploy/slurm/local-cluster.sh: no systemd, no cgroups, no database.
ClusterName=passimcheck
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
# Without this, the tasks of a job array start only every few seconds.
SchedulerParameters=batch_sched_delay=0
$node_line NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=check Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld -D -i -f "$SLURM_CONF" >"$tmp/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$tmp/log/slurmd.out" 2>&1 &
pids+=($!)
up=0
for ((i = 0; i < 300; i++)); do
    for pid in "${pids[@]}"; do
        kill -0 "$pid" 2>/dev/null || fail "a daemon exited (pid $pid)"
    done
    state=$(sinfo -h -n "$node" -o %T 2>/dev/null || true)
    if [[ $state == idle ]]; then
        up=1
        break
    fi
    sleep 0.05
done
((up)) || fail "node $node did not become idle within 15 s (state: ${state:-none})"
start_time=$(since "$t_start")
echo "local-cluster: Slurm $(sinfo -V | awk '{print $2}') up on $node (ports $ctld_port, $slurmd_port) in $start_time s" >&2

# The reference: one passim sweep on this machine.
t0=$(now)
"$passim" sweep "$sweep" --out "$tmp/single" --threads 1 >/dev/null 2>"$tmp/log/single.err" ||
    fail "passim sweep on this machine failed: $(cat "$tmp/log/single.err")"
single_time=$(since "$t0")

# The same sweep through Slurm.
t0=$(now)
ids=$(PASSIM=$passim "$here/submit.sh" --shards "$shards" --cpus 1 "$sweep" "$tmp/cluster" | tail -n 1)
read -r array merge <<<"$ids"
[[ $array =~ ^[0-9]+$ && $merge =~ ^[0-9]+$ ]] || fail "submit.sh printed no job ids: $ids"
jobs_started=("$array" "$merge")
for ((i = 0; ; i++)); do
    [[ -z $(squeue -h -j "$array,$merge" -o %i 2>/dev/null) ]] && break
    ((i < 1200)) || fail "jobs still queued or running after 120 s: $(squeue -j "$array,$merge")"
    sleep 0.1
done
cluster_time=$(since "$t0")

# Exit codes and states from the controller (sacct would need slurmdbd). `scontrol show job`
# of an array job lists every task; each record has one JobState and one ExitCode.
check_job() { # job id, expected number of records
    local records
    records=$(scontrol -o show job "$1") || fail "scontrol show job $1 failed"
    local n ok
    n=$(grep -c . <<<"$records")
    ok=$(grep -c 'JobState=COMPLETED .*ExitCode=0:0' <<<"$records" || true)
    if [[ $n -ne $2 || $ok -ne $2 ]]; then
        grep -o 'JobId=[^ ]*\|ArrayTaskId=[^ ]*\|JobState=[^ ]*\|Reason=[^ ]*\|ExitCode=[^ ]*' <<<"$records" |
            paste -sd ' ' | sed 's/^/local-cluster: job records: /' >&2
        fail "job $1: $ok of $2 expected records COMPLETED with exit code 0:0 ($n records)"
    fi
}
check_job "$array" "$shards"
check_job "$merge" 1
jobs_started=()

# Byte for byte: the table, the aggregates and the figures.
compared=0
for f in samples.csv summary.json summary.md rms-distribution.png rms-vs-variables.png; do
    [[ -f $tmp/single/$f ]] || continue
    [[ -f $tmp/cluster/merged/$f ]] || fail "merged output has no $f"
    cmp "$tmp/single/$f" "$tmp/cluster/merged/$f" >&2 || fail "$f of the merged shards differs from the single-machine run"
    compared=$((compared + 1))
done
[[ -f $tmp/single/samples.csv ]] || fail "the single-machine run wrote no samples.csv"
for ((k = 1; k <= shards; k++)); do
    [[ -f $tmp/cluster/shard-$k/samples.csv ]] || fail "no shard-$k/samples.csv"
done
rows=$(($(wc -l <"$tmp/single/samples.csv") - 1))
echo "local-cluster: OK: $compared files of the merge of $shards shards identical to one passim sweep ($rows rows)" >&2
echo "local-cluster: times [s]: install ${install_time}, cluster start ${start_time}, sharded sweep + merge through Slurm ${cluster_time}, same sweep on this machine (1 thread) ${single_time}" >&2
