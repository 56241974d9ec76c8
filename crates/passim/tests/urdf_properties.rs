//! Properties of the URDF path on every shipped robot (`robots/paper-rigid.urdf`,
//! `robots/tiago/tiago.urdf`, `robots/paper-base-ur5.urdf`) at random states:
//! `D` symmetric positive definite; `Ḋ − 2F` skew-symmetric (`Ḋ` by central differences
//! along the motion); `Y α = D v̇_r + F v_r + N` (with `D`, `F`, `N` formed separately);
//! `Yᵀ w` and `Y α̂` of the adaptive law without forming `Y` equal to the formed product;
//! results independent of the base pose `(x, y, θ)`; energy conserved with zero torque;
//! the joint transforms shared between two workspaces (`RobotModel::share_pose`) give the
//! same bits as computed anew.

use std::path::PathBuf;

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use passim::model::urdf::UrdfOptions;
use passim::model::{urdf, UrdfWorkspace};
use passim::{RobotModel, UrdfRobot};
use proptest::collection::vec;
use proptest::prelude::*;

const ROBOTS: [&str; 3] = ["paper-rigid.urdf", "tiago/tiago.urdf", "paper-base-ur5.urdf"];

fn load(name: &str) -> UrdfRobot {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(name);
    urdf::load(&path, &UrdfOptions::default()).unwrap()
}

/// A state of `robot` from unit-interval samples: pose in [−2, 2]² × [−π, π], joints in
/// their limits (clipped to [−3, 3]), rates in [−1, 1].
fn state(robot: &UrdfRobot, u: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = robot.n();
    let mut q = vec![
        4.0 * u[0] - 2.0,
        4.0 * u[1] - 2.0,
        std::f64::consts::PI * (2.0 * u[2] - 1.0),
    ];
    for (k, lim) in robot.limits().iter().enumerate() {
        let (lo, hi) = (lim.lower.max(-3.0), lim.upper.min(3.0));
        q.push(lo + (hi - lo) * u[3 + k]);
    }
    let v = (0..n).map(|k| 2.0 * u[3 + n + k] - 1.0).collect();
    (q, v)
}

fn samples() -> impl Strategy<Value = Vec<f64>> {
    vec(0.0f64..1.0, 3 * 12 + 3)
}

/// `q̇` of `q = [x, y, θ, η…]` at rates `v`.
fn qdot(robot: &UrdfRobot, ws: &mut UrdfWorkspace, q: &[f64], v: &[f64]) -> Vec<f64> {
    let s = robot.s_matrix(ws, q);
    let sv = s * DVector::from_column_slice(v);
    let mut out = vec![sv[0], sv[1], sv[2]];
    out.extend_from_slice(v);
    out
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0_f64, |a, x| a.max(x.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn d_is_spd_and_ddot_minus_2f_is_skew(u in samples()) {
        for name in ROBOTS {
            let robot = load(name);
            let mut ws = robot.workspace();
            let (q, v) = state(&robot, &u);
            let d = robot.dynamics(&mut ws, &q, &v).d.clone();
            prop_assert!(max_abs(&(&d - d.transpose())) <= 1e-14 * max_abs(&d), "{}: D not symmetric", name);
            let eig = SymmetricEigen::new(d.clone()).eigenvalues;
            prop_assert!(eig.min() > 0.0, "{}: D not positive definite: {}", name, eig.min());
            let f = robot.coriolis(&mut ws, &q, &v).clone();
            let qd = qdot(&robot, &mut ws, &q, &v);
            let eps = 1e-6;
            let shifted = |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + s * b).collect() };
            let dp = robot.dynamics(&mut ws, &shifted(eps), &v).d.clone();
            let dm = robot.dynamics(&mut ws, &shifted(-eps), &v).d.clone();
            let ddot = (dp - dm) / (2.0 * eps);
            let k = &ddot - &f * 2.0;
            let scale = max_abs(&ddot).max(max_abs(&f)).max(1e-3 * max_abs(&d));
            prop_assert!(
                max_abs(&(&k + k.transpose())) <= 1e-7 * scale,
                "{}: Ḋ − 2F not skew: {:e} (scale {:e})", name, max_abs(&(&k + k.transpose())), scale
            );
        }
    }

    #[test]
    fn regressor_times_parameters_is_the_inverse_dynamics(u in samples(), w in vec(-1.0f64..1.0, 24)) {
        for name in ROBOTS {
            let robot = load(name);
            let mut ws = robot.workspace();
            let (q, v) = state(&robot, &u);
            let n = robot.n();
            let (vr, ar) = (&w[..n], &w[12..12 + n]);
            let red = robot.dynamics(&mut ws, &q, &v).clone();
            let f = robot.coriolis(&mut ws, &q, &v).clone();
            let want = &red.d * DVector::from_column_slice(ar) + &f * DVector::from_column_slice(vr) + &red.n;
            let id = robot.inverse_dynamics(&mut ws, &q, &v, vr, ar).clone();
            let y = robot.regressor(&mut ws, &q, &v, vr, ar).clone();
            let ya = &y * robot.parameters();
            let scale = want.amax().max(1.0);
            prop_assert!((&id - &want).amax() <= 1e-12 * scale, "{}: D a + F w + N", name);
            prop_assert!((&ya - &want).amax() <= 1e-12 * scale, "{}: Y α: {:e}", name, (&ya - &want).amax());
            // h = F v + N.
            let h = &f * DVector::from_column_slice(&v) + &red.n;
            prop_assert!((&h - &red.h).amax() <= 1e-12 * red.h.amax().max(1.0), "{}: h", name);
        }
    }

    #[test]
    fn regressor_transpose_mul_is_y_transpose_times_w_on_the_adapted_bodies(
        u in samples(),
        w in vec(-1.0f64..1.0, 36),
        mask in vec(any::<bool>(), 13),
    ) {
        for name in ROBOTS {
            let robot = load(name);
            let mut ws = robot.workspace();
            let (q, v) = state(&robot, &u);
            let n = robot.n();
            let (vr, ar, s) = (&w[..n], &w[12..12 + n], &w[24..24 + n]);
            let y = robot.regressor(&mut ws, &q, &v, vr, ar).clone();
            let want = y.transpose() * DVector::from_column_slice(s);
            let got = robot.regressor_transpose_mul(&mut ws, &q, &v, vr, ar, s, &mask).clone();
            let scale = want.amax().max(1.0);
            for (b, block) in got.as_slice().chunks(10).enumerate() {
                for (k, x) in block.iter().enumerate() {
                    let expected = if mask[b] { want[10 * b + k] } else { 0.0 };
                    prop_assert!(
                        (x - expected).abs() <= 1e-12 * scale,
                        "{}: body block {} entry {}: {:e} against {:e}", name, b, k, x, expected
                    );
                }
            }
        }
    }

    #[test]
    fn adaptive_terms_agree_with_the_formed_regressor(
        u in samples(),
        w in vec(-1.0f64..1.0, 36),
        scale_alpha in vec(0.5f64..1.5, 130),
        adapted_body in 0usize..13,
    ) {
        use passim::RobotModel;
        for name in ROBOTS {
            let robot = load(name);
            let (q, v) = state(&robot, &u);
            let n = robot.n();
            let dv = DVector::from_column_slice;
            let (v, vr, ar, s) = (dv(&v), dv(&w[..n]), dv(&w[12..12 + n]), dv(&w[24..24 + n]));
            let nominal = robot.parameters();
            let p = nominal.len();
            // An estimate away from the loaded parameters, and gains on one body only.
            let alpha_hat = DVector::from_iterator(p, nominal.iter().zip(&scale_alpha).map(|(a, k)| a * k));
            let body = adapted_body % (p / 10);
            let gains: Vec<f64> = (0..p).map(|k| if k / 10 == body { 2.0 } else { 0.0 }).collect();
            let mut ws = RobotModel::workspace(&robot);
            let mut pose = robot.empty_pose();
            robot.set_pose(&q[..3], &dv(&q[3..]), &mut pose);
            let (mut y, mut yt) = (DMatrix::zeros(n, p), DMatrix::zeros(p, n));
            let (mut ys, mut tau) = (DVector::zeros(p), DVector::zeros(n));
            robot.adaptive_terms(&mut ws, &pose, &v, &vr, &ar, &alpha_hat, &s, Some(&gains), &mut y, &mut yt, &mut ys, &mut tau);
            // The reference: the regressor formed, then multiplied.
            let y_formed = robot.regressor(&mut robot.workspace(), &q, v.as_slice(), vr.as_slice(), ar.as_slice()).clone();
            let want_tau = &y_formed * &alpha_hat;
            let want_ys = y_formed.transpose() * &s;
            prop_assert!((&tau - &want_tau).amax() <= 1e-12 * want_tau.amax().max(1.0), "{}: Y α̂", name);
            for k in 0..p {
                let expected = if k / 10 == body { want_ys[k] } else { 0.0 };
                prop_assert!((ys[k] - expected).abs() <= 1e-12 * want_ys.amax().max(1.0), "{}: (Yᵀ s)[{}]", name, k);
            }
        }
    }

    #[test]
    fn results_do_not_depend_on_the_base_pose(u in samples(), pose in (-5.0f64..5.0, -5.0f64..5.0, -6.0f64..6.0)) {
        for name in ROBOTS {
            let robot = load(name);
            let mut ws = robot.workspace();
            let (q, v) = state(&robot, &u);
            let mut moved = q.clone();
            moved[0] = pose.0;
            moved[1] = pose.1;
            moved[2] = pose.2;
            let a = robot.dynamics(&mut ws, &q, &v).clone();
            let ya = robot.regressor(&mut ws, &q, &v, &v, &v).clone();
            let b = robot.dynamics(&mut ws, &moved, &v).clone();
            let yb = robot.regressor(&mut ws, &moved, &v, &v, &v).clone();
            prop_assert!((&a.d - &b.d).amax() <= 1e-12 * a.d.amax(), "{}: D", name);
            prop_assert!((&a.h - &b.h).amax() <= 1e-12 * a.h.amax().max(1.0), "{}: h", name);
            prop_assert!((&a.n - &b.n).amax() <= 1e-12 * a.n.amax().max(1.0), "{}: N", name);
            prop_assert!((&ya - &yb).amax() <= 1e-12 * ya.amax().max(1.0), "{}: Y", name);
            // The pose does enter S: the base rows turn with θ.
            let s1 = robot.s_matrix(&mut ws, &q).clone();
            let s2 = robot.s_matrix(&mut ws, &moved).clone();
            prop_assert!((s1.row(2) - s2.row(2)).amax() == 0.0);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// The plant's forward dynamics after `share_pose` from a workspace that evaluated the
    /// model (other parameters) at the same pose are those of a fresh workspace, to the bit;
    /// after a share from another pose, too (the transforms are then computed anew).
    #[test]
    fn shared_joint_transforms_give_the_same_bits(u in samples(), u2 in samples()) {
        for name in ROBOTS {
            let robot = load(name);
            let (q, v) = state(&robot, &u);
            let (q2, v2) = state(&robot, &u2);
            let (q, q2) = (DVector::from_vec(q), DVector::from_vec(q2));
            let (v, v2) = (DVector::from_vec(v), DVector::from_vec(v2));
            let n = robot.n();
            let alpha = robot.parameters();
            let estimate = alpha.map(|a| 1.1 * a);
            let tau = DVector::from_fn(n, |k, _| 0.3 - 0.05 * k as f64);
            let fresh = |q: &DVector<f64>, v: &DVector<f64>| {
                let mut ws = RobotModel::workspace(&robot);
                let mut vdot = DVector::zeros(n);
                RobotModel::forward_dynamics(&robot, &mut ws, q, &alpha, v, &tau, &mut vdot).unwrap();
                vdot
            };
            let mut law = RobotModel::workspace(&robot);
            let mut plant = RobotModel::workspace(&robot);
            let mut out = DVector::zeros(n);
            for (qe, qp, vp) in [(&q, &q, &v), (&q, &q2, &v2), (&q2, &q2, &v2)] {
                RobotModel::inverse_dynamics(&robot, &mut law, qe, &estimate, &v, &v2, &v, &mut out);
                robot.share_pose(&law, &mut plant);
                let mut vdot = DVector::zeros(n);
                RobotModel::forward_dynamics(&robot, &mut plant, qp, &alpha, vp, &tau, &mut vdot).unwrap();
                let want = fresh(qp, vp);
                let bits = |x: &DVector<f64>| x.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
                prop_assert_eq!(bits(&vdot), bits(&want), "{}", name);
            }
        }
    }
}

/// `[q, v]` → `[q̇, v̇]` with zero torque.
fn rhs(robot: &UrdfRobot, ws: &mut UrdfWorkspace, x: &[f64]) -> Vec<f64> {
    let nq = robot.nq();
    let (q, v) = x.split_at(nq);
    let mut out = qdot(robot, ws, q, v);
    let zero = vec![0.0; robot.n()];
    out.extend(robot.forward_dynamics(ws, q, v, &zero).unwrap().iter());
    out
}

fn energy(robot: &UrdfRobot, ws: &mut UrdfWorkspace, x: &[f64]) -> f64 {
    let (q, v) = x.split_at(robot.nq());
    robot.kinetic_energy(ws, q, v) + robot.potential_energy(ws, q)
}

#[test]
fn energy_is_conserved_without_torque() {
    for name in ROBOTS {
        let robot = load(name);
        let mut ws = robot.workspace();
        let u: Vec<f64> = (0..39).map(|i| ((i * 7919) % 1000) as f64 / 1000.0).collect();
        let (q, v) = state(&robot, &u);
        let mut x: Vec<f64> = q.into_iter().chain(v).collect();
        let e0 = energy(&robot, &mut ws, &x);
        let kinetic0 = {
            let (q, v) = x.split_at(robot.nq());
            robot.kinetic_energy(&mut ws, q, v)
        };
        let h = 1e-3;
        let mut worst = 0.0_f64;
        for _ in 0..500 {
            let k1 = rhs(&robot, &mut ws, &x);
            let x2: Vec<f64> = x.iter().zip(&k1).map(|(a, k)| a + 0.5 * h * k).collect();
            let k2 = rhs(&robot, &mut ws, &x2);
            let x3: Vec<f64> = x.iter().zip(&k2).map(|(a, k)| a + 0.5 * h * k).collect();
            let k3 = rhs(&robot, &mut ws, &x3);
            let x4: Vec<f64> = x.iter().zip(&k3).map(|(a, k)| a + h * k).collect();
            let k4 = rhs(&robot, &mut ws, &x4);
            for i in 0..x.len() {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            worst = worst.max((energy(&robot, &mut ws, &x) - e0).abs());
        }
        // RK4 at h = 1 ms drifts by 2e-13 (TIAGo) to 3e-8 J (UR5, fast wrist) over 0.5 s; a
        // wrong F or N drifts by a fraction of T0.
        println!("{name}: energy drift {worst:e} over 0.5 s (T0 = {kinetic0:e} J)");
        assert!(
            worst <= 1e-7 * kinetic0.max(1.0),
            "{name}: energy drift {worst:e} (T0 {kinetic0})"
        );
        // And the motion is not trivial: the energy moved between T and V.
        let (q, v) = x.split_at(robot.nq());
        let kinetic = robot.kinetic_energy(&mut ws, q, v);
        assert!((kinetic - kinetic0).abs() > 1e-6, "{name}: nothing moved");
    }
}
