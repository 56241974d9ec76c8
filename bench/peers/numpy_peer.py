#!/usr/bin/env python3
"""NumPy peer of passim's paper study: the way a researcher writes it first.

Model `paper` (paper eqs. 4, 10, 11, as in docs/model.md §2): M(q), the Christoffel
C(q, q̇) and G(q) are functions that build NumPy arrays; the reduced dynamics are
D = SᵀMS, F = Sᵀ(MṠ + CS), N = SᵀG, and v̇ = np.linalg.solve(D, τ + τ_dist − F v − N).
The adaptive controller's regressor Y is built by columns: the model is linear in α,
so column k is D_k v̇_r + F_k v_r + N_k with the dynamics evaluated at α = e_k.
A plain Python RK4 loop at the scenario's step (h = 1 ms) integrates the closed loop,
with passim's conventions: state [x, y, θr, θl, θ1, θ2, ωr, ωl, ω1, ω2, ∫‖τ‖²dt, z],
heading θ = θ(0) + r/(2D)(θr − θl), controller states integrated with the plant, and
the step that ends exactly on the switch-on time of the disturbance evaluates its last
stage at the left limit (the largest double below it).

Usage:
  python numpy_peer.py [--scenario FILE] [--runs a,b] [--horizon T] [--out DIR]
Prints one line per run: `RESULT <run> <simulated s> <wall s> <CPU s>` (wall = the
simulation loop and its few array set-ups only, interpreter start-up and CSV writing excluded).
"""

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness  # noqa: E402
import scenario as scn  # noqa: E402


class PaperModel:
    """The `paper` model: generalized coordinates q = [x, y, θ, θ1, θ2], α = [m_p, m_1, m_2, I_p, I_1, I_2, I_2a]."""

    def __init__(self, params):
        self.r = params["r"]
        self.Dw = params["D"]
        self.l1 = params["l1"]
        self.l2 = params["l2"]
        self.g = params["g"]

    def S(self, q):
        r, Dw = self.r, self.Dw
        c, s = np.cos(q[2]), np.sin(q[2])
        return np.array([
            [0.5 * r * c, 0.5 * r * c, 0.0, 0.0],
            [0.5 * r * s, 0.5 * r * s, 0.0, 0.0],
            [r / (2 * Dw), -r / (2 * Dw), 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ])

    def Sdot(self, q, v):
        r, Dw = self.r, self.Dw
        c, s = np.cos(q[2]), np.sin(q[2])
        thd = r / (2 * Dw) * (v[0] - v[1])
        Sd = np.zeros((5, 4))
        Sd[0, 0] = Sd[0, 1] = -0.5 * r * s * thd
        Sd[1, 0] = Sd[1, 1] = 0.5 * r * c * thd
        return Sd

    def M(self, q, a):
        m_p, m_1, m_2, I_p, I_1, I_2 = a[:6]
        l2 = self.l2
        psi = q[2] + q[3]
        sp, cp = np.sin(psi), np.cos(psi)
        s2, c2 = np.sin(q[4]), np.cos(q[4])
        m = m_p + m_1 + m_2
        M = np.zeros((5, 5))
        M[0, 0] = M[1, 1] = m
        M[0, 2] = M[0, 3] = m_2 * l2 * s2 * sp
        M[0, 4] = -m_2 * l2 * c2 * cp
        M[1, 2] = M[1, 3] = -m_2 * l2 * s2 * cp
        M[1, 4] = -m_2 * l2 * c2 * sp
        M[2, 2] = I_p + m_2 * l2**2 * s2**2
        M[2, 3] = m_2 * l2**2 * s2**2
        M[3, 3] = I_1 + I_2 + m_2 * l2**2 * s2**2
        M[4, 4] = I_2 + m_2 * l2**2 * c2**2
        return np.triu(M) + np.triu(M, 1).T

    def dM(self, q, a):
        """dM[k] = ∂M/∂q_k (only θ, θ1, θ2 appear; θ and θ1 only through ψ = θ + θ1)."""
        m_2 = a[2]
        l2 = self.l2
        psi = q[2] + q[3]
        sp, cp = np.sin(psi), np.cos(psi)
        s2, c2 = np.sin(q[4]), np.cos(q[4])
        dpsi = np.zeros((5, 5))
        dpsi[0, 2] = dpsi[0, 3] = m_2 * l2 * s2 * cp
        dpsi[0, 4] = m_2 * l2 * c2 * sp
        dpsi[1, 2] = dpsi[1, 3] = m_2 * l2 * s2 * sp
        dpsi[1, 4] = -m_2 * l2 * c2 * cp
        dpsi = dpsi + np.triu(dpsi, 1).T
        dth2 = np.zeros((5, 5))
        dth2[0, 2] = dth2[0, 3] = m_2 * l2 * c2 * sp
        dth2[0, 4] = m_2 * l2 * s2 * cp
        dth2[1, 2] = dth2[1, 3] = -m_2 * l2 * c2 * cp
        dth2[1, 4] = m_2 * l2 * s2 * sp
        dth2[2, 2] = dth2[2, 3] = dth2[3, 3] = 2 * m_2 * l2**2 * s2 * c2
        dth2[4, 4] = -2 * m_2 * l2**2 * s2 * c2
        dth2 = np.triu(dth2) + np.triu(dth2, 1).T
        dM = np.zeros((5, 5, 5))
        dM[2] = dpsi
        dM[3] = dpsi
        dM[4] = dth2
        return dM

    def C(self, q, qd, a):
        """Christoffel form: C_ij = Σ_k ½(∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k."""
        dM = self.dM(q, a)
        return 0.5 * (np.einsum("kij,k->ij", dM, qd) + np.einsum("jik,k->ij", dM, qd)
                      - np.einsum("ijk,k->ij", dM, qd))

    def G(self, q, a):
        m_1, m_2 = a[1], a[2]
        return np.array([0.0, 0.0, 0.0, 0.5 * m_1 * self.g * self.l1 * np.cos(q[3]),
                         0.5 * m_2 * self.g * self.l2 * np.cos(q[4])])

    def reduced(self, q, v, a):
        S = self.S(q)
        Sd = self.Sdot(q, v)
        qd = S @ v
        M = self.M(q, a)
        D = S.T @ M @ S
        F = S.T @ (M @ Sd + self.C(q, qd, a) @ S)
        N = S.T @ self.G(q, a)
        return D, F, N

    def regressor(self, q, v, vr, vrd, n_alpha=6):
        """Y with Y α = D v̇_r + F v_r + N, column by column from unit parameter vectors."""
        Y = np.zeros((4, 7))
        for k in range(n_alpha):
            e = np.zeros(7)
            e[k] = 1.0
            D, F, N = self.reduced(q, v, e)
            Y[:, k] = D @ vrd + F @ vr + N
        return Y


def signal(sig, t):
    """Value, first and second derivative of offset + rate·t + Σ harmonics."""
    p, pd, pdd = sig["offset"] + sig["rate"] * t, sig["rate"], 0.0
    for a, w, ph, wave in sig["harmonics"]:
        s, c = np.sin(w * t + ph), np.cos(w * t + ph)
        if wave == scn.WAVE_SIN:
            p, pd, pdd = p + a * s, pd + a * w * c, pdd - a * w * w * s
        else:
            p, pd, pdd = p + a * c, pd - a * w * s, pdd - a * w * w * c
    return p, pd, pdd


def harmonic_sum(hs, t):
    total = 0.0
    for a, w, ph, wave in hs:
        total += a * (np.sin(w * t + ph) if wave == scn.WAVE_SIN else np.cos(w * t + ph))
    return total


class Study:
    def __init__(self, sc, run):
        self.sc = sc
        self.run = run
        self.model = PaperModel(sc["params"])
        self.nominal = np.array(sc["alpha_nominal"])
        self.alpha_plant = np.array(sc["alpha_plant"])
        self.wr, self.wl = scn.wheel_rates(sc)
        c = run["controller"]
        self.kind = c["type"]
        if self.kind == "pid":
            self.kp, self.ki, self.kd = (np.array(c[k], dtype=float) for k in ("kp", "ki", "kd"))
        elif self.kind == "pbc":
            self.gamma, self.kd1 = np.array(c["gamma"], dtype=float), np.array(c["kd1"], dtype=float)
        else:
            self.gamma, self.kd1 = np.array(c["gamma"], dtype=float), np.array(c["kd1"], dtype=float)
            self.gamma_alpha = np.zeros(7)
            self.gamma_alpha[:len(c["gamma_alpha"])] = c["gamma_alpha"]
            self.gamma_d = np.array(c["gamma_d"], dtype=float)

    def initial_state(self):
        return scn.initial_state(self.sc, self.kind)

    def reference(self, t):
        p1, v1, a1 = signal(self.sc["theta_1"], t)
        p2, v2, a2 = signal(self.sc["theta_2"], t)
        return (np.array([self.wr * t, self.wl * t, p1, p2]), np.array([self.wr, self.wl, v1, v2]),
                np.array([0.0, 0.0, a1, a2]))

    def disturbance(self, t):
        d = self.sc["disturbance"]
        if not self.run["disturbance"] or t < d["start"]:
            return np.zeros(4)
        return np.array([d["scale"] * harmonic_sum(hs, t) for hs in d["channels"]])

    def alpha(self, t):
        p = self.sc["perturbation"]
        a = self.alpha_plant.copy()
        if self.run["perturbation"] and t >= p["start"]:
            for k, hs in enumerate(p["channels"]):
                a[k] += harmonic_sum(hs, t)
        return a

    def unpack(self, x):
        ini = self.sc["initial"]
        theta = ini["q"][2] + self.model.r / (2 * self.model.Dw) * ((x[2] - ini["wheels"][0]) - (x[3] - ini["wheels"][1]))
        q = np.array([x[0], x[1], theta, x[4], x[5]])
        return q, x[2:6], x[6:10]

    def control(self, t, x):
        """Controller torque τ and the derivative of its internal state."""
        q, eta, v = self.unpack(x)
        eta_d, v_d, a_d = self.reference(t)
        z = x[11:]
        if self.kind == "pid":
            ep, ev = eta_d - eta, v_d - v
            return self.kp * ep + self.ki * z + self.kd * ev, ep
        e, ed = eta - eta_d, v - v_d
        vr = v_d - self.gamma * e
        vrd = a_d - self.gamma * ed
        s = v - vr
        if self.kind == "pbc":
            D, F, N = self.model.reduced(q, v, self.nominal)
            return D @ vrd + F @ vr + N - self.kd1 * s, np.zeros(0)
        Y = self.model.regressor(q, v, vr, vrd)
        alpha_hat, tau_hat = z[:7], z[7:11]
        zdot = np.concatenate([-self.gamma_alpha * (Y.T @ s), self.gamma_d * s])
        return Y @ alpha_hat - self.kd1 * s - tau_hat, zdot

    def rhs(self, t, x):
        q, eta, v = self.unpack(x)
        tau, zdot = self.control(t, x)
        D, F, N = self.model.reduced(q, v, self.alpha(t))
        vdot = np.linalg.solve(D, tau + self.disturbance(t) - F @ v - N)
        speed = 0.5 * self.model.r * (v[0] + v[1])
        return np.concatenate([[speed * np.cos(q[2]), speed * np.sin(q[2])], v, vdot, [tau @ tau], zdot])

    def record(self, t, x):
        q, eta, _ = self.unpack(x)
        eta_d, _, _ = self.reference(t)
        tau, _ = self.control(t, x)
        return [t, *eta, *eta_d, *(eta - eta_d), *tau, q[0], q[1], q[2], x[10]]

    def simulate(self):
        h = self.sc["step"]
        n_steps, out_every = scn.step_counts(self.sc)
        breaks = scn.break_steps(self.sc, self.run)
        x = self.initial_state()
        rows = []
        for k in range(n_steps):
            t = k * h
            if k % out_every == 0:
                rows.append(self.record(t, x))
            t_end = scn.left_limit(t + h) if (k + 1) in breaks else t + h
            k1 = self.rhs(t, x)
            k2 = self.rhs(t + 0.5 * h, x + k1 * (0.5 * h))
            k3 = self.rhs(t + 0.5 * h, x + k2 * (0.5 * h))
            k4 = self.rhs(t_end, x + k3 * h)
            x = x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
            if not np.all(np.isfinite(x)):
                raise RuntimeError(f"{self.run['name']}: non-finite state at t = {t + h}")
        if n_steps % out_every == 0:
            rows.append(self.record(n_steps * h, x))
        return rows


def main():
    args = harness.argument_parser(__doc__, repeat=False).parse_args()
    sc = scn.load(args.scenario, args.horizon)
    harness.run_selected(sc, args, lambda run: Study(sc, run).simulate())


if __name__ == "__main__":
    main()
