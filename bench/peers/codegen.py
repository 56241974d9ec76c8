#!/usr/bin/env python3
"""Generates generated_paper.py: the reduced dynamics D, F, N and the regressor Y of model
`paper`, derived with sympy and printed as straight-line Python with common-subexpression
elimination (sympy.cse), ready for numba.

Derivation (docs/model.md §2 and §4; the same energies as references/sympy_models.py):
  T = ½(m_p+m_1)(ẋ²+ẏ²) + ½I_pθ̇² + ½I_1θ̇1² + ½m_2(ẋ2²+ẏ2²) + ½I_2(θ̇1²+θ̇2²),
      x2 = x − l2 sinθ2 cos(θ+θ1), y2 = y − l2 sinθ2 sin(θ+θ1)          (paper eqs. 4, 10)
  V = ½ l1 m_1 g sinθ1 + m_2 g (l1 + ½ l2 sinθ2)                         (paper eq. 11)
  M = ∂²T/∂q̇², C_ij = Σ_k ½(∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k, G = ∂V/∂q,
  D = SᵀMS, F = Sᵀ(MṠ + CS) at q̇ = S v, N = SᵀG,
  Y = ∂(D v̇_r + F v_r + N)/∂α  (the model is linear in α = [m_p, m_1, m_2, I_p, I_1, I_2]).

D, F, N do not depend on the heading θ (the arm's pose relative to the base is what
matters); the script checks this symbolically (∂/∂θ simplifies to 0) and then sets θ = 0,
so the generated code has no sin θ, cos θ. It also checks Ḋ − 2F skew-symmetric.

The generated code evaluates sin θ1, cos θ1, sin θ2, cos θ2 once and is polynomial in them.

Run: python codegen.py  (writes generated_paper.py beside this file; deterministic).
     python codegen.py --scalar  (writes generated_paper_scalar.py instead, for numba_fast_peer.py:
     the same expressions and the same CSE, but sin θ1, cos θ1, sin θ2, cos θ2 are arguments, so
     that the caller computes them once per RK4 stage for controller and plant, and the results
     are returned as one tuple of scalars instead of being written into arrays).
"""

import os
import sys
import time

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "generated_paper.py")
OUT_SCALAR = os.path.join(HERE, "generated_paper_scalar.py")

th, th1, th2 = sp.symbols("theta theta1 theta2", real=True)
x, y = sp.symbols("x y", real=True)
q = sp.Matrix([x, y, th, th1, th2])
qd = sp.Matrix(sp.symbols("xd yd thd th1d th2d", real=True))
w = sp.Matrix(sp.symbols("wr wl w1 w2", real=True))
vr = sp.Matrix(sp.symbols("vr0 vr1 vr2 vr3", real=True))
vrd = sp.Matrix(sp.symbols("vrd0 vrd1 vrd2 vrd3", real=True))
alpha = sp.Matrix(sp.symbols("m_p m_1 m_2 I_p I_1 I_2", real=True))
m_p, m_1, m_2, I_p, I_1, I_2 = alpha
r, Dw, l1, l2, g = sp.symbols("r Dw l1 l2 g", positive=True)
half = sp.Rational(1, 2)


def energies():
    psi = th + th1
    p2 = sp.Matrix([x - l2 * sp.sin(th2) * sp.cos(psi), y - l2 * sp.sin(th2) * sp.sin(psi)])
    v2 = p2.jacobian(q) * qd
    xd_, yd_, thd_, th1d_, th2d_ = qd
    T = (half * (m_p + m_1) * (xd_**2 + yd_**2) + half * I_p * thd_**2 + half * I_1 * th1d_**2
         + half * m_2 * v2.dot(v2) + half * I_2 * (th1d_**2 + th2d_**2))
    V = half * l1 * m_1 * g * sp.sin(th1) + m_2 * g * (l1 + half * l2 * sp.sin(th2))
    return T, V


def simp(e):
    return sp.simplify(sp.expand(sp.expand_trig(e)))


def derive():
    T, V = energies()
    n = 5
    M = sp.Matrix(n, n, lambda i, j: sp.expand(sp.diff(T, qd[i], qd[j])))
    dM = [M.diff(q[k]) for k in range(n)]
    qdot_of_v = None
    C = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            C[i, j] = sum(half * (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * qd[k] for k in range(n))
    G = sp.Matrix([sp.diff(V, qk) for qk in q])
    c, s = sp.cos(th), sp.sin(th)
    S = sp.Matrix([[r / 2 * c, r / 2 * c, 0, 0], [r / 2 * s, r / 2 * s, 0, 0],
                   [r / (2 * Dw), -r / (2 * Dw), 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    qdot_of_v = S * w
    thdot = qdot_of_v[2]
    Sd = S.diff(th) * thdot
    Cv = C.subs(dict(zip(qd, qdot_of_v)))
    D = (S.T * M * S).applyfunc(simp)
    F = (S.T * (M * Sd + Cv * S)).applyfunc(simp)
    N = (S.T * G).applyfunc(simp)
    for name, mat in (("D", D), ("F", F), ("N", N)):
        for e in mat:
            assert simp(sp.diff(e, th)) == 0, f"{name} depends on theta"
    D, F, N = (mat.subs(th, 0).applyfunc(sp.simplify) for mat in (D, F, N))
    # Ḋ − 2F skew-symmetric, Ḋ along v (θ1̇ = w1, θ2̇ = w2)
    Ddot = D.diff(th1) * w[2] + D.diff(th2) * w[3]
    K = Ddot - 2 * F
    for i in range(4):
        for j in range(4):
            assert simp(K[i, j] + K[j, i]) == 0, "Ddot - 2F is not skew-symmetric"
    Y = (D * vrd + F * vr + N).jacobian(alpha).applyfunc(sp.expand)
    # linearity in α: Y α reproduces the dynamics
    assert (Y * alpha - (D * vrd + F * vr + N)).applyfunc(sp.expand) == sp.zeros(4, 1)
    return D, F, N, Y


s1, c1, s2, c2 = sp.symbols("s1 c1 s2 c2", real=True)
TRIG = {sp.sin(th1): s1, sp.cos(th1): c1, sp.sin(th2): s2, sp.cos(th2): c2}
TRIG_LINES = ["    s1 = math.sin(theta1)", "    c1 = math.cos(theta1)",
              "    s2 = math.sin(theta2)", "    c2 = math.cos(theta2)"]


def polynomial_in_trig(e):
    """sin/cos of sums and multiples expanded, then sin θ1, cos θ1, sin θ2, cos θ2 as symbols."""
    e = sp.expand(sp.expand_trig(e)).subs(TRIG)
    assert not e.has(sp.sin, sp.cos), e
    return e


def emit(fname, args, outputs, doc, scalar=False):
    """outputs: list of (target string, expression). With scalar, sin θ1, cos θ1, sin θ2,
    cos θ2 are the first arguments instead of computed from theta1, theta2, and the targets
    are returned as a tuple of scalars in the order given."""
    exprs = [polynomial_in_trig(e) for _, e in outputs]
    repl, red = sp.cse(exprs, symbols=sp.numbered_symbols("x"), optimizations="basic")
    pr = PythonCodePrinter({"fully_qualified_modules": True, "standard": "python3"})
    params = ["s1", "c1", "s2", "c2"] + args if scalar else args
    lines = [f"def {fname}({', '.join(params)}):", f'    """{doc}"""'] + ([] if scalar else TRIG_LINES)
    for sym, e in repl:
        lines.append(f"    {pr.doprint(sym)} = {pr.doprint(e)}")
    for (target, _), e in zip(outputs, red):
        lines.append(f"    {target} = {pr.doprint(e)}")
    if scalar:
        lines.append(f"    return ({', '.join(target for target, _ in outputs)})")
    return "\n".join(lines) + "\n", len(repl)


def reduced_outputs(D, F, N, entry):
    """(target, expression) of D's upper triangle, F row by row and N; entry(matrix, *indices)
    names a target."""
    outs = [(entry("D", i, j), D[i, j]) for i in range(4) for j in range(i, 4)]
    outs += [(entry("F", i, j), F[i, j]) for i in range(4) for j in range(4)]
    return outs + [(entry("N", i), N[i]) for i in range(4)]


def element(m, *ix):
    return f"{m}[{', '.join(map(str, ix))}]"


def scalar_name(m, *ix):
    return m + "".join(map(str, ix))


def main_scalar():
    t0 = time.time()
    D, F, N, Y = derive()
    geom = ["r", "Dw", "l1", "l2", "g"]
    vel = ["wr", "wl", "w1", "w2"]
    outs = reduced_outputs(D, F, N, scalar_name)
    src_red, n1 = emit(
        "reduced_s", vel + [str(a) for a in alpha] + geom, outs,
        "(D00, D01, D02, D03, D11, D12, D13, D22, D23, D33, F00, F01, ..., F33, N0, ..., N3): the upper "
        "triangle of D, F row by row, N.", scalar=True)
    outsY = [(scalar_name("Y", i, k), Y[i, k]) for i in range(4) for k in range(6)]
    src_y, n2 = emit(
        "regressor_s", vel + [str(s) for s in vr] + [str(s) for s in vrd] + geom, outsY,
        "(Y00, ..., Y05, Y10, ..., Y35): Y[:, :6] row by row (Y α = D v̇_r + F v_r + N); Y[:, 6] (I_2a) is 0.",
        scalar=True)
    header = (
        '"""Generated by codegen.py --scalar from a sympy derivation of model `paper`: do not edit.\n\n'
        "Same expressions and CSE as generated_paper.py, with s1, c1, s2, c2 = sin θ1, cos θ1, sin θ2,\n"
        "cos θ2 as arguments and the results returned as tuples of scalars (for numba_fast_peer.py).\n"
        "reduced_s(): D, F, N of D v̇ + F v + N = τ; regressor_s(): Y with Y α = D v̇_r + F v_r + N,\n"
        "α = [m_p, m_1, m_2, I_p, I_1, I_2].\n"
        '"""\n\n\n'
    )
    with open(OUT_SCALAR, "w") as f:
        f.write(header + src_red + "\n\n" + src_y)
    print(f"wrote {OUT_SCALAR}: reduced_s() {n1} subexpressions, regressor_s() {n2}; {time.time() - t0:.1f} s")


def main():
    t0 = time.time()
    D, F, N, Y = derive()
    geom = ["r", "Dw", "l1", "l2", "g"]
    state = ["theta1", "theta2", "wr", "wl", "w1", "w2"]
    outs = reduced_outputs(D, F, N, element)
    src_red, n1 = emit("reduced", state + [str(a) for a in alpha] + geom + ["D", "F", "N"], outs,
                       "Fills D (upper triangle and mirrored), F and N of model `paper` at (θ1, θ2, v) and α.")
    src_red = src_red.rstrip("\n") + "\n" + "".join(
        f"    D[{j}, {i}] = D[{i}, {j}]\n" for i in range(4) for j in range(i + 1, 4))
    outsY = [(element("Y", i, k), Y[i, k]) for i in range(4) for k in range(6)]
    src_y, n2 = emit("regressor", state + [str(s) for s in vr] + [str(s) for s in vrd] + geom + ["Y"], outsY,
                     "Fills Y[:, :6] (Y α = D v̇_r + F v_r + N) of model `paper`; Y[:, 6] (I_2a) is untouched.")
    header = (
        '"""Generated by codegen.py from a sympy derivation of model `paper`: do not edit.\n\n'
        "reduced(): D, F, N of D v̇ + F v + N = τ; regressor(): Y with Y α = D v̇_r + F v_r + N,\n"
        "α = [m_p, m_1, m_2, I_p, I_1, I_2]. Both are independent of x, y and the heading θ.\n"
        '"""\n\nimport math  # noqa: F401\n\n\n'
    )
    with open(OUT, "w") as f:
        f.write(header + src_red + "\n\n" + src_y)
    print(f"wrote {OUT}: reduced() {n1} subexpressions, regressor() {n2}; {time.time() - t0:.1f} s")


if __name__ == "__main__":
    if sys.argv[1:] == ["--scalar"]:
        main_scalar()
    elif sys.argv[1:]:
        sys.exit("usage: python codegen.py [--scalar]")
    else:
        main()
