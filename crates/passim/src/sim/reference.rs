//! Reference trajectories in the reduced coordinates `η = [θr, θl, θ1, θ2]`.

use serde::{Deserialize, Serialize};

use crate::{Geometry, Signal, Vector4};

/// `[reference.base]` of a scenario. The base drives a circle (or a line): heading `θ_d(t) = heading0 + yaw_rate · t`
/// (paper eq. 48) at constant forward speed `speed`. Wheel references follow from the
/// kinematics: `ωr_d = (V_d + D·yaw_rate)/r`, `ωl_d = (V_d − D·yaw_rate)/r`, `θr_d = ωr_d t`,
/// `θl_d = ωl_d t`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseReference {
    /// Forward speed `V_d` (m/s).
    pub speed: f64,
    /// Yaw rate of the heading reference (rad/s).
    pub yaw_rate: f64,
    /// Heading at `t = 0` (rad).
    pub heading0: f64,
}

/// `[reference]` of a scenario: the reference of the whole robot, base (through the wheels) and both arm joints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Base path.
    pub base: BaseReference,
    /// Joint 1 reference (paper eq. 49).
    pub theta_1: Signal,
    /// Joint 2 reference (paper eq. 50).
    pub theta_2: Signal,
}

/// The reference at one instant: `η_d`, `v_d = η̇_d`, `v̇_d`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReferenceSample {
    /// Desired reduced coordinates `η_d`.
    pub eta: Vector4,
    /// Desired rates `v_d`.
    pub v: Vector4,
    /// Desired accelerations `v̇_d`.
    pub a: Vector4,
}

impl Reference {
    /// Wheel rates `[ωr_d, ωl_d]` of the base reference.
    pub fn wheel_rates(&self, geometry: &Geometry) -> [f64; 2] {
        let b = &self.base;
        [
            (b.speed + geometry.d * b.yaw_rate) / geometry.r,
            (b.speed - geometry.d * b.yaw_rate) / geometry.r,
        ]
    }

    /// The reference at `t`.
    #[inline]
    pub fn sample(&self, t: f64, wheel_rates: [f64; 2]) -> ReferenceSample {
        let (p1, v1, a1) = self.theta_1.eval(t);
        let (p2, v2, a2) = self.theta_2.eval(t);
        ReferenceSample {
            eta: Vector4::new(wheel_rates[0] * t, wheel_rates[1] * t, p1, p2),
            v: Vector4::new(wheel_rates[0], wheel_rates[1], v1, v2),
            a: Vector4::new(0.0, 0.0, a1, a2),
        }
    }

    /// The base's reference path `(x_d, y_d, θ_d)` at `t`, from `(x0, y0)`
    /// ([`BaseReference::pose`]).
    pub fn base_pose(&self, t: f64, x0: f64, y0: f64) -> (f64, f64, f64) {
        self.base.pose(t, x0, y0)
    }
}

impl BaseReference {
    /// The path `(x_d, y_d, θ_d)` at `t`, from `(x0, y0)`: a straight line without yaw
    /// rate, else a circle of radius `speed / yaw_rate`.
    pub fn pose(&self, t: f64, x0: f64, y0: f64) -> (f64, f64, f64) {
        let b = self;
        let th = b.heading0 + b.yaw_rate * t;
        if b.yaw_rate.abs() < 1e-12 {
            (
                x0 + b.speed * t * b.heading0.cos(),
                y0 + b.speed * t * b.heading0.sin(),
                th,
            )
        } else {
            let rho = b.speed / b.yaw_rate;
            (
                x0 + rho * (th.sin() - b.heading0.sin()),
                y0 - rho * (th.cos() - b.heading0.cos()),
                th,
            )
        }
    }
}
