#!/usr/bin/env python3
"""A numba peer running the samples of a passim sweep one at a time, for sweep throughput.

The workload is read from passim's own output, so that it is the same samples: every row
of `samples.csv` (one per sample and run) names a run of the base scenario and holds the
sample's values of the varied keys. Supported keys are those of
`scenarios/robustness.toml`: `plant.<α name>` (a factor on that entry of the plant's α,
as passim's `[plant]`) and `disturbance.scale`. A sample's scenario is the base scenario
with those values set, exactly as passim builds it (`crates/passim/src/study/sweep.rs`).

Two passes over all rows, each run one at a time on the peer's compiled loop (JIT on a
10 ms horizon first, not timed):
  timed   the scenario's own output interval (the peer's CSV rows, every 10 ms in the paper
          study; passim's sweep also builds an output record at that interval), best of
          --repeat passes over all rows; each call's set-up (`arguments`) is timed with it,
          as in the study's tables. Prints `RESULT sweep <samples> <rows> <wall s> <CPU s>`
          and `RESULT run <run> <rows> <wall s> <CPU s>` for each run of that best pass.
  check   a row per integration step (untimed: the output array is ten times larger), from
          which every metric of `samples.csv` is recomputed as passim computes it
          (`crates/passim/src/study/metrics.rs`: trapezoidal ∫e² dt per window, clipped at
          the window's ends, RMS = sqrt(∫e² dt / covered length); max |e| over the step
          points in the window; the effort ∫‖τ‖² dt at the last step point) and compared with
          passim's: a metric agrees when |Δ| <= max(--tol · |passim's value|, --atol) (values
          of a few µrad, as some max |e| of the wheels over 5-10 s, agree in absolute terms,
          not to 1e-8 of themselves). Prints `AGREE <column> <max |Δ|> <max |Δ|/|passim|>
          <rows outside the tolerance>` per metric column and `AGREE status <rows whose
          completed/diverged status differs>`.

Usage:
  python sweep_peer.py --peer numba-fast|numba --sweep-dir PASSIM_SWEEP_OUT [--repeat N]
      [--tol 1e-8] [--atol 1e-11]
Exits 1 if a metric is outside the tolerance or a status differs.
"""

import argparse
import csv
import math
import os
import sys
import time
import tomllib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scenario as scn  # noqa: E402

COORDS = ["theta_r", "theta_l", "theta_1", "theta_2"]
# Columns of the peers' output rows (scn.COLUMNS): t, e_r … e_2, the effort.
T_COL, E_COLS, EFFORT_COL = 0, slice(9, 13), 20


def peer(name):
    """(warm_up(sc), call(sc, run) -> (rows, completed)) of a numba peer."""
    if name == "numba":
        import numba_peer as m

        return m.warm_up, lambda sc, run: m.simulate(*m.arguments(sc, run))
    if name == "numba-fast":
        import numba_fast_peer as m

        def call(sc, run):
            kind, a = m.arguments(sc, run)
            return m.simulator(kind)(*a)

        return m.warm_up, call
    raise ValueError(f"unknown peer {name!r}")


def sample_scenario(base, keys, values):
    """The base scenario (scn.load) with the sweep's values set."""
    alpha = list(base["alpha_plant"])
    dist = dict(base["disturbance"])
    for key, x in zip(keys, values):
        if key.startswith("plant.") and key[6:] in scn.ALPHA_NAMES:
            i = scn.ALPHA_NAMES.index(key[6:])
            alpha[i] = base["params"][key[6:]] * x
        elif key == "disturbance.scale":
            dist["scale"] = x
        else:
            raise ValueError(f"the sweep peer does not vary {key!r} (only plant.<α name> and disturbance.scale)")
    return dict(base, alpha_plant=alpha, disturbance=dist)


def window_metrics(t, e, windows):
    """Per window (start, end, closed): RMS and max |e| of the four coordinates, as passim's
    MetricsObserver computes them from the step points t (n) and e (n × 4)."""
    sq = e * e
    t0, t1, s0, s1 = t[:-1], t[1:], sq[:-1], sq[1:]
    span = t1 - t0
    out = []
    for start, end, closed in windows:
        lo, hi = np.maximum(t0, start), np.minimum(t1, end)
        inside = hi > lo  # passim skips a step with t1 <= start or t0 >= end
        a = np.where((lo == t0)[:, None], s0, s0 + (s1 - s0) * ((lo - t0) / span)[:, None])
        b = np.where((hi == t1)[:, None], s1, s0 + (s1 - s0) * ((hi - t0) / span)[:, None])
        integral = ((0.5 * (hi - lo))[inside, None] * (a[inside] + b[inside])).sum(axis=0)
        covered = max(0.0, min(t[-1], end) - max(t[0], start))
        rms = np.sqrt(integral / covered) if covered > 0.0 else np.full(4, np.nan)
        held = (t >= start) & ((t < end) | (closed & (t <= end)))
        mx = np.abs(e[held]).max(axis=0) if held.any() else np.full(4, np.nan)
        out.append((rms, mx))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--peer", required=True, choices=["numba-fast", "numba"])
    ap.add_argument("--sweep-dir", required=True, help="output directory of `passim sweep`")
    ap.add_argument("--repeat", type=int, default=1, help="best of N timed passes")
    ap.add_argument("--tol", type=float, default=1e-8, help="largest relative difference of a metric")
    ap.add_argument("--atol", type=float, default=1e-11, help="absolute difference always accepted")
    args = ap.parse_args()

    # passim's copies of its inputs, so that the workload is what passim ran
    with open(os.path.join(args.sweep_dir, "sweep.toml"), "rb") as f:
        sweep = tomllib.load(f)
    base_path = os.path.join(args.sweep_dir, "base-scenario.toml")
    base = scn.load(base_path)
    with open(base_path, "rb") as f:
        raw_windows = tomllib.load(f)["metrics"]["windows"]
    windows = [(float(w["start"]), float(w["end"]), bool(w.get("closed", False))) for w in raw_windows]
    window_names = [w["name"] for w in raw_windows]
    keys = [v["key"] for v in sweep["vary"]]
    runs = {r["name"]: r for r in base["runs"]}
    with open(os.path.join(args.sweep_dir, "samples.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    jobs = [(sample_scenario(base, keys, [float(r[k]) for k in keys]), runs[r["run"]]) for r in rows]
    samples = len({r["sample"] for r in rows})

    warm_up, call = peer(args.peer)
    t0 = time.perf_counter()
    warm_up(base)
    print(f"JIT {time.perf_counter() - t0:.2f} s (not timed)", file=sys.stderr, flush=True)

    # --- timed passes
    best = (math.inf, math.inf, None)
    for _ in range(max(1, args.repeat)):
        per_run = {}
        w0, c0 = time.perf_counter(), time.process_time()
        for sc, run in jobs:
            a, b = time.perf_counter(), time.process_time()
            call(sc, run)
            w, c, n = per_run.get(run["name"], (0.0, 0.0, 0))
            per_run[run["name"]] = (w + time.perf_counter() - a, c + time.process_time() - b, n + 1)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        if wall < best[0]:
            best = (wall, cpu, per_run)
    wall, cpu, per_run = best
    print(f"RESULT sweep {samples} {len(jobs)} {wall!r} {cpu!r}", flush=True)
    for name, (w, c, n) in per_run.items():
        print(f"RESULT run {name} {n} {w!r} {c!r}", flush=True)

    # --- check pass: a row per step, every metric of samples.csv recomputed
    cols = [f"{kind}_{w}_{c}" for w in window_names for kind in ("rms", "max") for c in COORDS] + ["effort"]
    worst_abs, worst_rel, outside = dict.fromkeys(cols, 0.0), dict.fromkeys(cols, 0.0), dict.fromkeys(cols, 0)
    status_differs = 0
    for r, (sc, run) in zip(rows, jobs):
        out, completed = call(dict(sc, output_interval=sc["step"]), run)
        if completed != (r["status"] == "completed"):
            status_differs += 1
            continue
        if not completed:
            continue  # a diverged run's metrics end where it stopped: the status is what is compared
        mine = {}
        for name, (rms, mx) in zip(window_names, window_metrics(out[:, T_COL], out[:, E_COLS], windows)):
            for j, c in enumerate(COORDS):
                mine[f"rms_{name}_{c}"], mine[f"max_{name}_{c}"] = float(rms[j]), float(mx[j])
        mine["effort"] = float(out[-1, EFFORT_COL])
        for c in cols:
            ref = float(r[c]) if r[c] != "" else math.nan
            if math.isnan(ref) and math.isnan(mine[c]):
                continue
            d = abs(mine[c] - ref)
            if math.isnan(d):  # NaN on one side only
                d = rel = math.inf
            else:
                rel = d / abs(ref) if ref != 0.0 else (0.0 if d == 0.0 else math.inf)
            worst_abs[c], worst_rel[c] = max(worst_abs[c], d), max(worst_rel[c], rel)
            outside[c] += not d <= max(args.tol * abs(ref), args.atol)
    bad = status_differs > 0
    for c in cols:
        print(f"AGREE {c} {worst_abs[c]!r} {worst_rel[c]!r} {outside[c]}")
        bad = bad or outside[c] > 0
    print(f"AGREE status {status_differs}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
