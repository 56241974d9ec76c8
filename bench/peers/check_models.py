#!/usr/bin/env python3
"""Checks both peers' dynamics against the independent sympy reference data of passim's
tests (crates/passim/tests/data/paper_sympy.json: M, C, G, D, F, N, v̇ at 20 states and
parameter sets) and checks Y α = D v̇_r + F v_r + N for both regressors. Plain Python
(the generated code is called without numba). Exits 1 if an entry is off by more than
1e-12 relative to max(1, |reference|).
"""

import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import generated_paper as gen  # noqa: E402
import numpy_peer  # noqa: E402
import scenario as scn  # noqa: E402

DATA = os.path.join(scn.REPO, "crates", "passim", "tests", "data", "paper_sympy.json")
TOL = 1e-12


def rel(a, ref):
    a, ref = np.asarray(a, float), np.asarray(ref, float)
    return float(np.max(np.abs(a - ref) / np.maximum(1.0, np.abs(ref))))


def main():
    cases = json.load(open(DATA))["cases"]
    rng = np.random.default_rng(7)
    worst = {}

    def note(key, err):
        worst[key] = max(worst.get(key, 0.0), err)

    for c in cases:
        p = c["params"]
        a = np.array([p[n] for n in scn.ALPHA_NAMES])
        q, qd, v, tau = (np.array(c[k]) for k in ("q", "qdot", "v", "tau"))
        m = numpy_peer.PaperModel(p)
        D, F, N = m.reduced(q, v, a)
        for k, val in (("M", m.M(q, a)), ("C", m.C(q, qd, a)), ("G", m.G(q, a)), ("D", D), ("F", F), ("N", N),
                       ("vdot", np.linalg.solve(D, tau - F @ v - N))):
            note("numpy " + k, rel(val, c[k]))
        Dg, Fg, Ng = np.zeros((4, 4)), np.zeros((4, 4)), np.zeros(4)
        gen.reduced(q[3], q[4], *v, *a[:6], p["r"], p["D"], p["l1"], p["l2"], p["g"], Dg, Fg, Ng)
        for k, val in (("D", Dg), ("F", Fg), ("N", Ng), ("vdot", np.linalg.solve(Dg, tau - Fg @ v - Ng))):
            note("generated " + k, rel(val, c[k]))
        vr, vrd = rng.normal(size=4), rng.normal(size=4)
        target = D @ vrd + F @ vr + N
        note("numpy Y α", rel(m.regressor(q, v, vr, vrd) @ a, target))
        Y = np.zeros((4, 7))
        gen.regressor(q[3], q[4], *v, *vr, *vrd, p["r"], p["D"], p["l1"], p["l2"], p["g"], Y)
        note("generated Y α", rel(Y @ a, target))
    bad = {k: e for k, e in worst.items() if e > TOL}
    print(f"{len(cases)} reference cases; worst relative error per quantity:")
    for k, e in worst.items():
        print(f"  {k:14} {e:.2e}")
    print("model check:", "OK" if not bad else f"FAILED {sorted(bad)}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
