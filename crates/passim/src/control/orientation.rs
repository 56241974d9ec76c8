//! Orientation tasks: the rotation error `e_R = log(R R_dᵀ)^∨` of a frame against a
//! constant reference rotation `R_d`, and the 6-D reference rate of the task-space
//! controllers with it (`docs/model.md` §9, eqs. T13–T15).
//!
//! `e_R` is the rotation vector (axis times angle, world axes) that takes `R_d` to `R`:
//! `R = exp([e_R]×) R_d`. Along the motion, `d/dt log(R R_dᵀ)^∨ = J_l⁻¹(e_R) ω` with
//! `ω` the frame's world angular velocity (the rows `ω` of the frame's Jacobian) and
//! `J_l` the left Jacobian of SO(3); since `J_l⁻ᵀ(φ) φ = φ`, `d/dt ½|e_R|² = e_Rᵀ ω`. With
//! `ω_r = −Λ_R e_R` (the reference is constant: `ω_d = 0`) the task rows ask for
//! `ė_R = −Λ_R e_R` exactly, for any angle below π.

use nalgebra::{Matrix6, Vector6};

use crate::model::spatial::{skew, Mat3, Vec3};
use crate::FrameKinematics;

/// The orientation part of a task: the frame's constant reference rotation and its gain.
#[derive(Clone, Debug, PartialEq)]
pub struct OrientationTask {
    /// `R_d`: the reference rotation (world coordinates of the frame's axes as columns).
    pub rotation: Mat3,
    /// `Λ_R` (1/s) of `ω_r = −Λ_R e_R`.
    pub lambda: f64,
}

/// The rotation vector `log(R)^∨` (axis times angle in [0, π], rad) of a rotation matrix
/// `r`; at exactly π the sign of the axis is that of the largest diagonal entry's column.
pub fn rotation_log(r: &Mat3) -> Vec3 {
    // w = 2 sin θ · a for the axis a and angle θ.
    let w = Vec3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let c = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
    let s = 0.5 * w.norm();
    let theta = s.atan2(c);
    if theta < 1e-6 {
        // θ / sin θ = 1 + θ²/6 + O(θ⁴).
        return w * (0.5 * (1.0 + theta * theta / 6.0));
    }
    if c > -0.9 {
        return w * (theta / (2.0 * s));
    }
    // Near π: the axis from the symmetric part (R + Rᵀ)/2 − c I = (1 − c) a aᵀ, its
    // largest diagonal entry's column, signed by w (w · a = 2 sin θ ≥ 0).
    let b = (r + r.transpose()) * 0.5 - Mat3::identity() * c;
    let k = (0..3).max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)])).unwrap_or(0);
    let mut a = b.column(k) / (b[(k, k)] * (1.0 - c)).max(f64::MIN_POSITIVE).sqrt();
    a /= a.norm();
    if a.dot(&w) < 0.0 {
        a = -a;
    }
    a * theta
}

/// `e_R = log(R R_dᵀ)^∨` (rad, world axes) of a frame at rotation `r` against `r_d`.
pub fn rotation_error(r: &Mat3, r_d: &Mat3) -> Vec3 {
    rotation_log(&(r * r_d.transpose()))
}

/// The rotation of roll `r`, pitch `p` and yaw `y` (rad): `R = R_z(y) R_y(p) R_x(r)`, the
/// URDF `rpy` convention.
pub fn rpy_rotation(rpy: [f64; 3]) -> Mat3 {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    let rx = Mat3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let ry = Mat3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rz = Mat3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

/// The inverse left Jacobian of SO(3) at `phi`: `d/dt log(E)^∨ = J_l⁻¹(φ) ω` for
/// `Ė = [ω]× E`, `φ = log(E)^∨` (angle below π).
pub fn left_jacobian_inverse(phi: &Vec3) -> Mat3 {
    let theta = phi.norm();
    let k = skew(phi);
    // 1/θ² − (1 + cos θ)/(2θ sin θ) = 1/12 + θ²/720 + O(θ⁴).
    let c = if theta < 1e-4 {
        1.0 / 12.0 + theta * theta / 720.0
    } else {
        1.0 / (theta * theta) - (1.0 + theta.cos()) / (2.0 * theta * theta.sin())
    };
    Mat3::identity() - k * 0.5 + k * k * c
}

/// The 6-D reference rate `v_r = v_0 + J⁺_λ (ẋ_r − J v_0)` into `out`, with
/// `ẋ_r = [ṗ_d − Λ e_x; −Λ_R e_R]` and `J⁺_λ = Jᵀ (J Jᵀ + λ² I₆)⁻¹` over all six rows of
/// the frame's Jacobian; returns `e_R`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn reference_rate_pose(
    f: &FrameKinematics,
    o: &OrientationTask,
    velocity_d: &Vec3,
    position_d: &Vec3,
    lambda: f64,
    damping: f64,
    v0: &[f64],
    out: &mut [f64],
) -> Vec3 {
    let j = &f.jacobian;
    let n = v0.len();
    let e_r = rotation_error(&f.rotation, &o.rotation);
    let ep = f.position - position_d;
    let mut r = Vector6::zeros();
    for i in 0..3 {
        r[i] = velocity_d[i] - lambda * ep[i];
        r[3 + i] = -o.lambda * e_r[i];
    }
    let mut a = Matrix6::identity() * (damping * damping);
    for i in 0..6 {
        for k in 0..n {
            r[i] -= j[(i, k)] * v0[k];
        }
        for l in 0..6 {
            a[(i, l)] += (0..n).map(|k| j[(i, k)] * j[(l, k)]).sum::<f64>();
        }
    }
    let y = match a.cholesky() {
        Some(c) => c.solve(&r),
        None => Vector6::repeat(f64::NAN),
    };
    for k in 0..n {
        out[k] = v0[k] + (0..6).map(|i| j[(i, k)] * y[i]).sum::<f64>();
    }
    e_r
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    fn exp(phi: &Vec3) -> Mat3 {
        nalgebra::Rotation3::new(*phi).into_inner()
    }

    fn vec3() -> impl Strategy<Value = Vec3> {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(a, b, c)| Vec3::new(a, b, c))
    }

    proptest! {
        /// `log` inverts `exp` for angles up to just below π.
        #[test]
        fn log_inverts_exp(axis in vec3(), angle in 0.0..(std::f64::consts::PI - 1e-3)) {
            prop_assume!(axis.norm() > 1e-3);
            let phi = axis.normalize() * angle;
            let back = rotation_log(&exp(&phi));
            for k in 0..3 {
                prop_assert!((back[k] - phi[k]).abs() < 1e-9, "{back} vs {phi}");
            }
        }

        /// Along `R(t) = exp(t [ω]×) R0`, the central difference of `e_R(t)` is
        /// `J_l⁻¹(e_R) ω`, and `d/dt ½|e_R|² = e_Rᵀ ω`.
        #[test]
        fn error_derivative_against_finite_differences(
            a in vec3(), b in vec3(), w in vec3(), scale in 0.0..2.5f64,
        ) {
            let r_d = exp(&b);
            let r0 = exp(&(a * scale)) * r_d;
            let e = |t: f64| rotation_error(&(exp(&(w * t)) * r0), &r_d);
            let h = 1e-6;
            let de = (e(h) - e(-h)) / (2.0 * h);
            let e0 = e(0.0);
            prop_assume!(e0.norm() < 3.0);
            let expected = left_jacobian_inverse(&e0) * w;
            for k in 0..3 {
                prop_assert!((de[k] - expected[k]).abs() < 1e-6, "{de} vs {expected}");
            }
            let dv = (e(h).norm_squared() - e(-h).norm_squared()) / (4.0 * h);
            prop_assert!((dv - e0.dot(&w)).abs() < 1e-6, "{dv} vs {}", e0.dot(&w));
        }
    }

    #[test]
    fn log_near_pi_and_at_identity() {
        assert_abs_diff_eq!(rotation_log(&Mat3::identity()), Vec3::zeros(), epsilon = 0.0);
        let phi = Vec3::new(1.0, -2.0, 0.5).normalize() * (std::f64::consts::PI - 1e-7);
        assert_abs_diff_eq!(rotation_log(&exp(&phi)), phi, epsilon = 1e-7);
        let small = Vec3::new(1e-9, -2e-9, 3e-9);
        assert_abs_diff_eq!(rotation_log(&exp(&small)), small, epsilon = 1e-20);
    }

    #[test]
    fn rpy_is_the_urdf_convention() {
        let rpy = [0.3, -0.7, 1.1];
        let expected = nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner();
        assert_abs_diff_eq!(rpy_rotation(rpy), expected, epsilon = 1e-15);
    }
}
