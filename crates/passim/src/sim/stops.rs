//! Joint stops: a stiff one-sided spring-damper at each end of a joint's position range,
//! in the plant (the controller knows nothing of it). For joint `i` with range
//! `[lower, upper]`, position `q` and rate `q̇`:
//!
//! - past `upper` (`δ = q − upper > 0`): `τ_stop = −max(k δ + c q̇, 0)`;
//! - past `lower` (`δ = lower − q > 0`): `τ_stop = max(k δ − c q̇, 0)`;
//! - inside the range: 0.
//!
//! The `max(…, 0)` keeps the stop from pulling the joint back into the wall as it leaves
//! (a damper alone would, while `c |q̇| > k δ`). A joint with an infinite limit (continuous
//! joints, the wheels) has no stop on that side.

/// The joint stops of a plant, by coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct JointStops {
    /// Lower position limit by coordinate (rad or m; `-inf`: none).
    pub lower: Vec<f64>,
    /// Upper position limit by coordinate (rad or m; `inf`: none).
    pub upper: Vec<f64>,
    /// Stiffness `k` by coordinate (N·m/rad or N/m, > 0).
    pub stiffness: Vec<f64>,
    /// Damping `c` by coordinate (N·m·s/rad or N·s/m, ≥ 0).
    pub damping: Vec<f64>,
}

impl JointStops {
    /// The stop's torque on coordinate `i` at position `q` and rate `qd`.
    #[inline]
    pub fn torque(&self, i: usize, q: f64, qd: f64) -> f64 {
        let (k, c) = (self.stiffness[i], self.damping[i]);
        if q > self.upper[i] {
            -(k * (q - self.upper[i]) + c * qd).max(0.0)
        } else if q < self.lower[i] {
            (k * (self.lower[i] - q) - c * qd).max(0.0)
        } else {
            0.0
        }
    }

    /// The rates of the stop of coordinate `i` when engaged, `1 / (D⁻¹)_ii` being the
    /// inertia it shows: the damping rate `c (D⁻¹)_ii` and the angular frequency
    /// `√(k (D⁻¹)_ii)`; the larger one against RK4's bound decides whether the stop is too
    /// stiff for the step.
    pub fn rate(&self, i: usize, inverse_inertia: f64) -> f64 {
        (self.damping[i] * inverse_inertia).max((self.stiffness[i] * inverse_inertia).sqrt())
    }

    /// Whether coordinate `i` has a stop at all (a finite limit on some side).
    pub fn has_stop(&self, i: usize) -> bool {
        self.lower[i].is_finite() || self.upper[i].is_finite()
    }
}
