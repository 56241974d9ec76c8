//! Studies: scenario files, sweeps, and the observers that turn a run into numbers
//! (metrics, settling times, the CSV table).

pub(crate) mod drift;
pub(crate) mod joint_limits;
pub(crate) mod limits_section;
pub(crate) mod metrics;
pub(crate) mod paper_names;
pub(crate) mod realism;
pub(crate) mod scenario;
pub(crate) mod settling;
pub(crate) mod starter;
pub(crate) mod stiffness;
pub(crate) mod sweep;
pub(crate) mod sweep_run;
pub mod table;
pub(crate) mod task_kinematic;
pub(crate) mod task_orientation;
pub(crate) mod task_scenario;
pub(crate) mod urdf_scenario;
