"""Symbolic reference dynamics of both models (`paper` and `rigid`) from their energies.

For each model, with q = [x, y, theta, theta1, theta2] and qdot its rate:

  M    = d^2 T / d qdot^2
  C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qdot_k    (Christoffel symbols)
  G    = dV/dq
  S(q) of paper eq. (8), qdot = S v with v = [w_r, w_l, w1, w2]
  Sdot = dS/dt along qdot = S v (only theta varies in S)
  D    = S^T M S,  F = S^T (M Sdot + C S),  N = S^T G
  vdot = D^-1 (tau - F v - N)

The energies are those of the contract (shared spec, model.md):

  paper: T = 1/2 m_p(xd^2+yd^2) + 1/2 I_p thd^2 + 1/2 m_1(xd^2+yd^2) + 1/2 I_1 th1d^2
             + 1/2 m_2(x2d^2+y2d^2) + 1/2 I_2(th1d^2+th2d^2),
         x2 = x - l2 sin(th2) cos(th+th1), y2 = y - l2 sin(th2) sin(th+th1)   (paper eqs. 4, 10)
         V = 1/2 l1 m_1 g sin(th1) + m_2 g (l1 + 1/2 l2 sin(th2))             (paper eq. 11)
  rigid: base m_p at (x,y,0), yaw inertia I_p; link 1 (yaw psi = th+th1) m_1 at height l1/2,
         inertia I_1 about the vertical; link 2 along u = (c2 cos psi, c2 sin psi, s2), m_2 at
         (x,y,l1) + l2/2 u, inertia I_2a about u and I_2 about the transverse axes; its
         angular velocity is psid e_z + th2d a with a = (sin psi, -cos psi, 0) the joint axis
         (link 1's -y axis).  V = g (m_1 l1/2 + m_2 (l1 + l2/2 sin th2)).

Every symbolic expression is evaluated with mpmath at 50 significant digits on exact binary
parameter/state values, then rounded once to double, so the JSON values are correctly
rounded results of the formulas (up to the last unit).

Checks made here (the script fails if one does not hold):
  * M q_ddot + C qdot + G equals the Euler-Lagrange expression d/dt dL/dqdot - dL/dq (symbolic),
  * Mdot - 2C and Ddot - 2F are skew-symmetric (symbolic),
  * S^T A^T = 0 with A = [sin th, -cos th, 0, 0, 0] (symbolic),
  * D is positive definite and D vdot + F v + N = tau at every case (numeric),
  * rigid: M, C qdot, G agree with Pinocchio (references/pinocchio_rigid.py) to 1e-10 at the
    cases of rigid_sympy.json and of rigid_pinocchio.json, if pinocchio is installed.

Writes crates/passim/tests/data/paper_sympy.json and crates/passim/tests/data/rigid_sympy.json.
Run: python references/sympy_models.py
"""

import os
import sys
import time

import mpmath
import numpy as np
import sympy as sp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cases as common  # noqa: E402

SEEDS = {"paper": 20240612, "rigid": 20240613}
DPS = 50  # mpmath working precision (decimal digits)
PIN_TOL = 1e-10

# ---------------------------------------------------------------------------------------------
# Symbols
# ---------------------------------------------------------------------------------------------
P = {name: sp.Symbol(name, real=True) for name in common.PARAM_NAMES}
q = sp.Matrix(sp.symbols("x y theta theta1 theta2", real=True))
qd = sp.Matrix(sp.symbols("xd yd thetad theta1d theta2d", real=True))
qdd = sp.Matrix(sp.symbols("xdd ydd thetadd theta1dd theta2dd", real=True))
v = sp.Matrix(sp.symbols("w_r w_l w_1 w_2", real=True))
tau = sp.Matrix(sp.symbols("tau_r tau_l tau_1 tau_2", real=True))
x, y, th, th1, th2 = q
m_p, m_1, m_2 = P["m_p"], P["m_1"], P["m_2"]
I_p, I_1, I_2, I_2a = P["I_p"], P["I_1"], P["I_2"], P["I_2a"]
r, Dw, l1, l2, g = P["r"], P["D"], P["l1"], P["l2"], P["g"]


def vel(expr_vec):
    """Time derivative of a position vector (function of q) along qd."""
    return expr_vec.jacobian(q) * qd


def energies(model):
    """(T, V) of the given model as sympy expressions in q, qd and the parameters."""
    if model == "paper":
        psi = th + th1
        p2 = sp.Matrix([x - l2 * sp.sin(th2) * sp.cos(psi), y - l2 * sp.sin(th2) * sp.sin(psi)])
        v2 = vel(p2)
        xd, yd, thd, th1d, th2d = qd
        T = (
            sp.Rational(1, 2) * m_p * (xd**2 + yd**2)
            + sp.Rational(1, 2) * I_p * thd**2
            + sp.Rational(1, 2) * m_1 * (xd**2 + yd**2)
            + sp.Rational(1, 2) * I_1 * th1d**2
            + sp.Rational(1, 2) * m_2 * (v2.dot(v2))
            + sp.Rational(1, 2) * I_2 * (th1d**2 + th2d**2)
        )
        V = sp.Rational(1, 2) * l1 * m_1 * g * sp.sin(th1) + m_2 * g * (l1 + sp.Rational(1, 2) * l2 * sp.sin(th2))
        return T, V
    if model == "rigid":
        psi = th + th1
        xd, yd, thd, th1d, th2d = qd
        psid = thd + th1d
        # base and link 1: translation of (x, y, const), rotation about the vertical
        T_base = sp.Rational(1, 2) * m_p * (xd**2 + yd**2) + sp.Rational(1, 2) * I_p * thd**2
        T_l1 = sp.Rational(1, 2) * m_1 * (xd**2 + yd**2) + sp.Rational(1, 2) * I_1 * psid**2
        # link 2
        u = sp.Matrix([sp.cos(th2) * sp.cos(psi), sp.cos(th2) * sp.sin(psi), sp.sin(th2)])
        c2 = sp.Matrix([x, y, l1]) + l2 / 2 * u
        vc2 = vel(c2)
        axis2 = sp.Matrix([sp.sin(psi), -sp.cos(psi), 0])  # world direction of link 1's -y axis
        omega2 = psid * sp.Matrix([0, 0, 1]) + th2d * axis2
        w_u = omega2.dot(u)
        T_l2 = sp.Rational(1, 2) * m_2 * vc2.dot(vc2) + sp.Rational(1, 2) * (
            I_2a * w_u**2 + I_2 * (omega2.dot(omega2) - w_u**2)
        )
        T = T_base + T_l1 + T_l2
        V = g * (m_1 * l1 / 2 + m_2 * c2[2])
        return T, V
    raise ValueError(model)


def S_matrix():
    c, s = sp.cos(th), sp.sin(th)
    return sp.Matrix(
        [
            [r / 2 * c, r / 2 * c, 0, 0],
            [r / 2 * s, r / 2 * s, 0, 0],
            [r / (2 * Dw), -r / (2 * Dw), 0, 0],
            [0, 0, 1, 0],
            [0, 0, 0, 1],
        ]
    )


def is_zero(expr):
    e = sp.expand(sp.expand_trig(expr))
    if e == 0:
        return True
    return sp.simplify(e) == 0


def derive(model):
    """Symbolic M, C, G, S, Sdot, D, F, N for the model, with the symbolic checks."""
    t0 = time.time()
    T, V = energies(model)
    n = 5
    M = sp.Matrix(n, n, lambda i, j: sp.expand(sp.diff(T, qd[i], qd[j])))
    # T must be a quadratic form in qd: T = 1/2 qd^T M qd
    assert is_zero(T - (qd.T * M * qd)[0] / 2), "T is not 1/2 qd^T M qd"
    dM = [M.diff(q[k]) for k in range(n)]
    C = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            C[i, j] = sp.expand(
                sum(sp.Rational(1, 2) * (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * qd[k] for k in range(n))
            )
    G = sp.Matrix([sp.expand(sp.diff(V, q[i])) for i in range(n)])

    # Check 1: Euler-Lagrange equations  d/dt dL/dqd - dL/dq = M qdd + C qd + G
    L = T - V
    dL_dqd = sp.Matrix([sp.diff(L, qd[i]) for i in range(n)])
    ddt = dL_dqd.jacobian(q) * qd + dL_dqd.jacobian(qd) * qdd
    el = ddt - sp.Matrix([sp.diff(L, q[i]) for i in range(n)])
    res = el - (M * qdd + C * qd + G)
    assert all(is_zero(res[i]) for i in range(n)), f"{model}: Euler-Lagrange mismatch"

    # Check 2: Mdot - 2C skew-symmetric
    Mdot = sum((dM[k] * qd[k] for k in range(n)), sp.zeros(n, n))
    K = Mdot - 2 * C
    assert all(is_zero(K[i, j] + K[j, i]) for i in range(n) for j in range(i, n)), f"{model}: Mdot-2C not skew"

    # Reduced quantities along qd = S v
    S = S_matrix()
    A = sp.Matrix([[sp.sin(th), -sp.cos(th), 0, 0, 0]])
    assert all(is_zero(e) for e in (S.T * A.T)), "S^T A^T != 0"
    qd_of_v = S * v
    sub_v = {qd[i]: qd_of_v[i] for i in range(n)}
    Sdot = S.diff(th) * qd_of_v[2]
    # Sdot equals dS/dq . qdot in general (only theta appears in S)
    Sdot_general = sum((S.diff(q[k]) * qd_of_v[k] for k in range(n)), sp.zeros(n, 4))
    assert all(is_zero(e) for e in (Sdot - Sdot_general)), "Sdot"
    Cv = C.subs(sub_v)
    Dm = (S.T * M * S).applyfunc(sp.expand)
    F = (S.T * (M * Sdot + Cv * S)).applyfunc(sp.expand)
    N = (S.T * G).applyfunc(sp.expand)

    # Check 3: Ddot - 2F skew-symmetric (Ddot along qd = S v)
    Ddot = sum((Dm.diff(q[k]) * qd_of_v[k] for k in range(n)), sp.zeros(4, 4))
    KD = Ddot - 2 * F
    assert all(is_zero(KD[i, j] + KD[j, i]) for i in range(4) for j in range(i, 4)), f"{model}: Ddot-2F not skew"
    print(f"{model}: derived and checked symbolically in {time.time() - t0:.1f} s")
    return {"M": M, "C": C, "G": G, "S": S, "Sdot": Sdot, "D": Dm, "F": F, "N": N}


# ---------------------------------------------------------------------------------------------
# High-precision numerical evaluation
# ---------------------------------------------------------------------------------------------
ARGS = [P[name] for name in common.PARAM_NAMES] + list(q) + list(qd) + list(v)


def make_evaluator(sym):
    funcs = {key: sp.lambdify(ARGS, expr, modules="mpmath") for key, expr in sym.items()}

    def evaluate(params, qv, qdv, vv):
        with mpmath.workdps(DPS):
            args = [mpmath.mpf(params[name]) for name in common.PARAM_NAMES]
            args += [mpmath.mpf(a) for a in qv] + [mpmath.mpf(a) for a in qdv] + [mpmath.mpf(a) for a in vv]
            return {key: mpmath.matrix(f(*args)) for key, f in funcs.items()}

    return evaluate


def to_float(mat):
    """mpmath matrix -> nested list of floats (column vectors -> flat list)."""
    rows = [[float(mat[i, j]) for j in range(mat.cols)] for i in range(mat.rows)]
    return [row[0] for row in rows] if mat.cols == 1 else rows


def sample_cases(model):
    """The fixed states of <model>_sympy.json: list of (params, q, v, tau)."""
    rng = np.random.default_rng(SEEDS[model])
    out = []
    for k in range(common.N_CASES):
        p = common.params_for_case(k, rng)
        qv = common.random_q(rng)
        vv = [float(a) for a in rng.uniform(-3.0, 3.0, 4)]
        tv = [float(a) for a in rng.uniform(-5.0, 5.0, 4)]
        out.append((p, qv, vv, tv))
    return out


def qdot_from_v(evaluate, p, qv, vv):
    """qdot = S(q) v at full working precision (a list of mpf; the JSON holds its rounding)."""
    vals = evaluate(p, qv, [0.0] * 5, vv)
    with mpmath.workdps(DPS):
        prod = vals["S"] * mpmath.matrix(vv)
        return [prod[i] for i in range(5)]


def compute_case(evaluate, p, qv, vv, tv):
    # Every quantity is a function of (params, q, v): C and C qdot are evaluated at the exact
    # qdot = S v, not at its rounding to double (they differ by ~1e-16 relative).
    qdv = qdot_from_v(evaluate, p, qv, vv)
    vals = evaluate(p, qv, qdv, vv)
    with mpmath.workdps(DPS):
        Mm, Cm, Gm = vals["M"], vals["C"], vals["G"]
        Dm, Fm, Nm = vals["D"], vals["F"], vals["N"]
        qdm = mpmath.matrix(qdv)
        vm = mpmath.matrix(vv)
        tm = mpmath.matrix(tv)
        cqd = Cm * qdm
        rhs = tm - Fm * vm - Nm
        vdot = mpmath.lu_solve(Dm, rhs)
        resid = Dm * vdot - rhs
        assert max(abs(resid[i]) for i in range(4)) < mpmath.mpf(10) ** (-(DPS - 10))
        # D positive definite (Cholesky succeeds) and symmetric
        mpmath.cholesky(Dm)
        assert max(abs(Dm[i, j] - Dm[j, i]) for i in range(4) for j in range(4)) < mpmath.mpf(10) ** (-(DPS - 10))
        # the reduced equation is the projection of the full one: S^T (M qdd + C qd + G) = tau
        Sm, Sdm = vals["S"], vals["Sdot"]
        qdd = Sm * vdot + Sdm * vm
        full = Sm.T * (Mm * qdd + cqd + Gm)
        assert max(abs(full[i] - tm[i]) for i in range(4)) < mpmath.mpf(10) ** (-(DPS - 15))
        return {
            "params": p,
            "q": qv,
            "qdot": [float(a) for a in qdv],
            "v": vv,
            "tau": tv,
            "M": to_float(Mm),
            "C": to_float(Cm),
            "Cqdot": to_float(cqd),
            "G": to_float(Gm),
            "S": to_float(Sm),
            "Sdot": to_float(Sdm),
            "D": to_float(Dm),
            "F": to_float(Fm),
            "N": to_float(Nm),
            "vdot": to_float(vdot),
        }


def compare_with_pinocchio(evaluate, rigid_cases):
    """Max |sympy - pinocchio| over M, C qdot, G; None if pinocchio is not installed."""
    try:
        import pinocchio_rigid as pr
    except ImportError as err:
        print(f"pinocchio not available ({err}); skipping the cross-check")
        return None
    states = [(c["params"], c["q"], c["qdot"]) for c in rigid_cases] + pr.sample_cases()
    worst = {"M": 0.0, "Cqdot": 0.0, "G": 0.0}
    worst_rel = 0.0
    for p, qv, qdv in states:
        vals = evaluate(p, qv, qdv, [0.0] * 4)
        with mpmath.workdps(DPS):
            ours = {
                "M": np.array(to_float(vals["M"])),
                "Cqdot": np.array(to_float(vals["C"] * mpmath.matrix(qdv))),
                "G": np.array(to_float(vals["G"])),
            }
        m, cqd, gv = pr.dynamics_terms(p, qv, qdv)
        theirs = {"M": m, "Cqdot": cqd, "G": gv}
        for key in worst:
            diff = float(np.max(np.abs(ours[key] - theirs[key])))
            worst[key] = max(worst[key], diff)
            scale = max(1.0, float(np.max(np.abs(ours[key]))))
            worst_rel = max(worst_rel, diff / scale)
    overall = max(worst.values())
    print(
        f"sympy vs pinocchio {pr.pin.__version__} over {len(states)} states: "
        + ", ".join(f"max|d{key}| = {val:.3e}" for key, val in worst.items())
        + f"; max diff / max(1, |value|) = {worst_rel:.3e}"
    )
    assert overall < PIN_TOL, f"sympy and pinocchio disagree: {overall}"
    return overall


def generator_string(model):
    return (
        f"references/sympy_models.py (sympy {sp.__version__}, mpmath {mpmath.__version__} at {DPS} digits, "
        f"numpy {np.__version__}; Lagrange/Christoffel from the '{model}' energies; seed {SEEDS[model]})"
    )


def main():
    results = {}
    for model in ["paper", "rigid"]:
        sym = derive(model)
        evaluate = make_evaluator(sym)
        cases = [compute_case(evaluate, *c) for c in sample_cases(model)]
        path = os.path.join(common.DATA_DIR, f"{model}_sympy.json")
        common.write_json(path, generator_string(model), model, cases)
        print(f"wrote {os.path.relpath(path, common.REPO_ROOT)} ({len(cases)} cases)")
        results[model] = (evaluate, cases)
    compare_with_pinocchio(*results["rigid"])


if __name__ == "__main__":
    main()
