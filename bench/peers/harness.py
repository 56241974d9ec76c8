"""What the peers' command lines share: the arguments, the choice of runs, the timing and
the CSV output. Each run prints `RESULT <run> <simulated s> <wall s> <CPU s>`, the best of
--repeat calls of the peer's simulation (its start-up and CSV writing excluded)."""

import argparse
import math
import os
import time

import scenario as scn


def argument_parser(doc, repeat=True):
    """--scenario, --runs, --horizon, --out and, where the peer repeats, --repeat."""
    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    ap.add_argument("--scenario", default=scn.DEFAULT_SCENARIO)
    ap.add_argument("--runs", default="", help="comma-separated run names (default: all)")
    ap.add_argument("--horizon", type=float, default=None, help="override the horizon (s)")
    ap.add_argument("--out", default=None, help="write <run>.csv here")
    if repeat:
        ap.add_argument("--repeat", type=int, default=1, help="time the best of N calls")
    return ap


def run_selected(sc, args, simulate):
    """Times `simulate(run)` (which returns the CSV rows) on every run --runs selects."""
    wanted = [r for r in args.runs.split(",") if r]
    if args.out:
        os.makedirs(args.out, exist_ok=True)
    for run in sc["runs"]:
        if wanted and run["name"] not in wanted:
            continue
        best, best_cpu = math.inf, math.inf
        for _ in range(max(1, getattr(args, "repeat", 1))):
            t0, c0 = time.perf_counter(), time.process_time()
            rows = simulate(run)
            best = min(best, time.perf_counter() - t0)
            best_cpu = min(best_cpu, time.process_time() - c0)
        print(f"RESULT {run['name']} {sc['horizon']!r} {best!r} {best_cpu!r}", flush=True)
        if args.out:
            scn.write_csv(os.path.join(args.out, run["name"] + ".csv"), rows)
