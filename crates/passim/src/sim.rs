//! Simulation: the closed loop ([`simulate`]), its integrators ([`integrate`]) and the
//! time-dependent inputs it is driven by (references, disturbances, perturbations).

pub(crate) mod inputs;
pub mod integrate;
pub(crate) mod lanes;
pub(crate) mod reference;
pub(crate) mod signal;
pub(crate) mod simulate;
pub(crate) mod time_inputs;
