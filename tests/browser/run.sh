#!/bin/bash
# The browser test of `passim view`: writes the page of a TIAGo study and of the paper's
# study with PASSIM_BIN, then loads both in Debian's chromium (headless, software WebGL)
# driven by playwright-core (view_test.mjs). Installs chromium (apt-get) and playwright-core
# (npm, into tests/browser/node_modules; it never downloads a browser) when they are
# missing and this runs as root; prints one `SKIPPED: …` line and exits 0 when it cannot.
#
#   tests/browser/run.sh target/opt-test/passim [--screenshot docs/img/view-tiago.png]
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
passim=$(realpath "${1:?usage: tests/browser/run.sh PASSIM_BIN [--screenshot FILE]}")
shift
skip() { echo "SKIPPED: the browser test of passim view: $*"; exit 0; }

chromium=${CHROMIUM:-/usr/bin/chromium}
if [[ ! -x $chromium ]]; then
    if [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
        (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) ||
            skip "apt-get could not install chromium"
    fi
    [[ -x $chromium ]] || skip "no chromium at $chromium (install Debian's chromium, or set CHROMIUM)"
fi
command -v node >/dev/null || skip "no node (install Debian's nodejs and npm)"
if [[ ! -f $here/node_modules/playwright-core/package.json ]]; then
    command -v npm >/dev/null || skip "no npm to install playwright-core"
    PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm install --prefix "$here" --no-save --no-audit --no-fund \
        --silent playwright-core@1.66.1 >/dev/null || skip "npm could not install playwright-core"
fi

work=$(mktemp -d /tmp/passim-view-browser.XXXXXX)
trap 'rm -rf "$work"' EXIT
# TIAGo: two runs of its study (the payload from t = 10 s in one), 21 s, so that #t=20 exists.
sed -e 's/^horizon = 30.0/horizon = 21.0/' -e 's/end = 30.0, closed/end = 21.0, closed/' -e 's|^urdf = "../robots/|urdf = "'"$repo"'/robots/|' \
    "$repo/scenarios/tiago.toml" >"$work/tiago.toml"
grep -q '^horizon = 21.0' "$work/tiago.toml" || { echo "run.sh: scenarios/tiago.toml has no 'horizon = 30.0' line" >&2; exit 1; }
"$passim" run "$work/tiago.toml" --out "$work/tiago" --no-plots >/dev/null 2>"$work/tiago.log" ||
    [[ $? == 3 ]] || { cat "$work/tiago.log" >&2; exit 1; }
"$passim" view "$work/tiago" --run apbc-payload --run pid-nominal
"$passim" paper --out "$work/paper" --no-plots >/dev/null 2>"$work/paper.log" || { cat "$work/paper.log" >&2; exit 1; }
"$passim" view "$work/paper"
CHROMIUM=$chromium node "$here/view_test.mjs" "$@" "$work/tiago/view.html" "$work/paper/view.html"
