#!/usr/bin/env python3
"""numba peer of passim's paper study, written for speed: same computation as numba_peer.py.

Same model, same RK4 (stage times t, t + h/2, t + h/2, t + h, combined in passim's order), the
controller evaluated at every stage, the disturbance and the parameter perturbation switched on
for t >= start, and the step that ends on the switch-on time evaluating its last stage at the
left limit (largest double below it, disturbance still off). What differs from numba_peer.py
is only how it is written:

- the generated dynamics come from `codegen.py --scalar` (generated_paper_scalar.py: the same
  expressions and CSE as generated_paper.py) and return tuples of scalars instead of writing
  into arrays; sin θ1, cos θ1, sin θ2, cos θ2 are computed once per stage and shared by the
  controller and the plant;
- everything is inlined into one loop per controller (a factory compiles one specialized
  simulation per controller kind: pid, pbc, apbc), the parameters are local scalars (tuples);
- the 4×4 solve D v̇ = b is unrolled on scalars as LDLᵀ (no square roots, the three
  substitutions multiply by the reciprocals of the four pivots): a shorter dependency chain
  than numba_peer's Cholesky, whose four sqrt and fourteen divisions sit on the critical path
  of every stage. It rounds differently, so the trajectories agree with numba_peer's to about
  1e-14 rad instead of bitwise; `--solve cholesky` is numba_peer's operation order exactly and
  gives bitwise identical CSVs;
- the time signals (reference θ1_d, θ2_d and their derivatives, disturbance eq. 51,
  perturbation eqs. 52–53) are evaluated once per distinct instant: the two midpoint stages
  share t + h/2, and the last stage of a step is reused as the first of the next when the two
  times are the same double (k·h + h is not always (k+1)·h, and at the switch-on step the last
  stage is at the left limit while the next step starts at the switch-on time itself, so both
  are evaluated); harmonics with the same frequency and phase share one sin/cos evaluation, and
  only the (frequency, phase) pairs of the signals that are on at that instant are evaluated;
- `boundscheck=False`, no fastmath; numba's default error model ("python": `error_model="numpy"`,
  which drops the zero-division checks, was measured and was not faster here).

The ablation options (--inline, --error-model, --signals, --solve, --fastmath) rebuild the
variants that were measured against each other; the defaults are the fast version.

Usage:
  python numba_fast_peer.py [--scenario FILE] [--runs a,b] [--horizon T] [--out DIR] [--repeat N]
Prints one line per run: `RESULT <run> <simulated s> <wall s> <CPU s>` (the best of --repeat
calls of the compiled loop; JIT and CSV writing excluded).
"""

import math
import os
import sys
import time

import numpy as np
from numba import njit

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import generated_paper_scalar as gen  # noqa: E402
import harness  # noqa: E402
import scenario as scn  # noqa: E402

PID, PBC, APBC = 0, 1, 2
KINDS = {"pid": PID, "pbc": PBC, "apbc": APBC}
N_STATES = {KINDS[name]: n for name, n in scn.CONTROLLER_STATES.items()}
N_SIGNAL_CHANNELS = 2 + 4 + 7  # θ1_d, θ2_d; disturbance τr, τl, τ1, τ2; perturbation α (7)


def build(kind, inline="always", error_model="python", fastmath=False, per_instant=True, solve=2):
    """Compiles (lazily) the simulation of one controller kind. Returns the njit function."""
    fm = set(fastmath) if isinstance(fastmath, frozenset) else fastmath
    jit = dict(error_model=error_model, fastmath=fm, boundscheck=False)
    inl = dict(jit, inline=inline)
    reduced = njit(**inl)(gen.reduced_s)
    regressor = njit(**inl)(gen.regressor_s)
    nx = 11 + N_STATES[kind]

    @njit(**inl)
    def hsum(Hc, nc, su, cu, ch):
        total = 0.0
        for i in range(nc[ch]):
            a, u, wave = Hc[ch, i, 0], int(Hc[ch, i, 2]), Hc[ch, i, 3]
            total += a * (su[u] if wave == 0.0 else cu[u])
        return total

    @njit(**inl)
    def signals(t, U, Hc, nc, su, cu, dist_on, dist_start, dist_scale, pert_on, pert_start, off1, rate1, off2,
                rate2, ap):
        """Everything that depends on time only, at one instant: η_d, v_d, v̇_d (θ1, θ2), the
        disturbance torques and the plant's α."""
        don = dist_on and t >= dist_start
        pon = pert_on and t >= pert_start
        # the distinct (frequency, phase) pairs in use at t: one sin and one cos each
        for j in range(U.shape[0]):
            if U[j, 2] != 0.0 or (don and U[j, 3] != 0.0) or (pon and U[j, 4] != 0.0):
                arg = U[j, 0] * t + U[j, 1]
                su[j] = math.sin(arg)
                cu[j] = math.cos(arg)
        # reference θ1_d, θ2_d: offset + rate·t + Σ harmonics (value, first, second derivative),
        # written out per channel: one inlined helper for both measured 3–5 % slower
        p1 = off1 + rate1 * t
        v1 = rate1
        a1 = 0.0
        for i in range(nc[0]):
            a, w, u, wave = Hc[0, i, 0], Hc[0, i, 1], int(Hc[0, i, 2]), Hc[0, i, 3]
            s, c = su[u], cu[u]
            if wave == 0.0:
                p1 += a * s
                v1 += a * w * c
                a1 += -a * w * w * s
            else:
                p1 += a * c
                v1 += -a * w * s
                a1 += -a * w * w * c
        p2 = off2 + rate2 * t
        v2 = rate2
        a2 = 0.0
        for i in range(nc[1]):
            a, w, u, wave = Hc[1, i, 0], Hc[1, i, 1], int(Hc[1, i, 2]), Hc[1, i, 3]
            s, c = su[u], cu[u]
            if wave == 0.0:
                p2 += a * s
                v2 += a * w * c
                a2 += -a * w * w * s
            else:
                p2 += a * c
                v2 += -a * w * s
                a2 += -a * w * w * c
        d0 = d1 = d2 = d3 = 0.0
        if don:
            d0 = dist_scale * hsum(Hc, nc, su, cu, 2)
            d1 = dist_scale * hsum(Hc, nc, su, cu, 3)
            d2 = dist_scale * hsum(Hc, nc, su, cu, 4)
            d3 = dist_scale * hsum(Hc, nc, su, cu, 5)
        al0, al1, al2, al3, al4, al5 = ap
        if pon:
            al0 += hsum(Hc, nc, su, cu, 6)
            al1 += hsum(Hc, nc, su, cu, 7)
            al2 += hsum(Hc, nc, su, cu, 8)
            al3 += hsum(Hc, nc, su, cu, 9)
            al4 += hsum(Hc, nc, su, cu, 10)
            al5 += hsum(Hc, nc, su, cu, 11)
        return (p1, p2, v1, v2, a1, a2, don, d0, d1, d2, d3, al0, al1, al2, al3, al4, al5)

    @njit(**inl)
    def rhs(t, S, x, dx, G, an, geom, ref):
        """dx = f(t, x); returns (ok, τ). S: signals at t; G: gains (tuple of tuples); an: nominal α;
        geom: (r, D, l1, l2, g); ref: (ωr_d, ωl_d, θ(0), θr(0), θl(0))."""
        p1, p2, v1, v2, a1, a2, don, d0, d1, d2, d3, al0, al1, al2, al3, al4, al5 = S
        r, Dw, l1, l2, g = geom
        wrd, wld = ref[0], ref[1]
        ed0, ed1, ed2, ed3 = wrd * t, wld * t, p1, p2
        vd0, vd1, vd2, vd3 = wrd, wld, v1, v2
        th1, th2 = x[4], x[5]
        w0, w1, w2, w3 = x[6], x[7], x[8], x[9]
        s1 = math.sin(th1)
        c1 = math.cos(th1)
        s2 = math.sin(th2)
        c2 = math.cos(th2)
        # ---- controller
        if kind == PID:
            kp, ki, kd = G[0], G[1], G[2]
            ep0, ep1, ep2, ep3 = ed0 - x[2], ed1 - x[3], ed2 - x[4], ed3 - x[5]
            tau0 = kp[0] * ep0 + ki[0] * x[11] + kd[0] * (vd0 - w0)
            tau1 = kp[1] * ep1 + ki[1] * x[12] + kd[1] * (vd1 - w1)
            tau2 = kp[2] * ep2 + ki[2] * x[13] + kd[2] * (vd2 - w2)
            tau3 = kp[3] * ep3 + ki[3] * x[14] + kd[3] * (vd3 - w3)
            dx[11], dx[12], dx[13], dx[14] = ep0, ep1, ep2, ep3
        else:
            gm, kd1 = G[0], G[1]
            vr0 = vd0 - gm[0] * (x[2] - ed0)
            vr1 = vd1 - gm[1] * (x[3] - ed1)
            vr2 = vd2 - gm[2] * (x[4] - ed2)
            vr3 = vd3 - gm[3] * (x[5] - ed3)
            vrd0 = 0.0 - gm[0] * (w0 - vd0)
            vrd1 = 0.0 - gm[1] * (w1 - vd1)
            vrd2 = a1 - gm[2] * (w2 - vd2)
            vrd3 = a2 - gm[3] * (w3 - vd3)
            sv0, sv1, sv2, sv3 = w0 - vr0, w1 - vr1, w2 - vr2, w3 - vr3
            if kind == PBC:
                (D00, D01, D02, D03, D11, D12, D13, D22, D23, D33, F00, F01, F02, F03, F10, F11, F12, F13,
                 F20, F21, F22, F23, F30, F31, F32, F33, N0, N1, N2, N3) = reduced(
                    s1, c1, s2, c2, w0, w1, w2, w3, an[0], an[1], an[2], an[3], an[4], an[5], r, Dw, l1, l2, g)
                tau0 = N0 - kd1[0] * sv0
                tau0 += D00 * vrd0 + F00 * vr0
                tau0 += D01 * vrd1 + F01 * vr1
                tau0 += D02 * vrd2 + F02 * vr2
                tau0 += D03 * vrd3 + F03 * vr3
                tau1 = N1 - kd1[1] * sv1
                tau1 += D01 * vrd0 + F10 * vr0
                tau1 += D11 * vrd1 + F11 * vr1
                tau1 += D12 * vrd2 + F12 * vr2
                tau1 += D13 * vrd3 + F13 * vr3
                tau2 = N2 - kd1[2] * sv2
                tau2 += D02 * vrd0 + F20 * vr0
                tau2 += D12 * vrd1 + F21 * vr1
                tau2 += D22 * vrd2 + F22 * vr2
                tau2 += D23 * vrd3 + F23 * vr3
                tau3 = N3 - kd1[3] * sv3
                tau3 += D03 * vrd0 + F30 * vr0
                tau3 += D13 * vrd1 + F31 * vr1
                tau3 += D23 * vrd2 + F32 * vr2
                tau3 += D33 * vrd3 + F33 * vr3
            else:
                # APBC: τ = Y α̂ − kd1 s − τ̂_p, α̂̇ = −Γ_α Yᵀ s, τ̂̇_p = Γ_d s; z = [α̂ (7), τ̂_p (4)]
                ga, gd = G[2], G[3]
                (Y00, Y01, Y02, Y03, Y04, Y05, Y10, Y11, Y12, Y13, Y14, Y15,
                 Y20, Y21, Y22, Y23, Y24, Y25, Y30, Y31, Y32, Y33, Y34, Y35) = regressor(
                    s1, c1, s2, c2, w0, w1, w2, w3, vr0, vr1, vr2, vr3, vrd0, vrd1, vrd2, vrd3, r, Dw, l1, l2, g)
                dx[11] = -ga[0] * (0.0 + Y00 * sv0 + Y10 * sv1 + Y20 * sv2 + Y30 * sv3)
                dx[12] = -ga[1] * (0.0 + Y01 * sv0 + Y11 * sv1 + Y21 * sv2 + Y31 * sv3)
                dx[13] = -ga[2] * (0.0 + Y02 * sv0 + Y12 * sv1 + Y22 * sv2 + Y32 * sv3)
                dx[14] = -ga[3] * (0.0 + Y03 * sv0 + Y13 * sv1 + Y23 * sv2 + Y33 * sv3)
                dx[15] = -ga[4] * (0.0 + Y04 * sv0 + Y14 * sv1 + Y24 * sv2 + Y34 * sv3)
                dx[16] = -ga[5] * (0.0 + Y05 * sv0 + Y15 * sv1 + Y25 * sv2 + Y35 * sv3)
                dx[17] = -ga[6] * 0.0  # Y[:, 6] (I_2a) is zero
                acc0 = 0.0 + Y00 * x[11] + Y01 * x[12] + Y02 * x[13] + Y03 * x[14] + Y04 * x[15] + Y05 * x[16]
                acc1 = 0.0 + Y10 * x[11] + Y11 * x[12] + Y12 * x[13] + Y13 * x[14] + Y14 * x[15] + Y15 * x[16]
                acc2 = 0.0 + Y20 * x[11] + Y21 * x[12] + Y22 * x[13] + Y23 * x[14] + Y24 * x[15] + Y25 * x[16]
                acc3 = 0.0 + Y30 * x[11] + Y31 * x[12] + Y32 * x[13] + Y33 * x[14] + Y34 * x[15] + Y35 * x[16]
                tau0 = acc0 - kd1[0] * sv0 - x[18]
                tau1 = acc1 - kd1[1] * sv1 - x[19]
                tau2 = acc2 - kd1[2] * sv2 - x[20]
                tau3 = acc3 - kd1[3] * sv3 - x[21]
                dx[18], dx[19], dx[20], dx[21] = gd[0] * sv0, gd[1] * sv1, gd[2] * sv2, gd[3] * sv3
        # ---- plant: D v̇ = τ + τ_d − F v − N
        (D00, D01, D02, D03, D11, D12, D13, D22, D23, D33, F00, F01, F02, F03, F10, F11, F12, F13,
         F20, F21, F22, F23, F30, F31, F32, F33, N0, N1, N2, N3) = reduced(
            s1, c1, s2, c2, w0, w1, w2, w3, al0, al1, al2, al3, al4, al5, r, Dw, l1, l2, g)
        b0, b1, b2, b3 = tau0, tau1, tau2, tau3
        if don:
            b0 += d0
            b1 += d1
            b2 += d2
            b3 += d3
        b0 = b0 - F00 * w0 - F01 * w1 - F02 * w2 - F03 * w3 - N0
        b1 = b1 - F10 * w0 - F11 * w1 - F12 * w2 - F13 * w3 - N1
        b2 = b2 - F20 * w0 - F21 * w1 - F22 * w2 - F23 * w3 - N2
        b3 = b3 - F30 * w0 - F31 * w1 - F32 * w2 - F33 * w3 - N3
        if solve == 0:
            # Cholesky D = L Lᵀ, unrolled (same operation order as numba_peer.cholesky_solve4)
            q0 = D00
            ok = q0 > 0.0
            L00 = math.sqrt(q0)
            L10 = D01 / L00
            L20 = D02 / L00
            L30 = D03 / L00
            q1 = D11 - L10 * L10
            ok = ok and q1 > 0.0
            L11 = math.sqrt(q1)
            L21 = (D12 - L20 * L10) / L11
            L31 = (D13 - L30 * L10) / L11
            q2 = D22 - L20 * L20 - L21 * L21
            ok = ok and q2 > 0.0
            L22 = math.sqrt(q2)
            L32 = (D23 - L30 * L20 - L31 * L21) / L22
            q3 = D33 - L30 * L30 - L31 * L31 - L32 * L32
            ok = ok and q3 > 0.0
            L33 = math.sqrt(q3)
            y0 = b0 / L00
            y1 = (b1 - L10 * y0) / L11
            y2 = (b2 - L20 * y0 - L21 * y1) / L22
            y3 = (b3 - L30 * y0 - L31 * y1 - L32 * y2) / L33
            u3 = y3 / L33
            u2 = (y2 - L32 * u3) / L22
            u1 = (y1 - L21 * u2 - L31 * u3) / L11
            u0 = (y0 - L10 * u1 - L20 * u2 - L30 * u3) / L00
        elif solve == 1:
            # Cholesky with the reciprocals of the diagonal
            q0 = D00
            ok = q0 > 0.0
            L00 = math.sqrt(q0)
            iL0 = 1.0 / L00
            L10 = D01 * iL0
            L20 = D02 * iL0
            L30 = D03 * iL0
            q1 = D11 - L10 * L10
            ok = ok and q1 > 0.0
            L11 = math.sqrt(q1)
            iL1 = 1.0 / L11
            L21 = (D12 - L20 * L10) * iL1
            L31 = (D13 - L30 * L10) * iL1
            q2 = D22 - L20 * L20 - L21 * L21
            ok = ok and q2 > 0.0
            L22 = math.sqrt(q2)
            iL2 = 1.0 / L22
            L32 = (D23 - L30 * L20 - L31 * L21) * iL2
            q3 = D33 - L30 * L30 - L31 * L31 - L32 * L32
            ok = ok and q3 > 0.0
            L33 = math.sqrt(q3)
            iL3 = 1.0 / L33
            y0 = b0 * iL0
            y1 = (b1 - L10 * y0) * iL1
            y2 = (b2 - L20 * y0 - L21 * y1) * iL2
            y3 = (b3 - L30 * y0 - L31 * y1 - L32 * y2) * iL3
            u3 = y3 * iL3
            u2 = (y2 - L32 * u3) * iL2
            u1 = (y1 - L21 * u2 - L31 * u3) * iL1
            u0 = (y0 - L10 * u1 - L20 * u2 - L30 * u3) * iL0
        else:
            # LDLᵀ (no square roots), reciprocals of the pivots
            i0 = 1.0 / D00
            l10 = D01 * i0
            l20 = D02 * i0
            l30 = D03 * i0
            q1 = D11 - l10 * D01
            i1 = 1.0 / q1
            e21 = D12 - l20 * D01
            e31 = D13 - l30 * D01
            l21 = e21 * i1
            l31 = e31 * i1
            q2 = D22 - l20 * D02 - l21 * e21
            i2 = 1.0 / q2
            e32 = D23 - l30 * D02 - l31 * e21
            l32 = e32 * i2
            q3 = D33 - l30 * D03 - l31 * e31 - l32 * e32
            i3 = 1.0 / q3
            ok = D00 > 0.0 and q1 > 0.0 and q2 > 0.0 and q3 > 0.0
            y1 = b1 - l10 * b0
            y2 = b2 - l20 * b0 - l21 * y1
            y3 = b3 - l30 * b0 - l31 * y1 - l32 * y2
            u3 = y3 * i3
            u2 = y2 * i2 - l32 * u3
            u1 = y1 * i1 - l21 * u2 - l31 * u3
            u0 = b0 * i0 - l10 * u1 - l20 * u2 - l30 * u3
        th = ref[2] + r / (2.0 * Dw) * ((x[2] - ref[3]) - (x[3] - ref[4]))
        speed = 0.5 * r * (w0 + w1)
        dx[0] = speed * math.cos(th)
        dx[1] = speed * math.sin(th)
        dx[2], dx[3], dx[4], dx[5] = w0, w1, w2, w3
        dx[6], dx[7], dx[8], dx[9] = u0, u1, u2, u3
        dx[10] = tau0 * tau0 + tau1 * tau1 + tau2 * tau2 + tau3 * tau3
        return ok, tau0, tau1, tau2, tau3

    @njit(**jit)
    def simulate(x0, n_steps, h, out_every, break_step, G, an, ap, geom, ref, sigp, U, Hc, nc,
                 dist_on, dist_start, dist_scale, pert_on, pert_start):
        off1, rate1, off2, rate2 = sigp
        n_rows = n_steps // out_every + (1 if n_steps % out_every == 0 else 0)
        out = np.zeros((n_rows, 21))
        su, cu = np.empty(U.shape[0]), np.empty(U.shape[0])
        x = x0.copy()
        xs = np.empty(nx)
        k1, k2, k3, k4 = np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx)
        hh = 0.5 * h
        h6 = h / 6.0
        t_s = np.nan
        S_s = signals(0.0, U, Hc, nc, su, cu, dist_on, dist_start, dist_scale, pert_on, pert_start,
                      off1, rate1, off2, rate2, ap)
        row = 0
        for k in range(n_steps + 1):
            t = k * h
            if per_instant:
                if t != t_s:
                    S_s = signals(t, U, Hc, nc, su, cu, dist_on, dist_start, dist_scale, pert_on, pert_start,
                                  off1, rate1, off2, rate2, ap)
                S0 = S_s
            else:
                S0 = signals(t, U, Hc, nc, su, cu, dist_on, dist_start, dist_scale, pert_on, pert_start,
                             off1, rate1, off2, rate2, ap)
            ok, tau0, tau1, tau2, tau3 = rhs(t, S0, x, k1, G, an, geom, ref)
            if k % out_every == 0:
                eta_d0, eta_d1, eta_d2, eta_d3 = ref[0] * t, ref[1] * t, S0[0], S0[1]
                out[row, 0] = t
                out[row, 1], out[row, 2], out[row, 3], out[row, 4] = x[2], x[3], x[4], x[5]
                out[row, 5], out[row, 6], out[row, 7], out[row, 8] = eta_d0, eta_d1, eta_d2, eta_d3
                out[row, 9], out[row, 10] = x[2] - eta_d0, x[3] - eta_d1
                out[row, 11], out[row, 12] = x[4] - eta_d2, x[5] - eta_d3
                out[row, 13], out[row, 14], out[row, 15], out[row, 16] = tau0, tau1, tau2, tau3
                out[row, 17], out[row, 18] = x[0], x[1]
                out[row, 19] = ref[2] + geom[0] / (2.0 * geom[1]) * ((x[2] - ref[3]) - (x[3] - ref[4]))
                out[row, 20] = x[10]
                row += 1
            if k == n_steps:
                break
            t_end = t + h
            if k + 1 == break_step:
                t_end = np.nextafter(t_end, -np.inf)
            tm = t + hh
            Sm = signals(tm, U, Hc, nc, su, cu, dist_on, dist_start, dist_scale, pert_on, pert_start,
                         off1, rate1, off2, rate2, ap)
            for i in range(nx):
                xs[i] = x[i] + k1[i] * hh
            ok2 = rhs(tm, Sm, xs, k2, G, an, geom, ref)[0]
            if not per_instant:
                Sm = signals(tm, U, Hc, nc, su, cu, dist_on, dist_start, dist_scale, pert_on, pert_start,
                             off1, rate1, off2, rate2, ap)
            for i in range(nx):
                xs[i] = x[i] + k2[i] * hh
            ok3 = rhs(tm, Sm, xs, k3, G, an, geom, ref)[0]
            Se = signals(t_end, U, Hc, nc, su, cu, dist_on, dist_start, dist_scale, pert_on, pert_start,
                         off1, rate1, off2, rate2, ap)
            for i in range(nx):
                xs[i] = x[i] + k3[i] * h
            ok4 = rhs(t_end, Se, xs, k4, G, an, geom, ref)[0]
            t_s, S_s = t_end, Se
            if not (ok and ok2 and ok3 and ok4):
                return out[:row], False
            finite = True
            for i in range(nx):
                x[i] = x[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * h6
                finite = finite and math.isfinite(x[i])
            if not finite:
                return out[:row], False
        return out[:row], True

    return simulate


def signal_tables(sc):
    """Harmonics of all time signals, with the distinct (frequency, phase) pairs numbered:
    U[j] = (frequency, phase, used by the reference, by the disturbance, by the perturbation);
    Hc[channel, i] = (amplitude, frequency, j, wave)."""
    channels = ([sc["theta_1"]["harmonics"], sc["theta_2"]["harmonics"]] + sc["disturbance"]["channels"]
                + sc["perturbation"]["channels"])
    assert len(channels) == N_SIGNAL_CHANNELS
    pairs, used = [], []
    maxh = max(1, max(len(c) for c in channels))
    Hc = np.zeros((len(channels), maxh, 4))
    nc = np.zeros(len(channels), dtype=np.int64)
    for ch, c in enumerate(channels):
        nc[ch] = len(c)
        for i, (a, w, ph, wave) in enumerate(c):
            if (w, ph) not in pairs:
                pairs.append((w, ph))
                used.append([0.0, 0.0, 0.0])
            j = pairs.index((w, ph))
            Hc[ch, i] = (a, w, j, wave)
            used[j][0 if ch < 2 else 1 if ch < 6 else 2] = 1.0
    U = np.array([p + tuple(u) for p, u in zip(pairs, used)], dtype=np.float64).reshape(-1, 5)
    return U, Hc, nc


def arguments(sc, run):
    """The compiled loop's arguments for one run of the scenario."""
    p = sc["params"]
    c = run["controller"]
    kind = KINDS[c["type"]]
    f4 = lambda v: tuple(float(e) for e in v)  # noqa: E731
    if kind == PID:
        G = (f4(c["kp"]), f4(c["ki"]), f4(c["kd"]))
    elif kind == PBC:
        G = (f4(c["gamma"]), f4(c["kd1"]))
    else:
        ga = list(c["gamma_alpha"]) + [0.0] * (7 - len(c["gamma_alpha"]))
        G = (f4(c["gamma"]), f4(c["kd1"]), tuple(float(e) for e in ga), f4(c["gamma_d"]))
    ini = sc["initial"]
    x0 = scn.initial_state(sc, c["type"])
    wr, wl = scn.wheel_rates(sc)
    ref = (float(wr), float(wl), float(ini["q"][2]), float(ini["wheels"][0]), float(ini["wheels"][1]))
    sigp = (sc["theta_1"]["offset"], sc["theta_1"]["rate"], sc["theta_2"]["offset"], sc["theta_2"]["rate"])
    U, Hc, nc = signal_tables(sc)
    n_steps, out_every = scn.step_counts(sc)
    break_step = scn.single_break_step(sc, run)
    geom = (p["r"], p["D"], p["l1"], p["l2"], p["g"])
    an = tuple(float(v) for v in sc["alpha_nominal"][:6])
    ap = tuple(float(v) for v in sc["alpha_plant"][:6])
    return kind, (x0, n_steps, sc["step"], out_every, break_step, G, an, ap, geom, ref, sigp, U, Hc, nc,
                  run["disturbance"], sc["disturbance"]["start"], sc["disturbance"]["scale"],
                  run["perturbation"], sc["perturbation"]["start"])


_SIMS = {}


def simulator(kind, **opts):
    key = (kind, tuple(sorted(opts.items())))
    if key not in _SIMS:
        _SIMS[key] = build(kind, **opts)
    return _SIMS[key]


def run_one(sc, run, **opts):
    kind, args = arguments(sc, run)
    out, ok = simulator(kind, **opts)(*args)
    if not ok:
        raise RuntimeError(f"{run['name']}: the run diverged (singular D or non-finite state)")
    return out


def warm_up(sc, **opts):
    """Compiles every specialization used (one per controller kind) on 10 ms."""
    short = dict(sc, horizon=10 * sc["step"])
    for run in sc["runs"]:
        run_one(short, run, **opts)


def main():
    ap = harness.argument_parser(__doc__)
    ab = ap.add_argument_group("ablation (defaults: the fast version)")
    ab.add_argument("--inline", choices=["always", "never"], default="always",
                    help="numba IR-level inlining of the helpers (never: LLVM decides)")
    ab.add_argument("--error-model", choices=["numpy", "python"], default="python",
                    help="numba's error model (numpy: no zero-division checks; measured no faster here)")
    ab.add_argument("--signals", choices=["per-instant", "per-stage"], default="per-instant",
                    help="evaluate the time signals once per distinct instant or at every stage")
    ab.add_argument("--solve", choices=["cholesky", "cholesky-recip", "ldl"], default="ldl",
                    help="4x4 solve: cholesky = numba_peer's (bitwise identical results), cholesky-recip = "
                         "the same with reciprocals of the diagonal, ldl = LDLᵀ without square roots")
    ab.add_argument("--fastmath", default="",
                    help="numba fastmath: 'all' (fastmath=True) or a comma-separated set of LLVM flags "
                         "(default: none)")
    args = ap.parse_args()
    fm = True if args.fastmath == "all" else (frozenset(f for f in args.fastmath.split(",") if f) or False)
    opts = dict(inline=args.inline, error_model=args.error_model, fastmath=fm,
                per_instant=args.signals == "per-instant",
                solve=["cholesky", "cholesky-recip", "ldl"].index(args.solve))
    sc = scn.load(args.scenario, args.horizon)
    t0 = time.perf_counter()
    warm_up(sc, **opts)
    print(f"JIT {time.perf_counter() - t0:.2f} s (not timed); options {opts}", file=sys.stderr, flush=True)
    harness.run_selected(sc, args, lambda run: run_one(sc, run, **opts))


if __name__ == "__main__":
    main()
