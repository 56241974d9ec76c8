//! The kinematic (resolved-rate) baseline of task-space control ([`task_kinematic`],
//! `docs/model.md` §9, eqs. T10–T12): no dynamic model, the base a unicycle through the
//! wheel columns of the frame's Jacobian, velocity commands tracked by a joint-space PD.
//!
//! The commanded rates are those of the task-space PBC's reference velocity (T3), from
//! the same task reference and damped least squares, at the measured state:
//!
//! ```text
//! η̇_c = J⁺_λ (ẋ_d − Λ e) + (I − J⁺_λ J) η̇_null,   η̇_null = v_d − γ (η − η_d),
//! ```
//!
//! integrated to the commanded coordinates `η_c` (the controller's state, `η_c(0) = η(0)`),
//! and tracked by `τ = K_p (η_c − η) + K_d (η̇_c − η̇)` (plus the nominal model's gravity
//! torque `N̂(q)` where `gravity` is set).

// The loops index several vectors and gains in step, coordinate by coordinate.
#![allow(clippy::needless_range_loop)]

use nalgebra::allocator::Allocator;
use nalgebra::DefaultAllocator;

use crate::control::laws::{LawBuffers, Tracking, VectorN, VectorP};
use crate::control::task::{commanded_rates, TaskGains};
use crate::{ModelError, RobotModel};

/// The joint-space PD of the kinematic baseline: gains by coordinate and the gravity
/// compensation switch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicPd<'a> {
    /// `K_p` by coordinate (N·m/rad, N/m).
    pub kp: &'a [f64],
    /// `K_d` by coordinate (N·m·s/rad, N·s/m).
    pub kd: &'a [f64],
    /// Add the nominal model's gravity torque `N̂(q)` (the torque at rest).
    pub gravity: bool,
}

/// The kinematic resolved-rate baseline (module documentation): the commanded rates
/// `η̇_c` into `z_dot` (the controller state `z` is `η_c`), the torque into `tau`; the
/// frame's position, reference and rotation error into [`LawBuffers::task`].
///
/// # Errors
/// [`ModelError::NoFrames`] for a model without frame kinematics (or without
/// [`LawBuffers::task`]), [`ModelError::UnknownFrame`] for a frame it does not have.
#[allow(clippy::too_many_arguments)]
pub fn task_kinematic<M: RobotModel>(
    model: &M,
    task: &TaskGains,
    gamma: &[f64],
    pd: &KinematicPd<'_>,
    nominal: &VectorP<M>,
    u: &Tracking<'_, M>,
    z: &[f64],
    z_dot: &mut [f64],
    b: &mut LawBuffers<M>,
    tau: &mut VectorN<M>,
) -> Result<(), ModelError>
where
    DefaultAllocator:
        Allocator<M::N> + Allocator<M::P> + Allocator<M::N, M::N> + Allocator<M::N, M::P> + Allocator<M::P, M::N>,
{
    let tb = b.task.as_deref_mut().ok_or(ModelError::NoFrames)?;
    let rates = commanded_rates(model, task, gamma, u, tb)?;
    let n = u.v.len();
    z_dot[..n].copy_from_slice(rates.as_slice());
    if pd.gravity {
        // N̂(q): the nominal model's torque at rest (v = w = a = 0).
        b.tmp.fill(0.0);
        model.inverse_dynamics(&mut b.model, u.pose, nominal, &b.tmp, &b.tmp, &b.tmp, tau);
    } else {
        tau.fill(0.0);
    }
    for i in 0..n {
        b.e[i] = u.eta[i] - u.eta_d[i];
        b.e_dot[i] = u.v[i] - u.v_d[i];
        tau[i] += pd.kp[i] * (z[i] - u.eta[i]) + pd.kd[i] * (z_dot[i] - u.v[i]);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::orientation::{rotation_error, OrientationTask};
    use crate::model::spatial::Vec3;
    use crate::{CircleReference, Frames, TaskBuffers, TaskReference, UrdfOptions, UrdfRobot};
    use approx::assert_abs_diff_eq;
    use nalgebra::DVector;
    use std::sync::LazyLock;

    static TIAGO: LazyLock<UrdfRobot> = LazyLock::new(|| {
        let path = format!("{}/../../robots/tiago/tiago.urdf", env!("CARGO_MANIFEST_DIR"));
        let options = UrdfOptions {
            wheels: Some(["wheel_right_joint".into(), "wheel_left_joint".into()]),
            ..UrdfOptions::default()
        };
        crate::urdf::load(std::path::Path::new(&path), &options).unwrap()
    });

    fn task(orientation: Option<OrientationTask>) -> TaskGains {
        TaskGains {
            frame: "arm_tool_link".into(),
            reference: TaskReference::Circle(CircleReference {
                centre: [0.6, 0.1, 0.7],
                normal: [0.0, 1.0, 0.0],
                start: [0.0, 0.0, 1.0],
                radius: 0.15,
                period: 8.0,
                phase: 0.3,
            }),
            lambda: 5.0,
            // λ = 0: the undamped pseudo-inverse (J has full row rank at this state).
            damping: 0.0,
            orientation,
        }
    }

    /// With `λ = 0`, the commanded rates satisfy the task rows exactly:
    /// `J η̇_c = ṗ_d − Λ e_x` (and `ω = −Λ_R e_R` for an orientation task), whatever the
    /// null-space rates; and the PD torque is `K_p (η_c − η) + K_d (η̇_c − η̇)`.
    #[test]
    fn commanded_rates_satisfy_the_task_rows() {
        let robot = &*TIAGO;
        let n = robot.n();
        let mut eta: Vec<f64> = (0..n).map(|k| 0.1 * (k as f64 + 1.0).sin()).collect();
        eta[2] = 0.15;
        let v: Vec<f64> = (0..n).map(|k| 0.05 * (k as f64).cos()).collect();
        let eta_d: Vec<f64> = (0..n).map(|k| 0.2 * (k as f64).cos()).collect();
        let v_d: Vec<f64> = (0..n).map(|k| 0.1 * (k as f64 + 2.0).sin()).collect();
        let base = [0.3, -0.2, 0.4];
        let q: Vec<f64> = base.iter().copied().chain(eta.iter().copied()).collect();
        let (eta, v, eta_d, v_d) = (
            DVector::from_vec(eta),
            DVector::from_vec(v),
            DVector::from_vec(eta_d),
            DVector::from_vec(v_d),
        );
        let a_d = DVector::zeros(n);
        let mut pose = crate::RobotModel::empty_pose(robot);
        crate::RobotModel::set_pose(robot, &base, &eta, &mut pose);
        let u = Tracking {
            pose: &pose,
            eta: &eta,
            v: &v,
            eta_d: &eta_d,
            v_d: &v_d,
            a_d: &a_d,
        };
        let gamma = vec![3.0; n];
        let kp: Vec<f64> = (0..n).map(|k| 10.0 + k as f64).collect();
        let kd: Vec<f64> = (0..n).map(|k| 1.0 + 0.5 * k as f64).collect();
        let z: Vec<f64> = eta.iter().map(|e| e + 0.01).collect();
        let mut ws = robot.frame_workspace();
        let f = robot.frame(&mut ws, &q, v.as_slice(), "arm_tool_link").unwrap().clone();
        let r_d = crate::control::orientation::rpy_rotation([0.1, 0.2, -0.3]);
        for orientation in [
            None,
            Some(OrientationTask {
                rotation: r_d,
                lambda: 2.0,
            }),
        ] {
            let t = 1.3;
            let task = task(orientation.clone());
            let mut b = LawBuffers::new(robot);
            b.task = TaskBuffers::new(robot).map(Box::new);
            b.task.as_deref_mut().unwrap().time = t;
            let mut z_dot = vec![0.0; n];
            let mut tau = DVector::zeros(n);
            let pd = KinematicPd {
                kp: &kp,
                kd: &kd,
                gravity: false,
            };
            task_kinematic(
                robot,
                &task,
                &gamma,
                &pd,
                &robot.parameters(),
                &u,
                &z,
                &mut z_dot,
                &mut b,
                &mut tau,
            )
            .unwrap();
            let d = task.reference.sample(t);
            let jv = &f.jacobian * DVector::from_column_slice(&z_dot);
            let want = d.velocity - (f.position - d.position) * task.lambda;
            for i in 0..3 {
                assert_abs_diff_eq!(jv[i], want[i], epsilon = 1e-10);
            }
            if let Some(o) = &orientation {
                let e_r = rotation_error(&f.rotation, &o.rotation);
                assert!(e_r.norm() > 0.1, "a non-trivial rotation error");
                for i in 0..3 {
                    assert_abs_diff_eq!(jv[3 + i], -o.lambda * e_r[i], epsilon = 1e-10);
                }
                assert_abs_diff_eq!(b.task.as_ref().unwrap().orientation_error, e_r, epsilon = 0.0);
            } else {
                assert_abs_diff_eq!(b.task.as_ref().unwrap().orientation_error, Vec3::zeros(), epsilon = 0.0);
            }
            for i in 0..n {
                let expected = kp[i] * (z[i] - eta[i]) + kd[i] * (z_dot[i] - v[i]);
                assert_abs_diff_eq!(tau[i], expected, epsilon = 1e-12);
            }
            // Gravity compensation adds the torque at rest.
            let pd = KinematicPd { gravity: true, ..pd };
            let mut tau_g = DVector::zeros(n);
            task_kinematic(
                robot,
                &task,
                &gamma,
                &pd,
                &robot.parameters(),
                &u,
                &z,
                &mut z_dot,
                &mut b,
                &mut tau_g,
            )
            .unwrap();
            let zero = DVector::zeros(n);
            let mut rest = DVector::zeros(n);
            let mut mws = crate::RobotModel::workspace(robot);
            crate::RobotModel::inverse_dynamics(
                robot,
                &mut mws,
                &pose,
                &robot.parameters(),
                &zero,
                &zero,
                &zero,
                &mut rest,
            );
            assert!(rest.norm() > 1.0, "TIAGo's arm has a gravity torque");
            for i in 0..n {
                assert_abs_diff_eq!(tau_g[i] - tau[i], rest[i], epsilon = 1e-9);
            }
        }
    }
}
