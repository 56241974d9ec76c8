//! Errors of the model layer.

use thiserror::Error;

/// An error of the model layer: an unknown or non-physical parameter, or a state
/// where the reduced inertia matrix cannot be factorised.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A parameter name that no model knows.
    #[error("unknown parameter `{name}` (known: m_p, m_1, m_2, I_p, I_1, I_2, I_2a, r, D, l1, l2, g)")]
    UnknownParameter {
        /// The name given.
        name: String,
    },
    /// A parameter outside its physical range.
    #[error("parameter `{name}` = {value} is not allowed: expected {allowed}")]
    InvalidParameter {
        /// The parameter's name.
        name: String,
        /// The value given.
        value: f64,
        /// The allowed range, as text.
        allowed: &'static str,
    },
    /// A model name that is neither `paper` nor `rigid`.
    #[error("unknown model `{name}` (known: paper, rigid)")]
    UnknownModel {
        /// The name given.
        name: String,
    },
    /// The reduced inertia matrix `D` is not (numerically) positive definite.
    #[error("reduced inertia matrix D is singular or not positive definite (reciprocal condition estimate {rcond:e})")]
    SingularInertia {
        /// Ratio of the smallest to the largest Cholesky pivot squared.
        rcond: f64,
    },
    /// A configuration with the wrong number of coordinates.
    #[error("configuration has {got} coordinates; the model needs {expected}")]
    ConfigurationLength {
        /// How many the model needs.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// A rate vector with the wrong number of entries.
    #[error("rates have {got} entries; the model needs {expected}")]
    RatesLength {
        /// How many the model needs.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// A frame name that is no frame of the robot.
    #[error("unknown frame `{name}` (frames: {known})")]
    UnknownFrame {
        /// The name given.
        name: String,
        /// The first few frames the robot has, as text.
        known: String,
    },
    /// Task-space control on a model without frame kinematics
    /// ([`crate::RobotModel::task_frame`] `None`), or without the task buffers.
    #[error("this model has no frame kinematics for task-space control")]
    NoFrames,
}
