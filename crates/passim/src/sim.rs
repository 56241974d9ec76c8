//! Simulation: the closed loop (`simulate.rs`, [`crate::Simulation`], for the paper's
//! models, fixed-size; `general.rs`, [`crate::DynSimulation`], for any robot behind
//! [`crate::RobotModel`]), its integrators ([`integrate`]), the batched lane kernel of the
//! paper's models ([`simulate_runs`]), the time-dependent inputs it is driven by
//! (references, disturbances, perturbations) and the robot as it really is: [`Actuators`],
//! [`Friction`], [`Sensors`], [`JointStops`].

pub(crate) mod actuators;
pub(crate) mod friction;
pub(crate) mod general;
pub(crate) mod inputs;
pub mod integrate;
pub(crate) mod lanes;
pub(crate) mod on_general;
pub(crate) mod reference;
pub(crate) mod sensors;
pub(crate) mod signal;
pub(crate) mod simulate;
pub(crate) mod stops;
pub(crate) mod task_reference;
pub(crate) mod time_inputs;

pub use actuators::{Actuators, SaturationObserver};
pub use friction::Friction;
pub use general::{
    AlphaPerturbation, DynInitial, DynPlant, DynReference, DynStepPoint, JointDisturbance, LoopError, ParameterStep,
};
pub use lanes::{batchable, simulate_runs, unbatched_keys, LaneWidthError};
pub use reference::{BaseReference, ReferenceSample};
pub use sensors::{SensorState, Sensors};
pub use signal::{Harmonic, Signal, Wave};
pub use simulate::{Bounded, DivergenceReason, State, StepPoint};
pub use stops::JointStops;
pub use task_reference::{
    CircleReference, HarmonicReference, LineReference, TaskReference, TaskReferenceError, TaskSample, WaypointReference,
};
pub use time_inputs::{TimeInputs, TimeSample, TooManyHarmonics, MAX_HARMONICS};
