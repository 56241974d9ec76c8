#!/usr/bin/env python3
"""numba peer of passim's paper study: what a speed-minded Python user writes.

The reduced dynamics D, F, N and the regressor Y of model `paper` are generated from a
sympy derivation with common-subexpression elimination (codegen.py writes
generated_paper.py, committed beside this file). The whole closed loop — RK4 at the
scenario's step, the controller (pid, pbc, apbc), the plant's dynamics with the
disturbance and the parameter perturbation, and a hand-written 4×4 Cholesky solve — is
compiled with numba @njit (nopython mode, no fastmath), so a run is one call into
machine code. Conventions are passim's (see numpy_peer.py and docs/model.md): state
[x, y, θr, θl, θ1, θ2, ωr, ωl, ω1, ω2, ∫‖τ‖²dt, z], heading θ = θ(0) + r/(2D)(θr − θl),
controller states integrated with the plant, and the left limit at the switch-on step.

The helpers (controller, right-hand side, reference, solve) are inlined into the loop at
numba's IR level (`inline="always"`): 10–20 % faster than plain calls, since passing
a dozen arrays per call costs reference-count updates; it triples compile time. JIT
compilation is done first, on a 10 ms horizon, and is not timed.

Usage:
  python numba_peer.py [--scenario FILE] [--runs a,b] [--horizon T] [--out DIR] [--repeat N]
Prints one line per run: `RESULT <run> <simulated s> <wall s> <CPU s>` (the best of --repeat
calls of the compiled loop; CSV writing excluded).
"""

import math
import os
import sys
import time

import numpy as np
from numba import njit

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import generated_paper as gen  # noqa: E402
import harness  # noqa: E402
import scenario as scn  # noqa: E402

reduced = njit(gen.reduced)
regressor = njit(gen.regressor)

PID, PBC, APBC = 0, 1, 2
N_COLS = len(scn.COLUMNS)


@njit(inline="always")
def harmonic_sum(H, n, ch, t):
    total = 0.0
    for i in range(n[ch]):
        a, w, ph, wave = H[ch, i, 0], H[ch, i, 1], H[ch, i, 2], H[ch, i, 3]
        if wave == 0.0:
            total += a * math.sin(w * t + ph)
        else:
            total += a * math.cos(w * t + ph)
    return total


@njit(inline="always")
def signal(sig, H, n, ch, t):
    """offset + rate·t + Σ harmonics: value, first and second derivative."""
    p = sig[ch, 0] + sig[ch, 1] * t
    pd = sig[ch, 1]
    pdd = 0.0
    for i in range(n[ch]):
        a, w, ph, wave = H[ch, i, 0], H[ch, i, 1], H[ch, i, 2], H[ch, i, 3]
        s = math.sin(w * t + ph)
        c = math.cos(w * t + ph)
        if wave == 0.0:
            p += a * s
            pd += a * w * c
            pdd += -a * w * w * s
        else:
            p += a * c
            pd += -a * w * s
            pdd += -a * w * w * c
    return p, pd, pdd


@njit(inline="always")
def cholesky_solve4(D, b, out, L):
    """Solves D out = b for symmetric positive definite 4×4 D (L: 4×4 work array); False if
    D is not positive definite."""
    for j in range(4):
        s = D[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, 4):
            s = D[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    for i in range(4):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(3, -1, -1):
        s = out[i]
        for k in range(i + 1, 4):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]
    return True


@njit(inline="always")
def reference(t, ref, sig, Hs, ns, eta_d, v_d, a_d):
    wr, wl = ref[0], ref[1]
    p1, v1, a1 = signal(sig, Hs, ns, 0, t)
    p2, v2, a2 = signal(sig, Hs, ns, 1, t)
    eta_d[0] = wr * t
    eta_d[1] = wl * t
    eta_d[2] = p1
    eta_d[3] = p2
    v_d[0] = wr
    v_d[1] = wl
    v_d[2] = v1
    v_d[3] = v2
    a_d[0] = 0.0
    a_d[1] = 0.0
    a_d[2] = a1
    a_d[3] = a2


@njit(inline="always")
def heading(x, ref, geom):
    # ref = [ωr_d, ωl_d, θ(0), θr(0), θl(0)]
    return ref[2] + geom[0] / (2.0 * geom[1]) * ((x[2] - ref[3]) - (x[3] - ref[4]))


@njit(inline="always")
def control(t, x, kind, gains, a_nom, geom, ref, sig, Hs, ns, tau, zdot, W):
    """Controller torque into tau, derivative of its state into zdot. W: work arrays
    (allocated once per run, so that the loop allocates nothing)."""
    eta_d, v_d, a_d, vr, vrd, s, D, F, N, Y, _ = W
    reference(t, ref, sig, Hs, ns, eta_d, v_d, a_d)
    if kind == PID:
        for i in range(4):
            ep = eta_d[i] - x[2 + i]
            ev = v_d[i] - x[6 + i]
            tau[i] = gains[0, i] * ep + gains[1, i] * x[11 + i] + gains[2, i] * ev
            zdot[i] = ep
        return
    for i in range(4):
        e = x[2 + i] - eta_d[i]
        ed = x[6 + i] - v_d[i]
        vr[i] = v_d[i] - gains[0, i] * e
        vrd[i] = a_d[i] - gains[0, i] * ed
        s[i] = x[6 + i] - vr[i]
    r, Dw, l1, l2, g = geom[0], geom[1], geom[2], geom[3], geom[4]
    if kind == PBC:
        reduced(x[4], x[5], x[6], x[7], x[8], x[9], a_nom[0], a_nom[1], a_nom[2], a_nom[3], a_nom[4], a_nom[5],
                r, Dw, l1, l2, g, D, F, N)
        for i in range(4):
            acc = N[i] - gains[1, i] * s[i]
            for j in range(4):
                acc += D[i, j] * vrd[j] + F[i, j] * vr[j]
            tau[i] = acc
        return
    # APBC: τ = Y α̂ − kd1 s − τ̂_p, α̂̇ = −Γ_α Yᵀ s, τ̂̇_p = Γ_d s; z = [α̂ (7), τ̂_p (4)]
    regressor(x[4], x[5], x[6], x[7], x[8], x[9], vr[0], vr[1], vr[2], vr[3], vrd[0], vrd[1], vrd[2], vrd[3],
              r, Dw, l1, l2, g, Y)
    for k in range(7):
        ys = 0.0
        for i in range(4):
            ys += Y[i, k] * s[i]
        zdot[k] = -gains[2, k] * ys
    for i in range(4):
        acc = 0.0
        for k in range(7):
            acc += Y[i, k] * x[11 + k]
        tau[i] = acc - gains[1, i] * s[i] - x[18 + i]
        zdot[7 + i] = gains[3, i] * s[i]


@njit(inline="always")
def rhs(t, x, dx, kind, gains, nz, a_nom, a_plant, geom, ref, sig, Hs, ns,
        dist_on, dist, Hd, nd, pert_on, pert, Hp, np_, tau, zdot, alpha, rhs_b, vdot, W):
    control(t, x, kind, gains, a_nom, geom, ref, sig, Hs, ns, tau, zdot, W)
    D, F, N = W[6], W[7], W[8]
    for k in range(7):
        alpha[k] = a_plant[k]
    if pert_on and t >= pert[0]:
        for k in range(7):
            alpha[k] += harmonic_sum(Hp, np_, k, t)
    reduced(x[4], x[5], x[6], x[7], x[8], x[9], alpha[0], alpha[1], alpha[2], alpha[3], alpha[4], alpha[5],
            geom[0], geom[1], geom[2], geom[3], geom[4], D, F, N)
    on = dist_on and t >= dist[0]
    for i in range(4):
        b = tau[i]
        if on:
            b += dist[1] * harmonic_sum(Hd, nd, i, t)
        for j in range(4):
            b -= F[i, j] * x[6 + j]
        rhs_b[i] = b - N[i]
    if not cholesky_solve4(D, rhs_b, vdot, W[10]):
        return False
    th = heading(x, ref, geom)
    speed = 0.5 * geom[0] * (x[6] + x[7])
    dx[0] = speed * math.cos(th)
    dx[1] = speed * math.sin(th)
    for k in range(4):
        dx[2 + k] = x[6 + k]
        dx[6 + k] = vdot[k]
    dx[10] = tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2] + tau[3] * tau[3]
    for k in range(nz):
        dx[11 + k] = zdot[k]
    return True


@njit(inline="always")
def simulate(x0, n_steps, h, out_every, break_step, kind, gains, nz, a_nom, a_plant, geom, ref, sig, Hs, ns,
             dist_on, dist, Hd, nd, pert_on, pert, Hp, np_):
    n = x0.shape[0]
    n_rows = n_steps // out_every + (1 if n_steps % out_every == 0 else 0)
    out = np.zeros((n_rows, 21))
    W = (np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4),
         np.empty((4, 4)), np.empty((4, 4)), np.empty(4), np.zeros((4, 7)), np.empty((4, 4)))
    tau, zdot, alpha, rhs_b, vdot = np.empty(4), np.zeros(11), np.empty(7), np.empty(4), np.empty(4)
    x = x0.copy()
    xs = np.empty(n)
    k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    row = 0
    for k in range(n_steps + 1):
        t = k * h
        if k % out_every == 0:
            control(t, x, kind, gains, a_nom, geom, ref, sig, Hs, ns, tau, zdot, W)
            eta_d = W[0]
            out[row, 0] = t
            for i in range(4):
                out[row, 1 + i] = x[2 + i]
                out[row, 5 + i] = eta_d[i]
                out[row, 9 + i] = x[2 + i] - eta_d[i]
                out[row, 13 + i] = tau[i]
            out[row, 17] = x[0]
            out[row, 18] = x[1]
            out[row, 19] = heading(x, ref, geom)
            out[row, 20] = x[10]
            row += 1
        if k == n_steps:
            break
        t_end = t + h
        if k + 1 == break_step:
            t_end = np.nextafter(t_end, -np.inf)
        ok = rhs(t, x, k1, kind, gains, nz, a_nom, a_plant, geom, ref, sig, Hs, ns,
                 dist_on, dist, Hd, nd, pert_on, pert, Hp, np_, tau, zdot, alpha, rhs_b, vdot, W)
        for i in range(n):
            xs[i] = x[i] + k1[i] * (0.5 * h)
        ok = ok and rhs(t + 0.5 * h, xs, k2, kind, gains, nz, a_nom, a_plant, geom, ref, sig, Hs, ns,
                        dist_on, dist, Hd, nd, pert_on, pert, Hp, np_, tau, zdot, alpha, rhs_b, vdot, W)
        for i in range(n):
            xs[i] = x[i] + k2[i] * (0.5 * h)
        ok = ok and rhs(t + 0.5 * h, xs, k3, kind, gains, nz, a_nom, a_plant, geom, ref, sig, Hs, ns,
                        dist_on, dist, Hd, nd, pert_on, pert, Hp, np_, tau, zdot, alpha, rhs_b, vdot, W)
        for i in range(n):
            xs[i] = x[i] + k3[i] * h
        ok = ok and rhs(t_end, xs, k4, kind, gains, nz, a_nom, a_plant, geom, ref, sig, Hs, ns,
                        dist_on, dist, Hd, nd, pert_on, pert, Hp, np_, tau, zdot, alpha, rhs_b, vdot, W)
        if not ok:
            return out[:row], False
        for i in range(n):
            x[i] = x[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (h / 6.0)
            if not math.isfinite(x[i]):
                return out[:row], False
    return out[:row], True


def harmonics_array(channels):
    maxh = max(1, max(len(c) for c in channels))
    H = np.zeros((len(channels), maxh, 4))
    n = np.zeros(len(channels), dtype=np.int64)
    for i, c in enumerate(channels):
        n[i] = len(c)
        for j, hm in enumerate(c):
            H[i, j] = hm
    return H, n


def arguments(sc, run):
    """The compiled loop's arguments for one run of the scenario."""
    p = sc["params"]
    c = run["controller"]
    kind = {"pid": PID, "pbc": PBC, "apbc": APBC}[c["type"]]
    gains = np.zeros((4, 7))
    if kind == PID:
        gains[0, :4], gains[1, :4], gains[2, :4] = c["kp"], c["ki"], c["kd"]
    else:
        gains[0, :4], gains[1, :4] = c["gamma"], c["kd1"]
        if kind == APBC:
            gains[2, :len(c["gamma_alpha"])] = c["gamma_alpha"]
            gains[3, :4] = c["gamma_d"]
    nz = scn.CONTROLLER_STATES[c["type"]]
    ini = sc["initial"]
    x0 = scn.initial_state(sc, c["type"])
    wr, wl = scn.wheel_rates(sc)
    ref = np.array([wr, wl, ini["q"][2], ini["wheels"][0], ini["wheels"][1]])
    sig = np.array([[sc[k]["offset"], sc[k]["rate"]] for k in ("theta_1", "theta_2")])
    Hs, ns = harmonics_array([sc["theta_1"]["harmonics"], sc["theta_2"]["harmonics"]])
    Hd, nd = harmonics_array(sc["disturbance"]["channels"])
    Hp, np_ = harmonics_array(sc["perturbation"]["channels"])
    n_steps, out_every = scn.step_counts(sc)
    break_step = scn.single_break_step(sc, run)
    geom = np.array([p["r"], p["D"], p["l1"], p["l2"], p["g"]])
    return (x0, n_steps, sc["step"], out_every, break_step, kind, gains, nz, np.array(sc["alpha_nominal"]),
            np.array(sc["alpha_plant"]), geom, ref, sig, Hs, ns, run["disturbance"],
            np.array([sc["disturbance"]["start"], sc["disturbance"]["scale"]]), Hd, nd, run["perturbation"],
            np.array([sc["perturbation"]["start"]]), Hp, np_)


def run_one(sc, run):
    out, ok = simulate(*arguments(sc, run))
    if not ok:
        raise RuntimeError(f"{run['name']}: the run diverged (singular D or non-finite state)")
    return out


def warm_up(sc):
    """Compiles every specialization used (all controllers, disturbance on and off) on 10 ms."""
    short = dict(sc, horizon=10 * sc["step"])
    for run in sc["runs"]:
        run_one(short, run)


def main():
    ap = harness.argument_parser(__doc__)
    args = ap.parse_args()
    sc = scn.load(args.scenario, args.horizon)
    t0 = time.perf_counter()
    warm_up(sc)
    print(f"JIT {time.perf_counter() - t0:.2f} s (not timed)", file=sys.stderr, flush=True)
    harness.run_selected(sc, args, lambda run: run_one(sc, run))


if __name__ == "__main__":
    main()
