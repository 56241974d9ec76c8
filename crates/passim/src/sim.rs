//! Simulation: the closed loop (`simulate.rs` for the paper's models, fixed-size;
//! `general.rs` for any robot behind the model interface), its integrators ([`integrate`]) and the
//! time-dependent inputs it is driven by (references, disturbances, perturbations).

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
