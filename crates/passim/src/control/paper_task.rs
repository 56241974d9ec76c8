//! The task-space controllers of a paper scenario (`[model] name = "paper"` or `"rigid"`):
//! `controller = { type = "task-pbc", … }` and `{ type = "task-apbc", … }` of a `[[run]]`,
//! with the gains by coordinate `[θr, θl, θ1, θ2]` as the paper's controllers have them.
//! They run on the general loop, as the neural controllers do ([`crate::Controller::general`]):
//! the law is [`crate::task_pbc`] / [`crate::task_apbc`] on the closed-form model's frames
//! (`docs/task-space.md`).

use serde::{Deserialize, Serialize};

use crate::{AdaptivePassivity, GainError, PassivityBased, TaskSection};

/// `type = "task-pbc"` of a paper scenario: task-space Slotine–Li PBC of `[task]`'s frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperTaskPbc {
    /// `Λ` (1/s) of `ẋ_r = ẋ_d − Λ e_x`.
    pub lambda: f64,
    /// The damping `λ` (m) of the damped least-squares inverse (0: the plain
    /// pseudo-inverse, refused at a singular initial state).
    pub damping: f64,
    /// The null-space `γ` of `v_0 = v_d − γ (η − η_d)`.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub gamma: [f64; 4],
    /// Damping `kd1`.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub kd1: [f64; 4],
    /// The scenario's `[task]`, attached when the scenario is read
    /// ([`crate::Scenario::from_toml`]); without it the run cannot start.
    #[serde(skip)]
    pub task: Option<TaskSection>,
}

impl PaperTaskPbc {
    /// Checks `lambda > 0`, `damping ≥ 0` (finite) and `γ, kd1 > 0`.
    pub fn validate(&self) -> Result<(), GainError> {
        task_gains(self.lambda, self.damping)?;
        PassivityBased {
            gamma: self.gamma,
            kd1: self.kd1,
        }
        .validate()
    }
}

/// `type = "task-apbc"` of a paper scenario: task-space adaptive PBC of `[task]`'s frame,
/// the adaptive law of `type = "apbc"` (its keys, `robust` included) with the task gains
/// of `task-pbc`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperTaskApbc {
    /// `Λ` (1/s) of `ẋ_r = ẋ_d − Λ e_x`.
    pub lambda: f64,
    /// The damping `λ` (m) of the damped least-squares inverse.
    pub damping: f64,
    /// The null-space `γ`.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub gamma: [f64; 4],
    /// Damping `kd1`.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub kd1: [f64; 4],
    /// Adaptation gains `Γ_α` (diagonal), one per entry of `α` the model uses.
    #[serde(deserialize_with = "crate::study::paper_names::per_parameter")]
    pub gamma_alpha: Vec<f64>,
    /// Disturbance-estimate gains `Γ_d` (diagonal).
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub gamma_d: [f64; 4],
    /// Adapt `α̂`.
    #[serde(default = "yes")]
    pub adapt_parameters: bool,
    /// Adapt `τ̂_p`.
    #[serde(default = "yes")]
    pub adapt_disturbance: bool,
    /// Robust modification of the adaptive law, as `apbc`'s (none: the pure integrators).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::study::paper_names::robust"
    )]
    pub robust: Option<crate::Robust>,
    /// The scenario's `[task]` (as [`PaperTaskPbc::task`]).
    #[serde(skip)]
    pub task: Option<TaskSection>,
}

fn yes() -> bool {
    true
}

impl PaperTaskApbc {
    /// The checks of [`PaperTaskPbc::validate`] and [`AdaptivePassivity::validate`].
    pub fn validate(&self, n_alpha: usize) -> Result<(), GainError> {
        task_gains(self.lambda, self.damping)?;
        AdaptivePassivity {
            gamma: self.gamma,
            kd1: self.kd1,
            gamma_alpha: self.gamma_alpha.clone(),
            gamma_d: self.gamma_d,
            adapt_parameters: self.adapt_parameters,
            adapt_disturbance: self.adapt_disturbance,
            robust: None,
        }
        .validate(n_alpha)
    }
}

fn task_gains(lambda: f64, damping: f64) -> Result<(), GainError> {
    if !(lambda.is_finite() && lambda > 0.0) {
        return Err(GainError::OutOfRange {
            key: "lambda".into(),
            value: lambda,
            allowed: "a finite number > 0",
        });
    }
    if !(damping.is_finite() && damping >= 0.0) {
        return Err(GainError::OutOfRange {
            key: "damping".into(),
            value: damping,
            allowed: "a finite number ≥ 0",
        });
    }
    Ok(())
}

/// The task of a paper task-space controller: the frame and reference of `task` (the
/// empty frame, which the general loop refuses, when none is attached).
pub(crate) fn gains(task: Option<&TaskSection>, lambda: f64, damping: f64) -> crate::TaskGains {
    let task = task.cloned().unwrap_or_default();
    crate::TaskGains {
        frame: task.frame,
        reference: task.reference,
        lambda,
        damping,
        // Orientation tasks are built for URDF robots only (a paper scenario with one is
        // refused when read).
        orientation: None,
    }
}
