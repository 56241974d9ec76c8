#!/usr/bin/env python3
"""Generates crates/passim/src/model/generated.rs: closed-form reduced dynamics of both models.

Derivation (sympy), per entry k of alpha = [m_p, m_1, m_2, I_p, I_1, I_2, I_2a]:
  T_k, V_k          kinetic / potential energy coefficients of alpha_k (spec model.md)
  M_k = d2 T_k / dqdot2,  C_k Christoffel form,  G_k = dV_k/dq
  D_k = S^T M_k S,  F_k = S^T (M_k Sdot + C_k S),  N_k = S^T G_k          (paper eq. 16)
then theta = 0 is substituted: the reduced dynamics do not depend on the base pose
(x, y, theta) -- the robot's symmetry, checked by crates/passim/tests/symmetry.rs -- so
they are functions of (theta1, theta2, v) only.

Emitted Rust functions (geometry and alpha stay run-time inputs, nothing is baked in):
  mass_and_bias_<model>(trig, geom, alpha, v) -> (D, F(v) v + N)     plant
  inverse_dynamics_<model>(trig, geom, alpha, v, w, a) -> D a + F(v) w + N   PBC, CT
  regressor_<model>(trig, geom, v, w, a) -> Y with Y alpha = D a + F(v) w + N   APBC
  reduced_<model>(trig, geom, alpha, v) -> (D, F, N)
and the lane variants of the first three in crates/passim/src/sim/lanes/generated_lanes.rs (in a
macro that emits them once per instruction set, for that set's lane count L),
with sympy's common-subexpression elimination. Run from the repository root:
  python references/codegen_reduced.py && cargo fmt
"""
import subprocess

import sympy as sp
from sympy.printing.str import StrPrinter

x, y, th, t1, t2 = sp.symbols("x y theta theta1 theta2", real=True)
xd, yd, thd, t1d, t2d = sp.symbols("xd yd thd t1d t2d", real=True)
q = sp.Matrix([x, y, th, t1, t2])
qd = sp.Matrix([xd, yd, thd, t1d, t2d])
r, Dh, l1, l2, g = sp.symbols("r dh l1 l2 g", positive=True)
alpha = sp.symbols("a0:7", real=True)
v = sp.Matrix(sp.symbols("v0:4", real=True))
w = sp.Matrix(sp.symbols("w0:4", real=True))
acc = sp.Matrix(sp.symbols("acc0:4", real=True))
s1, c1, s2, c2 = sp.symbols("s1 c1 s2 c2", real=True)


def energies(model):
    """Coefficients T_k, V_k of alpha_k in T and V."""
    psi = th + t1
    psid = thd + t1d
    if model == "paper":
        x2 = x - l2 * sp.sin(t2) * sp.cos(psi)
        y2 = y - l2 * sp.sin(t2) * sp.sin(psi)
        x2d = sum(sp.diff(x2, a) * b for a, b in zip(q, qd))
        y2d = sum(sp.diff(y2, a) * b for a, b in zip(q, qd))
        T = [
            (xd**2 + yd**2) / 2,
            (xd**2 + yd**2) / 2,
            (x2d**2 + y2d**2) / 2,
            thd**2 / 2,
            t1d**2 / 2,
            (t1d**2 + t2d**2) / 2,
            sp.Integer(0),
        ]
        V = [0, l1 / 2 * g * sp.sin(t1), g * (l1 + l2 / 2 * sp.sin(t2)), 0, 0, 0, 0]
    else:
        a = l2 / 2
        p2 = sp.Matrix([x + a * sp.cos(t2) * sp.cos(psi), y + a * sp.cos(t2) * sp.sin(psi), l1 + a * sp.sin(t2)])
        p2d = p2.jacobian(q) * qd
        T = [
            (xd**2 + yd**2) / 2,
            (xd**2 + yd**2) / 2,
            (p2d.T * p2d)[0] / 2,
            thd**2 / 2,
            psid**2 / 2,
            (t2d**2 + (psid * sp.cos(t2)) ** 2) / 2,
            (psid * sp.sin(t2)) ** 2 / 2,
        ]
        V = [0, g * l1 / 2, g * (l1 + a * sp.sin(t2)), 0, 0, 0, 0]
    return [sp.sympify(t) for t in T], [sp.sympify(t) for t in V]


def reduced_parts(model):
    T, V = energies(model)
    S = sp.Matrix(
        [
            [r / 2 * sp.cos(th), r / 2 * sp.cos(th), 0, 0],
            [r / 2 * sp.sin(th), r / 2 * sp.sin(th), 0, 0],
            [r / (2 * Dh), -r / (2 * Dh), 0, 0],
            [0, 0, 1, 0],
            [0, 0, 0, 1],
        ]
    )
    qdot_v = S * v
    Sdot = S.diff(th) * qdot_v[2]
    parts = []
    for k in range(7):
        M = sp.hessian(T[k], qd)
        Gk = sp.Matrix([sp.diff(V[k], a) for a in q])
        C = sp.zeros(5, 5)
        for i in range(5):
            for j in range(5):
                C[i, j] = sum(
                    sp.Rational(1, 2) * (sp.diff(M[i, j], q[m]) + sp.diff(M[i, m], q[j]) - sp.diff(M[j, m], q[i])) * qd[m]
                    for m in range(5)
                )
        C = C.subs(dict(zip(qd, qdot_v)))
        D = S.T * M * S
        F = S.T * (M * Sdot + C * S)
        N = S.T * Gk
        rep = {th: 0}
        D, F, N = (e.subs(rep).applyfunc(lambda z: sp.expand(sp.expand_trig(sp.trigsimp(sp.expand(z))))) for e in (D, F, N))
        trig = {sp.sin(t1): s1, sp.cos(t1): c1, sp.sin(t2): s2, sp.cos(t2): c2}
        D, F, N = (e.subs(trig) for e in (D, F, N))
        parts.append((D, F, N))
    return parts


class RustPrinter(StrPrinter):
    """sympy's plain printer (correct precedence) with f64 literals and Rust powers."""

    def _print_Integer(self, e):
        return f"{int(e)}.0"

    def _print_Rational(self, e):
        return f"({e.p}.0 / {e.q}.0)"

    def _print_Pow(self, e):
        base = self.parenthesize(e.base, 1000)
        n = e.exp
        if n.is_Integer and n == -1:
            return f"{base}.recip()"
        if n.is_Integer and n > 0:
            return f"{base}.powi({int(n)})"
        if n.is_Integer and n < 0:
            return f"{base}.powi({int(n)})"
        if n == sp.Rational(1, 2):
            return f"{base}.sqrt()"
        raise ValueError(f"unsupported power {e}")


def rust(e):
    """Rust source of `e`."""
    return RustPrinter().doprint(e)


# The lane-generic variant of each function (`generated_lanes.rs`): the same text over
# `Lanes<L>` (one independent evaluation per lane, element-wise IEEE operations), so that
# every lane computes exactly the bits of the scalar function.
LANE_TYPES = [
    ("trig: &ArmTrig", "trig: &LaneTrig<L>"),
    ("geom: &Geometry", "geom: &LaneGeometry<L>"),
    ("alpha: &Alpha", "alpha: &[Lanes<L>; N_ALPHA]"),
    ("v: &Vector4", "v: &[Lanes<L>; 4]"),
    ("w: &Vector4", "w: &[Lanes<L>; 4]"),
    ("acc: &Vector4", "acc: &[Lanes<L>; 4]"),
]


def lane_args(args):
    for a, b in LANE_TYPES:
        args = args.replace(a, b)
    return args


def emit(name, doc, args, ret_ty, outputs, ret_expr, lanes=False):
    """A Rust function computing `outputs` (list of (var, expr)) with CSE; with `lanes`,
    its lane-generic variant (`args` and `ret_ty` already in lane types)."""
    names = [n for n, _ in outputs]
    exprs = [e for _, e in outputs]
    repl, red = sp.cse(exprs, symbols=sp.numbered_symbols("x"), optimizations="basic")
    # A lane function carries the instruction set's attributes (`$(#[$isa])*`, see
    # `lane_header`) and is its own function, so that each is compiled for its target
    # without growing its caller.
    lines = [f"/// {doc}"] + (["$(#[$isa])*", "#[inline(never)]"] if lanes else ["#[inline]"])
    lines.append("#[allow(clippy::all, unused_variables, unused_parens)]")
    if lanes:
        lines.append(f"pub(crate) fn {name}({lane_args(args)}) -> {ret_ty} {{")
        lines.append("    let LaneTrig { s1, c1, s2, c2 } = *trig;")
        lines.append("    let LaneGeometry { r, d: dh, l1, l2, g, inv_d, inv_d2 } = *geom;")
    else:
        lines.append(f"pub(crate) fn {name}({args}) -> {ret_ty} {{")
        lines.append("    let ArmTrig { s1, c1, s2, c2 } = *trig;")
        lines.append("    let Geometry { r, d: dh, l1, l2, g } = *geom;")
        lines.append("    let GeometryInverses { inv_d, inv_d2, .. } = *inv;")
    free = set().union(*[sp.sympify(e).free_symbols for e in exprs])
    for vecname, syms in (("alpha", alpha), ("v", v), ("w", w), ("acc", acc)):
        used = [str(z) for z in syms if z in free]
        if vecname in args and used:
            idx = {str(z): i for i, z in enumerate(syms)}
            lines.append(f"    let ({', '.join(used)},) = ({', '.join(f'{vecname}[{idx[u]}]' for u in used)},);")
    for s, e in repl:
        lines.append(f"    let {s} = {rust(e)};")
    for n, e in zip(names, red):
        lines.append(f"    let {n} = {rust(e)};")
    lines.append(f"    {ret_expr}")
    lines.append("}")
    # The geometry's divisions are made once (per robot, `GeometryInverses::new`; per
    # batch, `LaneGeometry::new`: the same operations, so the same bits), not at every call.
    lines = [ln.replace("(dh).recip()", "inv_d").replace("(dh).powi(-2)", "inv_d2") for ln in lines]
    return "\n".join(lines)


def unpack_prelude():
    return ""


def lane(names):
    """Lane values of the outputs `names` (constant outputs are splatted)."""
    return ", ".join(f"Lanes::from({n})" for n in names)


def lane_code(model):
    """The lane-generic plant and control-law functions of `model`."""
    parts = reduced_parts(model)
    Dt = sum((alpha[k] * parts[k][0] for k in range(7)), sp.zeros(4, 4))
    Ft = sum((alpha[k] * parts[k][1] for k in range(7)), sp.zeros(4, 4))
    Nt = sum((alpha[k] * parts[k][2] for k in range(7)), sp.zeros(4, 1))
    vec = lambda V, p: [(f"{p}{i}", V[i]) for i in range(4)]
    ctx = "trig: &ArmTrig, geom: &Geometry"
    lt = "Lanes<L>"
    out = []
    h = Ft * v + Nt
    dd = [(f"d{i}{j}", Dt[i, j]) for i in range(4) for j in range(i, 4)]
    rows = [[f"d{min(i, j)}{max(i, j)}" for j in range(4)] for i in range(4)]
    out.append(
        emit(
            f"mass_and_bias_{model}",
            f"Lane-wise `mass_and_bias_{model}` of `generated.rs`.",
            f"{ctx}, alpha: &Alpha, v: &Vector4",
            f"([[{lt}; 4]; 4], [{lt}; 4])",
            dd + vec(h, "h"),
            "(["
            + ", ".join("[" + lane(r) + "]" for r in rows)
            + "], ["
            + lane([f"h{i}" for i in range(4)])
            + "])",
            lanes=True,
        )
    )
    tau = Dt * acc + Ft * w + Nt
    out.append(
        emit(
            f"inverse_dynamics_{model}",
            f"Lane-wise `inverse_dynamics_{model}` of `generated.rs`.",
            f"{ctx}, alpha: &Alpha, v: &Vector4, w: &Vector4, acc: &Vector4",
            f"[{lt}; 4]",
            vec(tau, "t"),
            "[" + lane([f"t{i}" for i in range(4)]) + "]",
            lanes=True,
        )
    )
    ys = []
    for k in range(7):
        col = parts[k][0] * acc + parts[k][1] * w + parts[k][2]
        for i in range(4):
            ys.append((f"y{i}{k}", col[i]))
    out.append(
        emit(
            f"regressor_{model}",
            f"Lane-wise `regressor_{model}` of `generated.rs` (row `i` is `Y[i][·]`).",
            f"{ctx}, v: &Vector4, w: &Vector4, acc: &Vector4",
            f"[[{lt}; N_ALPHA]; 4]",
            ys,
            "[" + ", ".join("[" + lane([f"y{i}{k}" for k in range(7)]) + "]" for i in range(4)) + "]",
            lanes=True,
        )
    )
    return out


def model_code(model):
    parts = reduced_parts(model)
    Dt = sum((alpha[k] * parts[k][0] for k in range(7)), sp.zeros(4, 4))
    Ft = sum((alpha[k] * parts[k][1] for k in range(7)), sp.zeros(4, 4))
    Nt = sum((alpha[k] * parts[k][2] for k in range(7)), sp.zeros(4, 1))
    out = []
    sym = lambda M, p: [(f"{p}{i}{j}", M[i, j]) for i in range(4) for j in range(4)]
    vec = lambda V, p: [(f"{p}{i}", V[i]) for i in range(4)]
    a_args = "alpha: &Alpha"
    ctx = "trig: &ArmTrig, geom: &Geometry, inv: &GeometryInverses"
    # Plant: D and h = F(v) v + N.
    h = Ft * v + Nt
    dd = [(f"d{i}{j}", Dt[i, j]) for i in range(4) for j in range(i, 4)]
    out.append(
        emit(
            f"mass_and_bias_{model}",
            f"`D` and `h = F(v) v + N` of model `{model}` (plant side).",
            f"{ctx}, {a_args}, v: &Vector4",
            "(Matrix4, Vector4)",
            dd + vec(h, "h"),
            "(Matrix4::new(d00, d01, d02, d03, d01, d11, d12, d13, d02, d12, d22, d23, d03, d13, d23, d33), Vector4::new(h0, h1, h2, h3))",
        )
    )
    tau = Dt * acc + Ft * w + Nt
    out.append(
        emit(
            f"inverse_dynamics_{model}",
            f"`D a + F(v) w + N` of model `{model}` (model-based control laws).",
            f"{ctx}, {a_args}, v: &Vector4, w: &Vector4, acc: &Vector4",
            "Vector4",
            vec(tau, "t"),
            "Vector4::new(t0, t1, t2, t3)",
        )
    )
    ys = []
    for k in range(7):
        col = parts[k][0] * acc + parts[k][1] * w + parts[k][2]
        for i in range(4):
            ys.append((f"y{i}{k}", col[i]))
    ret = "Regressor::from_row_slice(&[" + ", ".join(f"y{i}{k}" for i in range(4) for k in range(7)) + "])"
    out.append(
        emit(
            f"regressor_{model}",
            f"Regressor `Y` of model `{model}`: `Y α = D a + F(v) w + N`.",
            f"{ctx}, v: &Vector4, w: &Vector4, acc: &Vector4",
            "Regressor",
            ys,
            ret,
        )
    )
    full = sym(Dt, "d") + sym(Ft, "f") + vec(Nt, "n")
    ret = (
        "(Matrix4::from_row_slice(&["
        + ", ".join(f"d{i}{j}" for i in range(4) for j in range(4))
        + "]), Matrix4::from_row_slice(&["
        + ", ".join(f"f{i}{j}" for i in range(4) for j in range(4))
        + "]), Vector4::new(n0, n1, n2, n3))"
    )
    out.append(
        emit(
            f"reduced_{model}",
            f"`D`, `F(v)`, `N` of model `{model}`.",
            f"{ctx}, {a_args}, v: &Vector4",
            "(Matrix4, Matrix4, Vector4)",
            full,
            ret,
        )
    )
    return out


def main():
    header = '''//! Closed-form reduced dynamics of both models, GENERATED by
//! `references/codegen_reduced.py` (sympy, common-subexpression elimination) from the
//! energies of the model contract (`docs/model.md`). Do not edit by hand: change the script and rerun it.
//!
//! Inputs are the arm's trigonometry, the geometry (with its divisions `1/d` and `d⁻²`
//! made once, `GeometryInverses`) and `α`; the base pose does not enter (the reduced
//! dynamics are invariant under base motion). The row-based implementation in `model.rs`
//! is the readable reference these functions are tested against.

use crate::model::{ArmTrig, GeometryInverses, Matrix4, Regressor, Vector4};
use crate::{Alpha, Geometry};
'''
    body = []
    for m in ("paper", "rigid"):
        body += model_code(m)
    text = header + "\n" + "\n\n".join(body) + "\n"
    text = text.replace("alpha[", "alpha[")
    with open("crates/passim/src/model/generated.rs", "w") as f:
        f.write(text)
    lane_header = '''//! Lane-generic closed-form dynamics of both models, GENERATED by
//! `references/codegen_reduced.py` from the same expressions as `model/generated.rs`.
//! Do not edit by hand: change the script and rerun it.
//!
//! Each function is its scalar namesake over [`Lanes`]: the same operations in the same
//! order on every lane, so lane `i` of the result has exactly the bits of the scalar
//! function at lane `i` of the inputs (tested in `sim/lanes/tests.rs` and `tests/lanes.rs`).

/// Emits module `generated`: the functions below for the instruction set's `super::L`
/// lanes, each with the attributes given (its `target_feature`).
macro_rules! generated_lanes {
    ($(#[$isa:meta])*) => {
        /// The lane-wise closed-form dynamics.
        pub(crate) mod generated {
            use super::L;
            use crate::sim::lanes::lane::{LaneGeometry, LaneTrig, Lanes};
            use crate::N_ALPHA;

'''
    lane_footer = """        }
    };
}
pub(crate) use generated_lanes;
"""
    body = []
    for m in ("paper", "rigid"):
        body += lane_code(m)
    # rustfmt does not format inside a macro: format the functions on their own (with a
    # stand-in attribute, 12 columns narrower for the macro's indentation), then indent.
    code = "\n\n".join(body).replace("$(#[$isa])*", "#[isa]")
    code = subprocess.run(
        ["rustfmt", "--edition", "2021", "--emit", "stdout", "--config", "max_width=108"],
        input=code, capture_output=True, text=True, check=True,
    ).stdout.replace("#[isa]", "$(#[$isa])*")
    indented = "\n".join(" " * 12 + ln if ln else ln for ln in code.rstrip("\n").split("\n"))
    with open("crates/passim/src/sim/lanes/generated_lanes.rs", "w") as f:
        f.write(lane_header + indented + "\n" + lane_footer)


if __name__ == "__main__":
    main()
