//! The neural controllers of the paper's scenarios: `type = "apbc-rbf"` (the adaptive
//! passivity-based controller plus an RBF network, [`AdaptiveNeural`]) and `type = "rbf"`
//! (the network alone, [`Neural`]). Their gains are those of [`crate::AdaptivePassivity`]
//! and [`crate::PassivityBased`]; the network is [`crate::RbfSpec`].
//!
//! The network's weights outnumber the fixed-size loop's controller states
//! ([`crate::MAX_CONTROLLER_STATES`]), so these controllers run on the general loop
//! ([`crate::DynSimulation`]): [`crate::Simulation::run`] hands them there, with the same
//! plant, reference, settings and records (see [`crate::Controller::general`]).

use serde::{Deserialize, Serialize};

use crate::control::controller::{AdaptivePassivity, GainError, PassivityBased};
use crate::RbfSpec;

/// `type = "apbc-rbf"`: `τ = Y α̂ + Ŵᵀ φ(x) − kd1 s − τ̂_p`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveNeural {
    /// `γ` of `s = ė + γ e`.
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
    /// Robust modification of the `α̂`, `τ̂_p` law (none: the pure integrators).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::study::paper_names::robust"
    )]
    pub robust: Option<crate::Robust>,
    /// The network.
    #[serde(default)]
    pub network: RbfSpec,
}

fn yes() -> bool {
    true
}

impl AdaptiveNeural {
    /// The gains of [`AdaptivePassivity::validate`] (the network is checked by
    /// [`RbfSpec::validate`]).
    pub fn validate(&self, n_alpha: usize) -> Result<(), GainError> {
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

/// `type = "rbf"`: `τ = Ŵᵀ φ(x) − kd1 s`, without a model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Neural {
    /// `γ` of `s = ė + γ e`.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub gamma: [f64; 4],
    /// Damping `kd1`.
    #[serde(deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub kd1: [f64; 4],
    /// The network.
    #[serde(default)]
    pub network: RbfSpec,
}

impl Neural {
    /// Checks `γ, kd1 > 0`.
    pub fn validate(&self) -> Result<(), GainError> {
        PassivityBased {
            gamma: self.gamma,
            kd1: self.kd1,
        }
        .validate()
    }
}
