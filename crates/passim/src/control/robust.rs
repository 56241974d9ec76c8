//! Robust modifications of the adaptive law (Ioannou & Sun, *Robust Adaptive Control*,
//! ch. 8): the pure integrators `α̂̇ = −Γ_α Yᵀ s`, `τ̂̇_p = Γ_d s` drift without bound
//! under noise and bounded disturbances; each modification below bounds them.
//!
//! | `kind` | rates (added to / replacing the pure law) |
//! |---|---|
//! | `sigma` | `α̂̇ = −Γ_α (Yᵀ s + σ (α̂ − α₀))`, `τ̂̇_p = Γ_d (s − σ τ̂_p)` |
//! | `e-mod` | as `sigma` with `σ ‖s‖` in place of `σ` |
//! | `dead-zone` | the pure law while `‖s‖ > width`, no adaptation while `‖s‖ ≤ width` |
//! | `projection` | the pure law, with the rate of `α̂ₖ` set to 0 where `α̂ₖ` is at or beyond a bound of `[lowerₖ, upperₖ]` and the rate points outward |
//!
//! `α₀` is the nominal `α` the estimate starts from. How each changes the Lyapunov
//! argument is in `docs/model.md`.

use serde::{Deserialize, Serialize};

/// `robust = { kind = …, … }` of an `apbc` controller, its projection bounds `B` one number
/// per adapted parameter (`Vec<f64>`, what the controllers run with), or in a URDF scenario
/// a [`crate::PerName`] by parameter name (`"<body>.<parameter>"`, `"*"` for the rest),
/// resolved to numbers when the scenario loads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
#[non_exhaustive]
pub enum Robust<B = Vec<f64>> {
    /// `kind = "sigma"`: σ-modification (leakage towards `α₀` and 0).
    Sigma {
        /// Leakage `σ` (1/s per unit gain, ≥ 0).
        sigma: f64,
    },
    /// `kind = "e-mod"`: e-modification (leakage `σ ‖s‖`).
    EMod {
        /// Leakage factor `σ` (≥ 0).
        sigma: f64,
    },
    /// `kind = "dead-zone"`: no adaptation while `‖s‖ ≤ width`.
    DeadZone {
        /// Width of the dead zone on `‖s‖` (rad/s, > 0).
        width: f64,
    },
    /// `kind = "projection"`: `α̂` kept in the box `[lower, upper]` (one entry per
    /// adapted parameter).
    Projection {
        /// Lower bounds of `α̂`.
        lower: B,
        /// Upper bounds of `α̂`.
        upper: B,
    },
}

/// A robust-adaptation setting outside its allowed range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RobustError {
    /// One number outside its allowed range.
    #[error("`{key}` = {value} is not allowed: expected {allowed}")]
    OutOfRange {
        /// The key under `robust`, with its index.
        key: String,
        /// The value given.
        value: f64,
        /// The allowed range.
        allowed: String,
    },
    /// A bound list of the wrong length.
    #[error("`{key}` has {entries} entries; the model needs {needed} (one per parameter)")]
    Length {
        /// The key under `robust`.
        key: String,
        /// How many entries it has.
        entries: usize,
        /// How many the model needs.
        needed: usize,
    },
}

impl<B> Robust<B> {
    /// The `kind` as written in scenario files.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Sigma { .. } => "sigma",
            Self::EMod { .. } => "e-mod",
            Self::DeadZone { .. } => "dead-zone",
            Self::Projection { .. } => "projection",
        }
    }
}

impl Robust {
    /// Checks the numbers for a model with `n_alpha` parameters whose estimate starts at
    /// `alpha0`, in runs that stop when an error or rate exceeds `bound`: `σ ≥ 0`;
    /// `0 < width <` `bound` (a wider dead zone never adapts); a non-empty box
    /// (`lower ≤ upper`) that holds `α₀`.
    pub fn validate(&self, alpha0: &[f64], bound: f64) -> Result<(), RobustError> {
        let out = |key: String, value: f64, allowed: String| Err(RobustError::OutOfRange { key, value, allowed });
        match self {
            Self::Sigma { sigma } | Self::EMod { sigma } => {
                if !(sigma.is_finite() && *sigma >= 0.0) {
                    return out("sigma".into(), *sigma, "a finite number >= 0".into());
                }
            }
            Self::DeadZone { width } => {
                if !(width.is_finite() && *width > 0.0 && *width < bound) {
                    return out(
                        "width".into(),
                        *width,
                        format!(
                            "a number > 0 and below simulation.divergence_bound = {bound} (no error of a run is wider; \
                             a wider dead zone never adapts)"
                        ),
                    );
                }
            }
            Self::Projection { lower, upper } => {
                let n = alpha0.len();
                for (key, v) in [("lower", lower), ("upper", upper)] {
                    if v.len() != n {
                        return Err(RobustError::Length {
                            key: key.into(),
                            entries: v.len(),
                            needed: n,
                        });
                    }
                    for (k, x) in v.iter().enumerate() {
                        if !x.is_finite() {
                            return out(format!("{key}[{k}]"), *x, "a finite number".into());
                        }
                    }
                }
                for k in 0..n {
                    if lower[k] > upper[k] {
                        return out(
                            format!("upper[{k}]"),
                            upper[k],
                            format!("at least lower[{k}] = {} (the box would be empty)", lower[k]),
                        );
                    }
                    if !(lower[k]..=upper[k]).contains(&alpha0[k]) {
                        return out(
                            format!("lower[{k}]"),
                            lower[k],
                            format!(
                                "a box [lower[{k}], upper[{k}]] that holds the nominal value {} the estimate starts from",
                                alpha0[k]
                            ),
                        );
                    }
                }
            }
        }
        Ok(())
    }
}
