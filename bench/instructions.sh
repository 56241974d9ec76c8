#!/usr/bin/env bash
# Instructions per RK4 step of each run of a scenario, counted by valgrind's callgrind
# (repeatable whatever else the machine is doing): the instructions of a whole run minus
# those of a run of 10 steps, divided by the difference in steps. Output is excluded (the
# example program keeps only metrics). Usage: bench/instructions.sh [scenario]
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=${1:-scenarios/paper.toml}
cargo build --release -q --example run_one
bin=target/release/examples/run_one
read -r horizon step < <(python3 -c "
import tomllib
s=tomllib.load(open('$scenario','rb'))['simulation']
print(s['horizon'], s['step'])")
runs=$(python3 -c "
import tomllib
print(' '.join(r['name'] for r in tomllib.load(open('$scenario','rb'))['run']))")
short=$(python3 -c "print(10*$step)")
steps=$(python3 -c "print(round($horizon/$step) - 10)")
count() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null | awk '/Collected/ {print $NF}'; }
printf "%-18s %12s\n" run "instr/step"
for r in $runs; do
  full=$(count "$bin" "$scenario" "$r")
  base=$(count "$bin" "$scenario" "$r" "$short")
  printf "%-18s %12.0f\n" "$r" "$(python3 -c "print(($full - $base) / $steps)")"
done
