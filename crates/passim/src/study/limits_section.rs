//! `[limits]` of a URDF scenario: the URDF's joint limits as optional stops in the plant
//! ([`JointStops`]), with their stiffness and damping by joint name, validated, and the
//! warning when a stop is too stiff for RK4 at the step.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::study::urdf_scenario::PerName;
use crate::RK4_REAL_STABILITY_BOUND;
use crate::{JointLimits, JointStops, ScenarioError};

/// Default stop stiffness (N·m/rad or N/m).
pub const DEFAULT_STOP_STIFFNESS: f64 = 1.0e4;
/// Default stop damping (N·m·s/rad or N·s/m).
pub const DEFAULT_STOP_DAMPING: f64 = 0.01;

/// `[limits]` of a URDF scenario. The limits are always monitored (reported by joint);
/// `enforce = true` adds a stop at each end of every joint's position range in every
/// run's plant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LimitsSection {
    /// Add the stops (default false: the joints pass their limits freely).
    pub enforce: bool,
    /// Stop stiffness `k` by joint (N·m/rad or N/m, > 0); default [`DEFAULT_STOP_STIFFNESS`].
    pub stiffness: PerName,
    /// Stop damping `c` by joint (N·m·s/rad or N·s/m, ≥ 0); default [`DEFAULT_STOP_DAMPING`].
    pub damping: PerName,
}

impl Default for LimitsSection {
    fn default() -> Self {
        Self {
            enforce: false,
            stiffness: PerName::All(DEFAULT_STOP_STIFFNESS),
            damping: PerName::All(DEFAULT_STOP_DAMPING),
        }
    }
}

impl LimitsSection {
    /// Whether the section is as by default (it is then left out of a written file).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The stops for the joints `names` with `limits`, validated (`None` unless
    /// `enforce`).
    ///
    /// # Errors
    /// A stiffness that is not finite and > 0, a damping that is not finite and ≥ 0, or
    /// a per-joint value that does not fit the joints: one [`ScenarioError`] naming
    /// `file` and `limits.<key>.<joint>`.
    pub fn validate(
        &self,
        names: &[String],
        limits: &[JointLimits],
        file: &str,
    ) -> Result<Option<JointStops>, ScenarioError> {
        let stiffness = self.stiffness.resolve(names, file, "limits.stiffness", None)?;
        let damping = self.damping.resolve(names, file, "limits.damping", None)?;
        for (key, values, strict, unit) in [
            ("limits.stiffness", &stiffness, true, "N·m/rad or N/m"),
            ("limits.damping", &damping, false, "N·m·s/rad or N·s/m"),
        ] {
            for (v, name) in values.iter().zip(names) {
                let ok = v.is_finite() && if strict { *v > 0.0 } else { *v >= 0.0 };
                if !ok {
                    return Err(ScenarioError::Invalid {
                        file: file.to_string(),
                        key: format!("{key}.{name}"),
                        value: v.to_string(),
                        allowed: format!(
                            "{} ({unit})",
                            if strict {
                                "a finite number > 0"
                            } else {
                                "a finite number >= 0"
                            }
                        ),
                    });
                }
            }
        }
        Ok(self.enforce.then(|| JointStops {
            lower: limits.iter().map(|l| l.lower).collect(),
            upper: limits.iter().map(|l| l.upper).collect(),
            stiffness,
            damping,
        }))
    }
}

/// One warning line per joint whose stop is too stiff for RK4 at `step`:
/// `step · max(c (D⁻¹)_ii, √(k (D⁻¹)_ii)) > 2.785` ([`JointStops::rate`]), `d` being `D`
/// at the initial state. A singular `D` gives none (the run's own checks catch it).
pub(crate) fn stiff_stop_warnings(
    stops: &JointStops,
    d: &DMatrix<f64>,
    step: f64,
    names: &[String],
    file: &str,
) -> Vec<String> {
    let Some(inv) = d.clone().cholesky().map(|c| c.inverse()) else {
        return Vec::new();
    };
    (0..d.nrows())
        .filter(|&i| stops.has_stop(i))
        .filter_map(|i| {
            let ratio = step * stops.rate(i, inv[(i, i)]);
            (ratio > RK4_REAL_STABILITY_BOUND).then(|| {
                format!(
                    "{file}: the joint stop of `{}` is stiff for RK4: step {step} s × its rate max(c/I, √(k/I)) with \
                     k = {}, c = {} over the inertia I = {:.4e} it shows at the initial state = {ratio:.4} > \
                     {RK4_REAL_STABILITY_BOUND} (RK4's real-axis stability bound); at the stop the joint may \
                     oscillate and grow until the divergence checks stop the run: lower simulation.step, \
                     limits.stiffness or limits.damping",
                    names.get(i).map_or("?", String::as_str),
                    stops.stiffness[i],
                    stops.damping[i],
                    1.0 / inv[(i, i)],
                )
            })
        })
        .collect()
}
