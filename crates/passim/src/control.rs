//! Controllers: the four control laws written once over [`crate::RobotModel`]
//! ([`laws`]) and the controllers built on them ([`crate::Pid`], [`crate::PassivityBased`],
//! [`crate::AdaptivePassivity`], [`crate::ComputedTorque`] for the paper's models,
//! [`crate::DynController`] for any robot); the robust modifications of the adaptive law
//! ([`Robust`]); the RBF network of the neural controllers ([`RbfNetwork`]); the
//! task-space laws ([`task_pbc`], [`task_apbc`], [`task_kinematic`]).

pub(crate) mod controller;
pub mod laws;
pub(crate) mod neural;
pub(crate) mod orientation;
pub(crate) mod paper_task;
pub(crate) mod rbf;
pub(crate) mod resolved_rate;
pub(crate) mod robust;
pub(crate) mod sampled;
pub(crate) mod task;

pub use controller::{ControlInput, Diagnostics, GainError, MAX_CONTROLLER_STATES};
pub use neural::{AdaptiveNeural, Neural};
pub use orientation::{left_jacobian_inverse, rotation_error, rotation_log, rpy_rotation, OrientationTask};
pub use paper_task::{PaperTaskApbc, PaperTaskPbc};
pub use rbf::{
    reference_ranges, weight_norm, NetworkInput, NetworkRobust, Placement, RbfError, RbfInput, RbfNetwork, RbfSpec,
    ReferenceRange, MAX_RBF_CENTRES,
};
pub use resolved_rate::{task_kinematic, KinematicPd};
pub use robust::{Robust, RobustError};
pub use task::{task_apbc, task_pbc, task_sliding, TaskBuffers, TaskGains, TASK_DIFFERENCE_STEP};
