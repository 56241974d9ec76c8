#!/usr/bin/env bash
# Golden outputs of the shipped studies: the guard of any change that must not change a
# number. Runs the studies below with a `passim` binary ($PASSIM, default the release build)
# and writes SHA256SUMS (the CSVs, the samples tables and the paper's figures, byte for
# byte) and summaries/*.json (each study's summary.json, whose numbers the test
# crates/passim-cli/tests/golden.rs compares, so that a summary may gain keys but no number
# may change). The test runs the same commands (keep the two lists the same).
#
#   references/golden/make.sh            # after a deliberate, documented change of outputs
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
passim=${PASSIM:-$repo/target/release/passim}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cd "$here"
"$passim" paper --out "$out/paper" >/dev/null
"$passim" run "$repo/scenarios/paper-rigid.toml" --out "$out/paper-rigid" --no-plots >/dev/null
"$passim" run "$repo/scenarios/drift.toml" --out "$out/drift" --no-plots >/dev/null
PASSIM_SIMD=scalar "$passim" sweep robustness-96.toml --out "$out/robustness-96-scalar" --no-plots >/dev/null 2>&1
"$passim" sweep robustness-96.toml --out "$out/robustness-96" --no-plots >/dev/null 2>&1
"$passim" run tiago-short.toml --out "$out/tiago-short" --no-plots >/dev/null
"$passim" sweep tiago-sweep-short.toml --out "$out/tiago-sweep-short" --no-plots >/dev/null 2>&1
(cd "$out" && sha256sum paper/*.csv paper/*.png paper-rigid/*.csv drift/*.csv \
    robustness-96-scalar/samples.csv robustness-96/samples.csv tiago-short/*.csv \
    tiago-sweep-short/samples.csv) > SHA256SUMS
mkdir -p summaries
for d in paper paper-rigid drift robustness-96 tiago-short tiago-sweep-short; do
    cp "$out/$d/summary.json" "summaries/$d.json"
done
echo "wrote $here/SHA256SUMS ($(wc -l < SHA256SUMS) files) and summaries/"
