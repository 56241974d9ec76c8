#!/usr/bin/env bash
# Pinocchio C++ beside passim on the same URDF robots (TIAGo, paper-rigid.urdf,
# paper-base-ur5.urdf): builds bench.cpp against the `pin` wheel's headers and libraries
# (installed in a virtual environment under target/) and Debian's libeigen3-dev, runs it,
# then passim's criterion benches of the same quantities, and prints both.
# Not part of the test suite. Usage: bench/pinocchio/run.sh [--no-passim]
set -euo pipefail
cd "$(dirname "$0")/../.."
work=target/bench-pinocchio
venv=$work/venv
pin_version=4.1.0
mkdir -p "$work"

if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import pinocchio" 2>/dev/null; then
  python3 -m venv --clear "$venv"
  "$venv/bin/pip" install --quiet "pin==$pin_version"
fi
if [ ! -d /usr/include/eigen3 ]; then
  if [ "$(id -u)" = 0 ]; then
    apt-get install -y -q libeigen3-dev >/dev/null || { apt-get update -q >/dev/null && apt-get install -y -q libeigen3-dev >/dev/null; }
  else
    echo "bench/pinocchio: needs Debian's libeigen3-dev (apt-get install libeigen3-dev)" >&2
    exit 1
  fi
fi
prefix=$("$venv/bin/python" -c "import cmeel, os; print(os.path.join(cmeel.__path__[0], '..', 'cmeel.prefix'))" 2>/dev/null ||
  echo "$venv/lib/python3.11/site-packages/cmeel.prefix")
prefix=$(cd "$prefix" && pwd)

bin=$work/bench
if [ ! -x "$bin" ] || [ bench/pinocchio/bench.cpp -nt "$bin" ]; then
  echo "bench/pinocchio: compiling bench.cpp (-O3 -march=native) against pin $pin_version ..." >&2
  g++ -std=c++17 -w -O3 -march=native -DNDEBUG -DEIGEN_MAX_ALIGN_BYTES=16 \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
    -I"$prefix/include" -I/usr/include/eigen3 bench/pinocchio/bench.cpp -o "$bin" \
    -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -lboost_serialization
fi

echo "# $(date -u +%FT%TZ) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, pin $pin_version, $(g++ --version | head -1)"
echo "## Pinocchio C++ (thread CPU time, median of 15 x 20000 calls)"
for urdf in robots/tiago/tiago.urdf robots/paper-rigid.urdf robots/paper-base-ur5.urdf; do
  name=$(basename "$urdf" .urdf)
  "$venv/bin/python" -c "import sys, pinocchio as pin; pin.buildModelFromUrdf(sys.argv[1], pin.JointModelPlanar()).saveToText(sys.argv[2])" "$urdf" "$work/$name.txt"
  "$bin" "$work/$name.txt" "$urdf"
done
if [ "${1:-}" != "--no-passim" ]; then
  echo "## passim (criterion, wall time, median)"
  cargo bench -q -p passim --bench urdf -- --warm-up-time 1 --measurement-time 3 \
    'mass_and_bias|regressor Y|forward dynamics|apbc-payload one RK4' 2>&1 |
    grep -E '^[a-z].*/|time:' | paste - - | sed -E 's/ +/ /g'
fi
