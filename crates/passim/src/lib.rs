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
//! controller, or adaptive Dormand–Prince 5(4), see [`integrate`]) and sends every output
//! [`Record`] and every integration step to an [`Observer`]; [`MetricsObserver`] computes
//! RMS and maximum errors over time windows from the steps. A [`Scenario`] (a TOML file)
//! holds every number of a study; a [`Sweep`] varies them for Monte-Carlo studies.
//!
//! # Where things are
//!
//! The source folders are the layers, each in one place:
//!
//! - `model/`: the robots. The paper's closed-form models (`model.rs`, `generated.rs`,
//!   `params.rs`), URDF robots (`urdf.rs`, `tree.rs`, `spatial.rs`, `multibody.rs`,
//!   `reduced.rs`; the XML pass before parsing, `prescan.rs`; `passim check`, `lint.rs`),
//!   and the one interface over both ([`dynamics::RobotModel`]);
//! - `control/`: the control laws written once ([`laws`]), the controllers and the robust
//!   modifications of the adaptive law ([`Robust`]);
//! - `sim/`: the closed loop, its integrators ([`integrate`]), its time inputs, and the robot
//!   as it really is: [`Actuators`], [`Friction`], [`Sensors`];
//! - `study/`: scenarios, sweeps, metrics, the drift of adaptive estimates ([`DriftObserver`])
//!   and the CSV table ([`table`]).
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

mod control;
mod model;
mod sim;
mod study;

pub use control::laws;
pub use control::sampled::SampledController;
pub use sim::integrate;
pub use study::table;

pub use control::controller::{
    AdaptivePassivity, AnyController, ComputedTorque, ControlInput, Controller, Diagnostics, GainError, PassivityBased,
    Pid, MAX_CONTROLLER_STATES,
};
pub use control::neural::{AdaptiveNeural, Neural};
pub use control::orientation::{left_jacobian_inverse, rotation_error, rotation_log, rpy_rotation, OrientationTask};
pub use control::paper_task::{PaperTaskApbc, PaperTaskPbc};
pub use control::rbf::{
    reference_ranges, weight_norm, NetworkInput, NetworkRobust, Placement, RbfError, RbfInput, RbfNetwork, RbfSpec,
    ReferenceRange, MAX_RBF_CENTRES,
};
pub use control::resolved_rate::{task_kinematic, KinematicPd};
pub use control::robust::{Robust, RobustError};
pub use control::task::{task_apbc, task_pbc, task_sliding, TaskBuffers, TaskGains, TASK_DIFFERENCE_STEP};
pub use model::dynamics::{RobotModel, UrdfModelWorkspace};
pub use model::error::ModelError;
pub use model::frames::{FrameKinematics, FrameWorkspace, Frames, CLOSED_FORM_FRAMES};
pub use model::params::{parameter_range, Alpha, Geometry, Parameters, ALPHA_NAMES, N_ALPHA, PARAMETER_NAMES};
pub use model::reduced::{JointLimits, Reduced, UrdfRobot, UrdfWorkspace, WheelGeometry};
pub use model::skeleton::{BodyKind, Polyline, Skeleton, StickFigure};
pub(crate) use model::solve_spd;
pub use model::urdf::{UrdfError, UrdfOptions};
pub use model::{dynamics, frames, lint, multibody, prescan, reduced, spatial, tree, urdf};
pub use model::{
    ArmTrig, FullDynamics, Matrix4, Matrix5, Matrix5x4, MobileManipulator, ModelKind, ReducedDynamics, Regressor,
    Vector4, Vector5, MIN_PIVOT_RATIO,
};
pub use sim::actuators::{Actuators, SaturationObserver};
pub use sim::friction::Friction;
pub use sim::general::{
    AlphaPerturbation, DynController, DynInitial, DynObserver, DynPlant, DynRecord, DynReference, DynSimulation,
    DynStepPoint, JointDisturbance, LoopError, ParameterStep,
};
pub use sim::inputs::{ParameterPerturbation, TorqueDisturbance};
pub use sim::reference::{BaseReference, Reference, ReferenceSample};
pub use sim::sensors::{quantize, standard_normal, SensorState, Sensors};
pub use sim::signal::{Harmonic, Signal, Wave};
pub use sim::simulate::{
    Bounded, DivergenceReason, InitialState, Method, Observer, Outcome, Plant, Record, Simulation, SimulationSettings,
    State, Status, StepPoint, STATE_DIM,
};
pub use sim::stops::JointStops;
pub use sim::task_reference::{
    CircleReference, HarmonicReference, LineReference, TaskReference, TaskReferenceError, TaskSample, WaypointReference,
};
pub use study::drift::DriftObserver;
pub use study::joint_limits::{JointLimitObserver, LimitKind, LimitViolation, LimitedQuantity};
pub use study::limits_section::{LimitsSection, DEFAULT_STOP_DAMPING, DEFAULT_STOP_STIFFNESS};
pub use study::metrics::{DynMetricsObserver, DynWindowStats, MetricsObserver, Window, WindowStats};
pub use study::realism::{
    stiff_friction, ActuatorSection, CoordinateEntry, FrictionSection, PerCoordinate, SensorSection,
    RK4_REAL_STABILITY_BOUND,
};
pub use study::scenario::{
    FigureKind, FigureSpec, InitialSection, IntegratorName, MetricsSection, ModelSection, PlantSection, ReportSection,
    RunSpec, Scenario, ScenarioError, SimulationSection, FIGURE_EXTENSIONS,
};
pub use study::settling::{Settling, SettlingObserver};
pub use study::starter::{
    relative_path, starter_scenario, StarterError, StarterOptions, STARTER_OUTPUT_INTERVAL, STARTER_STEPS,
};
pub use study::stiffness::{closed_loop_modes, stiff_gain_warnings, StiffMode, HELD_REAL_STABILITY_BOUND};
pub use study::sweep::{
    Distribution, SplitMix64, Sweep, SweepBase, SweepError, SweepLayout, SweepPlan, SweepScenario, Vary, DRIFT_COLUMNS,
    MAX_SWEEP_SAMPLES,
};
pub use study::sweep_run::SweepRow;
pub use study::task_kinematic::UrdfTaskKinematic;
pub use study::task_orientation::{OrientationSpec, ROTATION_TOLERANCE};
pub use study::task_scenario::{TaskSection, UrdfTaskApbc, UrdfTaskPbc, REACH_SAMPLES, SINGULAR_TOLERANCE};
pub use study::urdf_scenario::{
    urdf_hash, Payload, PerName, UrdfApbc, UrdfComputedTorque, UrdfControllerSpec, UrdfDisturbanceSection,
    UrdfInitialSection, UrdfModelSection, UrdfPbc, UrdfPerturbationSection, UrdfPid, UrdfPlantSection,
    UrdfReferenceSection, UrdfReportSection, UrdfRunSpec, UrdfScenario, UrdfScenarioFile,
};

pub(crate) use model::trig::sin_cos;
pub use sim::lanes::{batchable, simulate_runs, unbatched_keys, LaneWidth, LaneWidthError};
pub use sim::time_inputs::{TimeInputs, TimeSample, TooManyHarmonics, MAX_HARMONICS};

/// Re-export of the linear algebra crate used in every signature.
pub use nalgebra;

/// The README's Rust example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctest;

/// Test helpers are not public API:
///
/// ```compile_fail
/// let _ = passim::solve_spd;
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
