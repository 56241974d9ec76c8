//! Controllers: the four control laws written once over [`crate::RobotModel`]
//! ([`laws`]) and the paper's controllers built on them ([`controller`]); the RBF network
//! of the neural controllers ([`rbf`]); the task-space laws ([`task`]).

pub(crate) mod controller;
pub mod laws;
pub(crate) mod neural;
pub mod orientation;
pub(crate) mod paper_task;
pub(crate) mod rbf;
pub mod resolved_rate;
pub(crate) mod robust;
pub(crate) mod sampled;
pub mod task;
