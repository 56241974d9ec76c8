//! Studies: scenario files ([`crate::Scenario`] for the paper's models,
//! [`crate::UrdfScenario`] for URDF robots), sweeps ([`crate::Sweep`],
//! [`crate::SweepPlan`]), and the observers that turn a run into numbers (metrics,
//! settling times, drift, joint limits, the CSV table).

pub(crate) mod drift;
pub(crate) mod joint_limits;
pub(crate) mod limits_section;
pub(crate) mod metrics;
pub(crate) mod paper_names;
pub(crate) mod payload;
pub(crate) mod realism;
pub(crate) mod report_section;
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

pub use drift::{AdaptedDrift, DriftObserver};
pub use joint_limits::{JointLimitObserver, LimitKind, LimitViolation, LimitedQuantity};
pub use limits_section::{LimitsSection, DEFAULT_STOP_DAMPING, DEFAULT_STOP_STIFFNESS};
pub use metrics::{DynMetricsObserver, WindowStats};
pub use payload::{Payload, CLOSED_FORM_LINKS};
pub use realism::{
    stiff_friction, ActuatorSection, CoordinateEntry, FrictionSection, PerCoordinate, SensorSection,
    RK4_REAL_STABILITY_BOUND,
};
pub use report_section::{PaperClaims, PayloadClaim, ReportSection};
pub use scenario::{
    check_figures, FigureKind, FigureSpec, InitialSection, IntegratorName, MetricsSection, ModelSection, PlantSection,
    RunSpec, SimulationSection, FIGURE_EXTENSIONS,
};
pub use settling::{Settling, SettlingObserver};
pub use starter::{
    relative_path, starter_scenario, StarterError, StarterOptions, STARTER_OUTPUT_INTERVAL, STARTER_STEPS,
};
pub use stiffness::{closed_loop_modes, stiff_gain_warnings, StiffMode, HELD_REAL_STABILITY_BOUND};
pub use sweep::{
    Distribution, SplitMix64, SweepBase, SweepLayout, SweepScenario, Vary, DRIFT_COLUMNS, MAX_SWEEP_SAMPLES,
};
pub use sweep_run::SweepRow;
pub use task_kinematic::UrdfTaskKinematic;
pub use task_orientation::{OrientationSpec, ROTATION_TOLERANCE};
pub use task_scenario::{TaskSection, UrdfTaskApbc, UrdfTaskPbc, REACH_SAMPLES, SINGULAR_TOLERANCE};
pub use urdf_scenario::{
    urdf_hash, PerName, UrdfApbc, UrdfApbcRbf, UrdfComputedTorque, UrdfControllerSpec, UrdfDisturbanceSection,
    UrdfInitialSection, UrdfModelSection, UrdfPbc, UrdfPerturbationSection, UrdfPid, UrdfPlantSection, UrdfRbf,
    UrdfReferenceSection, UrdfRunSpec, UrdfScenarioFile,
};
