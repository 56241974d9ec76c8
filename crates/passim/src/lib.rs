//! Modelling, simulation and control of **nonholonomic mobile manipulators**: a
//! differential-drive base that cannot slip sideways, carrying a two-joint arm, driven by
//! wheel and joint torques.
//!
//! # The problem
//!
//! The robot's coordinates are `q = [x, y, θ, θ1, θ2]` (axle midpoint, heading, arm
//! joints). The no-slip constraint leaves four independent rates `v = [ωr, ωl, ω1, ω2]`
//! (wheel and joint rates), `q̇ = S(q) v`, and the reduced dynamics
//!
//! ```text
//! D(q, α) v̇ + F(q, v, α) v + N(q, α) = τ + τ_dist(t)
//! ```
//!
//! with `D` symmetric positive definite, `D − 2F` skew-symmetric, the torques
//! `τ = [τr, τl, τ1, τ2]`, and the inertial parameters
//! `α = [m_p, m_1, m_2, I_p, I_1, I_2, I_2a]` entering linearly through a regressor:
//! `D v̇_r + F v_r + N = Y(q, v, v_r, v̇_r) α`. Two models are built in
//! ([`ModelKind::Paper`], the energies of the paper *"Passivity-Based Tracking Control of
//! a Mobile Manipulator Robot"* as written, and [`ModelKind::Rigid`], a consistent
//! rigid-body model); [`MobileManipulator`] evaluates `M`, `C`, `G`, `S`, `D`, `F`, `N`
//! and `Y` in fixed-size matrices without allocating.
//!
//! The task is to make the reduced coordinates `η = [θr, θl, θ1, θ2]` track a reference
//! `η_d(t)` ([`Reference`]) under external torques ([`TorqueDisturbance`]) and
//! time-varying parameters ([`ParameterPerturbation`]). The controllers, all behind the
//! [`Controller`] trait:
//!
//! - [`Pid`]: diagonal PID, no model;
//! - [`PassivityBased`]: Slotine–Li passivity-based control with the nominal model;
//! - [`AdaptivePassivity`]: the same with parameter adaptation through the regressor and
//!   an adaptive disturbance estimate;
//! - [`ComputedTorque`]: inverse dynamics with the nominal model.
//!
//! [`Simulation`] integrates the closed loop (RK4, optionally with a zero-order-hold
//! controller, or adaptive Dormand–Prince 5(4), see [`sim::integrate`]) and sends every
//! output [`Record`] and every integration step to an [`Observer`]; [`MetricsObserver`]
//! computes RMS and maximum errors over time windows from the steps. A [`Scenario`] (a TOML
//! file) holds every number of a study; a [`Sweep`] varies them for Monte-Carlo studies.
//! A robot read from a URDF file ([`UrdfRobot`]) has the same interface ([`RobotModel`]),
//! its own closed loop ([`DynSimulation`]), scenarios ([`UrdfScenario`]) and controllers
//! ([`DynController`]).
//!
//! # Where things are
//!
//! The crate root holds the forty names most programs start from (and [`prelude`] the
//! traits and types to import at once). Every other public item has exactly one path, in
//! the module of its layer; the source folders are the same layers:
//!
//! - [`model`] (`model/`): the robots. The paper's closed-form models (`closed_form.rs`,
//!   `generated.rs`, `params.rs`), URDF robots ([`model::urdf`], [`model::tree`],
//!   [`model::spatial`], [`model::multibody`], `reduced.rs`; the XML pass before parsing,
//!   [`model::prescan`]; `passim check`, [`model::lint`]), and the one interface over both
//!   ([`RobotModel`]);
//! - [`control`] (`control/`): the control laws written once ([`control::laws`]), the
//!   controllers and the robust modifications of the adaptive law ([`control::Robust`]);
//! - [`sim`] (`sim/`): the closed loop, its integrators ([`sim::integrate`]), its time
//!   inputs, and the robot as it really is: [`sim::Actuators`], [`sim::Friction`],
//!   [`sim::Sensors`];
//! - [`study`] (`study/`): scenarios, sweeps, metrics, the drift of adaptive estimates
//!   ([`study::DriftObserver`]) and the CSV table ([`study::table`]).
//!
//! # Example
//!
//! ```
//! use passim::{MetricsObserver, MobileManipulator, ModelKind, Parameters, Vector4, Vector5};
//!
//! // The reduced dynamics at one state.
//! let p = Parameters::default();
//! let robot = MobileManipulator::new(ModelKind::Rigid, p.geometry());
//! let q = Vector5::new(0.0, 0.0, 0.3, 0.2, 0.4);
//! let v = Vector4::new(1.0, -0.5, 0.2, 0.1);
//! let dynamics = robot.reduced(&q, &v, &p.alpha());
//! assert!((dynamics.d - dynamics.d.transpose()).norm() < 1e-12);
//!
//! // A scenario's run, with its metrics.
//! let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.toml")).unwrap();
//! let mut study = passim::Scenario::from_toml(&text, "paper.toml").unwrap();
//! study.simulation.horizon = 10.0;
//! let mut metrics = MetricsObserver::new(&study.metrics.windows);
//! let outcome = study.simulate(study.run_index("apbc-nominal").unwrap(), &mut metrics);
//! assert_eq!(outcome.status, passim::Status::Completed);
//! let late = &metrics.stats()[1]; // the window [5, 10) s
//! assert!(late.rms.iter().all(|e| *e < 1e-3));
//! ```
//!
//! The repository's `README.md` shows the command-line tool built on this crate, and
//! `docs/model.md` writes both models out equation by equation.

pub mod control;
pub mod model;
pub mod prelude;
pub mod sim;
pub mod study;

// The crate root: the forty names most programs start from. Every other public item has
// one path, in its layer (`passim::model::Alpha`, `passim::sim::Harmonic`, …).
pub use control::controller::{AdaptivePassivity, AnyController, ComputedTorque, Controller, PassivityBased, Pid};
pub use control::sampled::SampledController;
pub use model::closed_form::{MobileManipulator, ModelKind, Vector4, Vector5};
pub use model::dynamics::RobotModel;
pub use model::error::ModelError;
pub use model::params::Parameters;
pub use model::reduced::UrdfRobot;
pub use sim::general::{DynController, DynObserver, DynRecord, DynSimulation};
pub use sim::inputs::{ParameterPerturbation, TorqueDisturbance};
pub use sim::lanes::LaneWidth;
pub use sim::reference::Reference;
pub use sim::simulate::{
    InitialState, Method, Observer, Outcome, Plant, Record, Simulation, SimulationSettings, Status,
};
pub use study::metrics::{MetricsObserver, Window};
pub use study::scenario::{Scenario, ScenarioError};
pub use study::sweep::{Sweep, SweepError, SweepPlan};
pub use study::urdf_scenario::UrdfScenario;

// Inside the crate every item is also reachable at the root, as it was before the layers
// became public, so that the modules name what they use in one short path.
pub(crate) use control::*;
pub(crate) use model::trig::sin_cos;
pub(crate) use model::urdf::{UrdfError, UrdfOptions};
pub(crate) use model::*;
pub(crate) use sim::*;
pub(crate) use study::*;

/// Re-export of the linear algebra crate used in every signature.
pub use nalgebra;

/// The README's Rust example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctest;

/// Test helpers and internals are not public API:
///
/// ```compile_fail
/// let _ = passim::solve_spd;
/// ```
/// ```compile_fail
/// let _ = passim::quantize;
/// ```
/// ```compile_fail
/// let _ = passim::sim::quantize;
/// ```
/// ```compile_fail
/// let _ = passim::standard_normal;
/// ```
/// ```compile_fail
/// let _ = passim::STATE_DIM;
/// ```
/// ```compile_fail
/// let _ = passim::sim::STATE_DIM;
/// ```
///
/// An item outside the root's forty has one path, in its layer:
///
/// ```compile_fail
/// let _ = passim::Alpha::zeros();
/// ```
/// ```
/// let _ = passim::model::Alpha::zeros();
/// ```
/// ```compile_fail
/// let _ = passim::is_multiple;
/// ```
/// ```compile_fail
/// let _ = passim::get_path;
/// ```
/// ```compile_fail
/// let _ = passim::set_path;
/// ```
/// ```compile_fail
/// use passim::test_models::HarmonicOscillator;
/// ```
#[cfg(doctest)]
pub struct NotPublic;
