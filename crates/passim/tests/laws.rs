//! The control laws written once ([`passim::control::laws`]) give the same torques on the paper's
//! robot whether it is the closed-form `rigid` model (`Const<4>` coordinates) or
//! `robots/paper-rigid.urdf` (`Dyn` coordinates), at random states.

use std::f64::consts::PI;
use std::path::PathBuf;

use passim::control::laws::{self, Adaptation, LawBuffers, Tracking};
use passim::model::urdf;
use passim::model::urdf::UrdfOptions;
use passim::nalgebra::DVector;
use passim::{MobileManipulator, ModelKind, Parameters, RobotModel, Vector4};
use proptest::array::uniform4;
use proptest::prelude::*;

const TOL: f64 = 1e-9;

fn close(what: &str, got: &[f64], want: &[f64]) -> Result<(), TestCaseError> {
    prop_assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        prop_assert!(
            (g - w).abs() <= TOL * w.abs().max(1.0),
            "{} entry {}: urdf {} vs rigid {}",
            what,
            i,
            g,
            w
        );
    }
    Ok(())
}

fn vector4(a: f64) -> impl Strategy<Value = Vector4> {
    uniform4(-a..a).prop_map(Vector4::from)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn laws_agree_on_both_models_of_the_paper_robot(
        pose in uniform4(-1.0f64..1.0), eta in vector4(PI), v in vector4(2.0), eta_d in vector4(PI),
        v_d in vector4(2.0), a_d in vector4(2.0), gains in uniform4(0.5f64..5.0), tau_hat in vector4(1.0),
    ) {
        let p = Parameters::default();
        let rigid = MobileManipulator::new(ModelKind::Rigid, p.geometry());
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/paper-rigid.urdf");
        let robot = urdf::load(&path, &UrdfOptions { gravity: p.g, ..UrdfOptions::default() }).unwrap();
        let q = [2.0 * pose[0], 2.0 * pose[1], PI * pose[2]];

        // The closed-form model.
        let mut trig = rigid.empty_pose();
        rigid.set_pose(&q, &eta, &mut trig);
        let u4 = Tracking::<MobileManipulator> { pose: &trig, eta: &eta, v: &v, eta_d: &eta_d, v_d: &v_d, a_d: &a_d };
        let mut b4 = LawBuffers::new(&rigid);
        // The URDF model.
        let dv = |x: &Vector4| DVector::from_column_slice(x.as_slice());
        let (eta_u, v_u, eta_du, v_du, a_du) = (dv(&eta), dv(&v), dv(&eta_d), dv(&v_d), dv(&a_d));
        let mut qu = robot.empty_pose();
        robot.set_pose(&q, &eta_u, &mut qu);
        let uu = Tracking::<passim::UrdfRobot> { pose: &qu, eta: &eta_u, v: &v_u, eta_d: &eta_du, v_d: &v_du, a_d: &a_du };
        let mut bu = LawBuffers::new(&robot);
        let (alpha4, alpha_u) = (p.alpha(), robot.parameters());

        let g = gains.as_slice();
        let (mut t4, mut tu) = (Vector4::zeros(), DVector::zeros(4));
        laws::pbc(&rigid, g, g, &alpha4, &u4, &mut b4, &mut t4);
        laws::pbc(&robot, g, g, &alpha_u, &uu, &mut bu, &mut tu);
        close("pbc", tu.as_slice(), t4.as_slice())?;
        close("s", bu.s.as_slice(), b4.s.as_slice())?;
        let l4 = laws::lyapunov_base(&rigid, g, g, &alpha4, &u4, &mut b4);
        let lu = laws::lyapunov_base(&robot, g, g, &alpha_u, &uu, &mut bu);
        close("lyapunov", &[lu], &[l4])?;

        laws::computed_torque(&rigid, g, g, &alpha4, &u4, &mut b4, &mut t4);
        laws::computed_torque(&robot, g, g, &alpha_u, &uu, &mut bu, &mut tu);
        close("computed-torque", tu.as_slice(), t4.as_slice())?;

        // APBC with α̂ = the nominal parameters of each model: the same torque.
        let adapt = Adaptation { gamma_alpha: &[1.0; 200], gamma_d: g, parameters: true, disturbance: true };
        let z4: Vec<f64> = alpha4.iter().chain(tau_hat.iter()).copied().collect();
        let zu: Vec<f64> = alpha_u.iter().chain(tau_hat.iter()).copied().collect();
        let (mut zd4, mut zdu) = (vec![0.0; z4.len()], vec![0.0; zu.len()]);
        laws::apbc(&rigid, g, g, &adapt, &u4, &z4, &mut zd4, &mut b4, &mut t4);
        laws::apbc(&robot, g, g, &adapt, &uu, &zu, &mut zdu, &mut bu, &mut tu);
        close("apbc", tu.as_slice(), t4.as_slice())?;
        close("τ̂_p rate", &zdu[alpha_u.len()..], &zd4[alpha4.len()..])?;
        // Yᵀ s in the URDF parameters is −α̂̇ with unit gains (the URDF law does not form
        // Y: form it here, at the law's v_r and v̇_r).
        let (vr, vr_dot) = (bu.vr.clone(), bu.vr_dot.clone());
        RobotModel::regressor(&robot, &mut bu.model, &qu, &v_u, &vr, &vr_dot, &mut bu.y);
        let ys = bu.y.transpose() * &bu.s;
        let rate: Vec<f64> = ys.iter().map(|x| -x).collect();
        close("α̂ rate", &zdu[..alpha_u.len()], &rate)?;

        let (k4, mut zi4) = (g, [0.0; 4]);
        let integral = [0.1, -0.2, 0.3, 0.05];
        let mut ziu = [0.0; 4];
        laws::pid(k4, k4, k4, &u4, &integral, &mut zi4, &mut t4);
        laws::pid(k4, k4, k4, &uu, &integral, &mut ziu, &mut tu);
        close("pid", tu.as_slice(), t4.as_slice())?;
        close("pid integral rate", &ziu, &zi4)?;
    }
}
