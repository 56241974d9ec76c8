//! The traits and types most programs need, in one import:
//!
//! ```
//! use passim::prelude::*;
//!
//! let p = Parameters::default();
//! let robot = MobileManipulator::new(ModelKind::Rigid, p.geometry());
//! let d = robot.reduced(&Vector5::zeros(), &Vector4::zeros(), &p.alpha()).d;
//! assert!(d.cholesky().is_some());
//! ```

pub use crate::model::Frames;
pub use crate::{
    Controller, DynObserver, DynSimulation, MetricsObserver, MobileManipulator, ModelKind, Observer, Outcome,
    Parameters, Record, RobotModel, Scenario, Simulation, SimulationSettings, Status, UrdfRobot, UrdfScenario, Vector4,
    Vector5,
};
