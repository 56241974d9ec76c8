//! Joint and wheel friction in the plant, unknown to the controllers: viscous `b v` and
//! Coulomb `f_c sign(v)`, the sign smoothed as `tanh(v / v_s)` so that the right-hand side
//! stays smooth for the integrator. The smoothing makes the Coulomb term a steep viscous
//! law of slope `f_c / v_s` near rest: a fixed-step integrator needs
//! `h · (b + f_c / v_s) / m_i ≲ 2.785` (RK4's real stability bound, `m_i` the inertia
//! coordinate `i` shows) or the rates oscillate; such a run grows until the divergence
//! checks stop it, and is reported, not hidden. Scenarios warn about such a law when they
//! load ([`crate::stiff_friction`]).
//!
//! Written over slices, so it applies to any number of coordinates.

/// Friction per coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct Friction {
    /// Viscous coefficients `b` (N·m·s/rad, ≥ 0).
    pub viscous: Vec<f64>,
    /// Coulomb levels `f_c` (N·m, ≥ 0).
    pub coulomb: Vec<f64>,
    /// Smoothing speed `v_s` per coordinate (rad/s, > 0).
    pub smoothing: Vec<f64>,
}

impl Friction {
    /// The friction torque `b v + f_c tanh(v / v_s)` of coordinate `i` at rate `v`.
    #[inline]
    pub fn torque(&self, i: usize, v: f64) -> f64 {
        self.viscous[i] * v + self.coulomb[i] * (v / self.smoothing[i]).tanh()
    }

    /// The slope `b + f_c / v_s` of coordinate `i`'s friction torque at rest, its
    /// steepest (N·m·s/rad): what bounds a fixed-step integrator's step (module docs).
    pub fn slope_at_rest(&self, i: usize) -> f64 {
        self.viscous[i] + self.coulomb[i] / self.smoothing[i]
    }

    /// The friction torques at rates `v` into `out`.
    #[inline]
    pub fn torques(&self, v: &[f64], out: &mut [f64]) {
        for i in 0..out.len() {
            out[i] = self.torque(i, v[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viscous_plus_smoothed_coulomb() {
        let f = Friction {
            viscous: vec![0.5],
            coulomb: vec![2.0],
            smoothing: vec![0.01],
        };
        assert_eq!(f.torque(0, 0.0), 0.0);
        // Far from rest the Coulomb part is its level.
        assert!((f.torque(0, 1.0) - (0.5 + 2.0)).abs() < 1e-12);
        assert!((f.torque(0, -1.0) + (0.5 + 2.0)).abs() < 1e-12);
        assert!((f.torque(0, 0.01) - (0.005 + 2.0 * 1f64.tanh())).abs() < 1e-15);
    }

    #[test]
    fn slope_at_rest_is_viscous_plus_coulomb_over_smoothing() {
        let f = Friction {
            viscous: vec![0.5, 0.0],
            coulomb: vec![2.0, 1.0],
            smoothing: vec![0.01, 0.1],
        };
        assert_eq!(f.slope_at_rest(0), 0.5 + 2.0 / 0.01);
        assert_eq!(f.slope_at_rest(1), 10.0);
        // The slope is the derivative at v = 0 (central difference).
        let h = 1e-7;
        let fd = (f.torque(0, h) - f.torque(0, -h)) / (2.0 * h);
        assert!((fd - f.slope_at_rest(0)).abs() < 1e-4 * fd, "{fd}");
    }
}
