#!/usr/bin/env python3
"""Compares the peers' trajectories with passim's CSVs, row by row at the common times.

Usage: python compare.py --passim DIR --peer NAME=DIR [--peer NAME=DIR ...] [--tol 1e-8]

For every run present in both, prints max |Δη| (η = θr, θl, θ1, θ2, rad), max |Δτ| (N·m),
max |Δ(x, y)| (m), max |Δθ| (rad) and the number of rows compared. A peer that ran a
shorter horizon is compared over its rows only. Exits 1 if some max |Δη| exceeds --tol.
"""

import argparse
import csv
import os
import sys

ETA = ["theta_r", "theta_l", "theta_1", "theta_2"]
TAU = ["tau_r", "tau_l", "tau_1", "tau_2"]
RUNS = ["pid-nominal", "pbc-nominal", "apbc-nominal", "pid-disturbed", "pbc-disturbed", "apbc-disturbed"]


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]} if rows else {}


def compare(ref, peer):
    n = min(len(ref["t"]), len(peer["t"]))
    dt = max(abs(ref["t"][i] - peer["t"][i]) for i in range(n))
    if dt > 1e-12:
        raise ValueError(f"time columns differ (max {dt})")

    def dmax(cols):
        return max(abs(ref[c][i] - peer[c][i]) for c in cols for i in range(n))

    return {"rows": n, "t_end": ref["t"][n - 1], "eta": dmax(ETA), "tau": dmax(TAU),
            "xy": dmax(["x", "y"]), "theta": dmax(["theta"])}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--passim", required=True)
    ap.add_argument("--peer", action="append", default=[], help="NAME=DIR")
    ap.add_argument("--tol", type=float, default=1e-8)
    args = ap.parse_args()
    worst = 0.0
    print(f"{'peer':8} {'run':16} {'rows':>5} {'t_end':>6} {'max|Δη| rad':>12} {'max|Δτ| N·m':>12} "
          f"{'max|Δxy| m':>11} {'max|Δθ| rad':>11}")
    for spec in args.peer:
        name, d = spec.split("=", 1)
        for run in RUNS:
            pp, rp = os.path.join(d, run + ".csv"), os.path.join(args.passim, run + ".csv")
            if not (os.path.exists(pp) and os.path.exists(rp)):
                continue
            r = compare(read(rp), read(pp))
            worst = max(worst, r["eta"])
            print(f"{name:8} {run:16} {r['rows']:5d} {r['t_end']:6.2f} {r['eta']:12.3e} {r['tau']:12.3e} "
                  f"{r['xy']:11.3e} {r['theta']:11.3e}")
    ok = worst <= args.tol
    print(f"worst max|Δη| = {worst:.3e} rad; tolerance {args.tol:g}: {'OK' if ok else 'EXCEEDED'}")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
