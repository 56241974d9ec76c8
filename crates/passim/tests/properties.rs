//! Structural properties of both models at random states and random physical
//! parameters: the ones the spec requires (`D` symmetric positive definite, `Ḋ − 2F`
//! skew-symmetric, `Sᵀ Aᵀ = 0`, `Sᵀ B = I₄`, linearity in `α`) and the energy balance
//! they imply for the free reduced dynamics.

use std::f64::consts::PI;

use nalgebra::{Cholesky, SVector, SymmetricEigen};
use passim::model::{Alpha, Matrix4, Matrix5};
use passim::sim::integrate::rk4_step;
use passim::{MobileManipulator, ModelKind, Parameters, Vector4, Vector5};
use proptest::array::{uniform4, uniform5, uniform6};
use proptest::prelude::*;

const MODELS: [ModelKind; 2] = [ModelKind::Paper, ModelKind::Rigid];

/// Random parameters around the defaults: masses and inertias scaled by a factor in
/// [0.5, 2], `I_2a` in [0, 0.05], the lengths scaled by a factor in [0.7, 1.5], `g` in
/// [0, 15].
fn parameters() -> impl Strategy<Value = Parameters> {
    (uniform6(0.5f64..2.0), 0.0f64..0.05, uniform4(0.7f64..1.5), 0.0f64..15.0).prop_map(
        |(inertial, i_2a, lengths, g)| {
            let mut p = Parameters::default();
            for (name, factor) in ["m_p", "m_1", "m_2", "I_p", "I_1", "I_2"].into_iter().zip(inertial) {
                p.set(name, p.get(name).unwrap() * factor).unwrap();
            }
            p.set("I_2a", i_2a).unwrap();
            for (name, factor) in ["r", "D", "l1", "l2"].into_iter().zip(lengths) {
                p.set(name, p.get(name).unwrap() * factor).unwrap();
            }
            p.set("g", g).unwrap();
            p
        },
    )
}

/// A configuration: `x, y` in [−2, 2], the angles in [−π, π].
fn configuration() -> impl Strategy<Value = Vector5> {
    uniform5(-1.0f64..1.0).prop_map(|u| Vector5::new(2.0 * u[0], 2.0 * u[1], PI * u[2], PI * u[3], PI * u[4]))
}

/// A 4-vector with entries in [−a, a].
fn vector4(a: f64) -> impl Strategy<Value = Vector4> {
    uniform4(-a..a).prop_map(Vector4::from)
}

/// A 5-vector with entries in [−a, a].
fn vector5(a: f64) -> impl Strategy<Value = Vector5> {
    uniform5(-a..a).prop_map(Vector5::from)
}

/// A positive `α`: each entry in [0.05, 25].
fn alpha() -> impl Strategy<Value = Alpha> {
    proptest::array::uniform7(0.05f64..25.0).prop_map(Alpha::from)
}

fn robot(kind: ModelKind, p: &Parameters) -> MobileManipulator {
    MobileManipulator::new(kind, p.geometry())
}

/// Largest absolute entry of `m + mᵀ`: zero for a skew-symmetric matrix.
fn skew_defect4(m: &Matrix4) -> f64 {
    (m + m.transpose()).amax()
}

fn skew_defect5(m: &Matrix5) -> f64 {
    (m + m.transpose()).amax()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// `D = SᵀMS` is symmetric and positive definite: its Cholesky factorization
    /// exists and its smallest eigenvalue is positive.
    #[test]
    fn reduced_inertia_is_symmetric_positive_definite(
        p in parameters(), q in configuration(), v in vector4(3.0),
    ) {
        for kind in MODELS {
            let d = robot(kind, &p).reduced(&q, &v, &p.alpha()).d;
            let asym = (d - d.transpose()).amax();
            prop_assert!(asym <= 1e-14 * d.amax(), "{kind:?}: D not symmetric, |D − Dᵀ| = {asym:e}\n{d}");
            prop_assert!(Cholesky::new(d).is_some(), "{kind:?}: Cholesky of D failed\n{d}");
            let eig = SymmetricEigen::new(d).eigenvalues;
            prop_assert!(eig.min() > 0.0, "{kind:?}: D has eigenvalues {eig}");
        }
    }

    /// `M` is symmetric (and positive definite), `½ vᵀ D v` is the kinetic energy
    /// `½ q̇ᵀ M q̇` of `q̇ = S v`, and `kinetic` returns it.
    #[test]
    fn inertia_matrix_and_kinetic_energy(
        p in parameters(), q in configuration(), v in vector4(3.0),
    ) {
        for kind in MODELS {
            let robot = robot(kind, &p);
            let alpha = p.alpha();
            let m = robot.mass_matrix(&q, &alpha);
            let asym = (m - m.transpose()).amax();
            prop_assert!(asym <= 1e-14 * m.amax(), "{kind:?}: M not symmetric, |M − Mᵀ| = {asym:e}\n{m}");
            let eig = SymmetricEigen::new(m).eigenvalues;
            prop_assert!(eig.min() > 0.0, "{kind:?}: M has eigenvalues {eig}");
            let full = robot.full(&q, &(robot.s_matrix(&q) * v), &alpha);
            let err = (full.m - m).amax();
            prop_assert!(err <= 1e-14 * m.amax(), "{kind:?}: full().m differs from mass_matrix() by {err:e}");
            let d = robot.reduced(&q, &v, &alpha).d;
            let t_reduced = 0.5 * v.dot(&(d * v));
            let t = robot.kinetic(&q, &v, &alpha);
            prop_assert!(
                (t - t_reduced).abs() <= 1e-12 * t_reduced.abs().max(1.0),
                "{kind:?}: kinetic {t:e} but ½ vᵀ D v = {t_reduced:e}"
            );
        }
    }

    /// `Ḋ − 2F` is skew-symmetric, with `Ḋ` from central differences of `D(q)` along
    /// `q̇ = S v`; likewise `Ṁ − 2C` along an arbitrary `q̇`.
    #[test]
    fn passivity_skew_symmetry(
        p in parameters(), q in configuration(), v in vector4(3.0), qdot in vector5(2.0),
    ) {
        const H: f64 = 1e-6;
        for kind in MODELS {
            let robot = robot(kind, &p);
            let alpha = p.alpha();
            let qd = robot.s_matrix(&q) * v;
            let d_at = |q: &Vector5| robot.reduced(q, &v, &alpha).d;
            let d_dot = (d_at(&(q + qd * H)) - d_at(&(q - qd * H))) / (2.0 * H);
            let f = robot.reduced(&q, &v, &alpha).f;
            let defect = skew_defect4(&(d_dot - f * 2.0));
            let tol = 1e-6 * (1.0 + d_dot.amax() + f.amax());
            prop_assert!(
                defect <= tol,
                "{kind:?}: Ḋ − 2F not skew: {defect:e} > {tol:e}\nḊ = {d_dot}\nF = {f}"
            );

            let m_at = |q: &Vector5| robot.mass_matrix(q, &alpha);
            let m_dot = (m_at(&(q + qdot * H)) - m_at(&(q - qdot * H))) / (2.0 * H);
            let c = robot.full(&q, &qdot, &alpha).c;
            let defect = skew_defect5(&(m_dot - c * 2.0));
            let tol = 1e-6 * (1.0 + m_dot.amax() + c.amax());
            prop_assert!(defect <= tol, "{kind:?}: Ṁ − 2C not skew: {defect:e} > {tol:e}");
        }
    }

    /// `Sᵀ Aᵀ = 0`, `Sᵀ B = I₄`, and `Ṡ` is the derivative of `S` along `q̇ = S v`.
    #[test]
    fn kinematic_matrices(p in parameters(), q in configuration(), v in vector4(3.0)) {
        const H: f64 = 1e-6;
        for kind in MODELS {
            let robot = robot(kind, &p);
            let s = robot.s_matrix(&q);
            let sa = s.transpose() * robot.constraint(&q).transpose();
            prop_assert!(sa.amax() <= 1e-15, "{kind:?}: Sᵀ Aᵀ = {sa}");
            let sb = s.transpose() * robot.input_matrix(&q);
            let err = (sb - Matrix4::identity()).amax();
            prop_assert!(err <= 1e-14, "{kind:?}: Sᵀ B − I = {err:e}\n{sb}");
            let qd = s * v;
            let s_dot = (robot.s_matrix(&(q + qd * H)) - robot.s_matrix(&(q - qd * H))) / (2.0 * H);
            let err = (robot.s_dot(&q, &v) - s_dot).amax();
            let tol = 1e-7 * (1.0 + s_dot.amax());
            prop_assert!(err <= tol, "{kind:?}: Ṡ differs from the difference quotient by {err:e}");
        }
    }

    /// `G = ∂V/∂q` (central differences of `potential`).
    #[test]
    fn gravity_is_gradient_of_potential(p in parameters(), q in configuration()) {
        const H: f64 = 1e-6;
        for kind in MODELS {
            let robot = robot(kind, &p);
            let alpha = p.alpha();
            let g = robot.full(&q, &Vector5::zeros(), &alpha).g;
            for i in 0..5 {
                let e = Vector5::ith(i, H);
                let fd = (robot.potential(&(q + e), &alpha) - robot.potential(&(q - e), &alpha)) / (2.0 * H);
                let tol = 1e-6 * (1.0 + g.amax());
                prop_assert!((g[i] - fd).abs() <= tol, "{kind:?}: G[{i}] = {:e} but ∂V/∂q = {fd:e}", g[i]);
            }
        }
    }

    /// `Y α = D v̇_r + F v_r + N` for any positive `α`; the `paper` model's `I_2a`
    /// column is zero.
    #[test]
    fn regressor_is_linear_in_alpha(
        p in parameters(), alpha in alpha(), q in configuration(), v in vector4(3.0),
        vr in vector4(3.0), vr_dot in vector4(10.0),
    ) {
        for kind in MODELS {
            let robot = robot(kind, &p);
            let red = robot.reduced(&q, &v, &alpha);
            let (inertial, coriolis) = (red.d * vr_dot, red.f * vr);
            let want = inertial + coriolis + red.n;
            let y = robot.regressor(&q, &v, &vr, &vr_dot);
            let got = y * alpha;
            let scale = 1.0 + inertial.amax() + coriolis.amax() + red.n.amax();
            let err = (got - want).amax();
            prop_assert!(
                err <= 1e-9 * scale,
                "{kind:?}: |Y α − (D v̇r + F vr + N)| = {err:e}\n{got}\n{want}"
            );
            if kind == ModelKind::Paper {
                let col = y.column(6);
                prop_assert!(col.iter().all(|&x| x == 0.0), "paper: I_2a column not zero: {col}");
            }
        }
    }
}

/// Result of one integration of the free reduced dynamics.
#[derive(Debug)]
struct EnergyBalance {
    /// Change of the energy `½ vᵀ D v + V(q)`.
    change: f64,
    /// The work `∫ vᵀτ dt`.
    work: f64,
    /// `max(1, T(0), T(end), |ΔV|, |W|)`: the size of the terms in the balance.
    scale: f64,
}

impl EnergyBalance {
    /// `|ΔE − W| / scale`.
    fn defect(&self) -> f64 {
        (self.change - self.work).abs() / self.scale
    }
}

/// Integrates `q̇ = S v`, `v̇ = accel(q, v)` with a constant `τ` by RK4, step 2e-4 over
/// 0.1 s, with the work `∫ vᵀτ dt` as a tenth state.
fn energy_balance<A>(
    robot: &MobileManipulator,
    alpha: &Alpha,
    q0: &Vector5,
    v0: &Vector4,
    tau: &Vector4,
    accel: A,
) -> EnergyBalance
where
    A: Fn(&Vector5, &Vector4) -> Option<Vector4>,
{
    const H: f64 = 2e-4;
    const STEPS: usize = 500;
    let split = |x: &SVector<f64, 10>| -> (Vector5, Vector4) {
        (x.fixed_rows::<5>(0).into_owned(), x.fixed_rows::<4>(5).into_owned())
    };
    let mut f = |_t: f64, x: &SVector<f64, 10>| -> Option<SVector<f64, 10>> {
        let (q, v) = split(x);
        let v_dot = accel(&q, &v)?;
        let mut dx = SVector::<f64, 10>::zeros();
        dx.fixed_rows_mut::<5>(0).copy_from(&(robot.s_matrix(&q) * v));
        dx.fixed_rows_mut::<4>(5).copy_from(&v_dot);
        dx[9] = v.dot(tau);
        Some(dx)
    };
    let mut x = SVector::<f64, 10>::zeros();
    x.fixed_rows_mut::<5>(0).copy_from(q0);
    x.fixed_rows_mut::<4>(5).copy_from(v0);
    for k in 0..STEPS {
        x = rk4_step(&mut f, k as f64 * H, &x, H, false)
            .unwrap_or_else(|| panic!("{:?}: forward dynamics failed at step {k}", robot.kind));
        assert!(
            x.iter().all(|c| c.is_finite()),
            "{:?}: state not finite at step {k}",
            robot.kind
        );
    }
    let (q1, v1) = split(&x);
    let (t0, t1) = (robot.kinetic(q0, v0, alpha), robot.kinetic(&q1, &v1, alpha));
    let dv = robot.potential(&q1, alpha) - robot.potential(q0, alpha);
    let work = x[9];
    EnergyBalance {
        change: t1 - t0 + dv,
        work,
        scale: 1f64.max(t0).max(t1).max(dv.abs()).max(work.abs()),
    }
}

/// The library's forward dynamics.
fn free_balance(kind: ModelKind, p: &Parameters, q0: &Vector5, v0: &Vector4, tau: &Vector4) -> EnergyBalance {
    let robot = robot(kind, p);
    let alpha = p.alpha();
    energy_balance(&robot, &alpha, q0, v0, tau, |q, v| {
        robot.forward_dynamics(q, v, &alpha, tau).ok()
    })
}

/// Relative tolerance of the energy balance, on the balance's scale. The RK4 error with
/// these steps stayed below 2e-11 over 2800 random trajectories; an inconsistency of 1e-4
/// in the model gives a defect above 1e-7 (`energy_balance_detects_inconsistent_dynamics`).
const ENERGY_TOL: f64 = 1e-9;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// With a constant torque the energy changes by the work done: `ΔE = ∫ vᵀτ dt`.
    #[test]
    fn energy_changes_by_the_work_of_the_inputs(
        p in parameters(), q in configuration(), v in vector4(3.0), tau in vector4(5.0),
    ) {
        for kind in MODELS {
            let b = free_balance(kind, &p, &q, &v, &tau);
            prop_assert!(b.defect() <= ENERGY_TOL, "{kind:?}: ΔE ≠ work: {b:?}");
        }
    }

    /// With no torque the energy is conserved.
    #[test]
    fn free_motion_conserves_energy(p in parameters(), q in configuration(), v in vector4(3.0)) {
        for kind in MODELS {
            let b = free_balance(kind, &p, &q, &v, &Vector4::zeros());
            prop_assert!(b.work == 0.0, "{kind:?}: work without torque: {b:?}");
            prop_assert!(b.defect() <= ENERGY_TOL, "{kind:?}: energy not conserved: {b:?}");
        }
    }
}

/// The energy balance detects small inconsistencies: gravity 1e-4 stronger than `∇V`,
/// or damping of 1e-4 of `F`'s size added to `F`.
#[test]
fn energy_balance_detects_inconsistent_dynamics() {
    let p = Parameters::default();
    let q = Vector5::new(0.3, -0.2, 0.7, -1.1, 0.4);
    let v = Vector4::new(2.0, -1.5, 1.0, -2.5);
    let tau = Vector4::new(1.0, -2.0, 0.5, 1.5);
    let alpha = p.alpha();
    let paper = robot(ModelKind::Paper, &p);
    let strong_gravity = |q: &Vector5, v: &Vector4| {
        let red = paper.reduced(q, v, &alpha);
        Cholesky::new(red.d).map(|c| c.solve(&(tau - red.f * v - red.n * (1.0 + 1e-4))))
    };
    let b = energy_balance(&paper, &alpha, &q, &v, &tau, strong_gravity);
    assert!(
        b.defect() > 100.0 * ENERGY_TOL,
        "gravity scaled by 1 + 1e-4 not detected: {b:?}"
    );
    let rigid = robot(ModelKind::Rigid, &p);
    let damped = |q: &Vector5, v: &Vector4| {
        let red = rigid.reduced(q, v, &alpha);
        let f = red.f + Matrix4::identity() * (1e-4 * red.f.amax());
        Cholesky::new(red.d).map(|c| c.solve(&(tau - f * v - red.n)))
    };
    let b = energy_balance(&rigid, &alpha, &q, &v, &tau, damped);
    assert!(
        b.defect() > 100.0 * ENERGY_TOL,
        "damping of 1e-4 |F| not detected: {b:?}"
    );
}
