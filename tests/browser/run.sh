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
# COLLADA and OBJ meshes: the TIAGo URDF with its base drawn from an OBJ box and its head's
# second link from a COLLADA box (Z-up), found through --mesh-path.
fixture=$work/meshes/robots/tiago_description/meshes
mkdir -p "$fixture/pmb2/base" "$fixture/head"
sed -e 's|meshes/pmb2/base/base.stl|meshes/pmb2/base/base.obj|' -e 's|meshes/head/head_2.stl|meshes/head/head_2.dae|' \
    "$repo/robots/tiago/tiago.urdf" >"$work/tiago-meshes.urdf"
grep -q 'base/base.obj' "$work/tiago-meshes.urdf" && grep -q 'head/head_2.dae' "$work/tiago-meshes.urdf" ||
    { echo "run.sh: the TIAGo URDF has no pmb2/base/base.stl or head/head_2.stl mesh" >&2; exit 1; }
{
    echo "# a box 0.5 x 0.5 x 0.3 m"
    for v in "-.25 -.25 0" ".25 -.25 0" ".25 .25 0" "-.25 .25 0" "-.25 -.25 .3" ".25 -.25 .3" ".25 .25 .3" "-.25 .25 .3"; do echo "v $v"; done
    printf 'f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n'
} >"$fixture/pmb2/base/base.obj"
cat >"$fixture/head/head_2.dae" <<'DAE'
<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="box"><mesh>
      <source id="box-pos"><float_array id="box-pos-a" count="24">-0.03 -0.1 -0.02 0.03 -0.1 -0.02 0.03 0.1 -0.02 -0.03 0.1 -0.02 -0.03 -0.1 0.02 0.03 -0.1 0.02 0.03 0.1 0.02 -0.03 0.1 0.02</float_array>
        <technique_common><accessor source="#box-pos-a" count="8" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
      <vertices id="box-v"><input semantic="POSITION" source="#box-pos"/></vertices>
      <triangles count="12"><input semantic="VERTEX" source="#box-v" offset="0"/>
        <p>0 2 1 0 3 2 4 5 6 4 6 7 0 1 5 0 5 4 1 2 6 1 6 5 2 3 7 2 7 6 3 0 4 3 4 7</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="scene"><node id="n"><instance_geometry url="#box"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
DAE
sed 's|^urdf = ".*"|urdf = "'"$work"'/tiago-meshes.urdf"|' "$work/tiago.toml" >"$work/tiago-meshes.toml"
"$passim" run "$work/tiago-meshes.toml" --out "$work/tiago-meshes" --no-plots >/dev/null 2>"$work/tiago-meshes.log" ||
    [[ $? == 3 ]] || { cat "$work/tiago-meshes.log" >&2; exit 1; }
"$passim" view "$work/tiago-meshes" --run apbc-payload --mesh-path "$work/meshes" 2>"$work/meshes.log" ||
    { cat "$work/meshes.log" >&2; exit 1; }
cat "$work/meshes.log"
grep -q '(2 mesh file(s) embedded)' "$work/meshes.log" ||
    { echo "run.sh: the COLLADA and OBJ meshes were not embedded:" >&2; cat "$work/meshes.log" >&2; exit 1; }
"$passim" paper --out "$work/paper" --no-plots >/dev/null 2>"$work/paper.log" || { cat "$work/paper.log" >&2; exit 1; }
"$passim" view "$work/paper"
CHROMIUM=$chromium node "$here/view_test.mjs" "$@" "$work/tiago/view.html" "$work/paper/view.html" "$work/tiago-meshes/view.html"
