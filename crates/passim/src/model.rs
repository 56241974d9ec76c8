//! The robots: the model as data, the algorithms as functions over it.
//!
//! - The paper's two closed-form models, `paper` and `rigid` ([`crate::MobileManipulator`],
//!   `closed_form.rs`, `generated.rs`, the parameters in `params.rs`);
//! - robots read from a URDF file ([`crate::UrdfRobot`]): the parser ([`urdf`], with the
//!   XML pass before it, [`prescan`]), the kinematic tree ([`tree`]), spatial algebra
//!   ([`spatial`]), CRBA, RNEA and the regressor ([`multibody`]), the no-slip reduction
//!   (`reduced.rs`), and `passim check` ([`lint`]);
//! - the one interface the controllers and the loop see, [`crate::RobotModel`], and the
//!   frames of task-space control ([`Frames`]).
//!

pub(crate) mod closed_form;
pub(crate) mod dynamics;
pub(crate) mod error;
pub(crate) mod frames;
pub(crate) mod generated;
pub mod lint;
pub mod multibody;
pub(crate) mod params;
pub mod prescan;
pub(crate) mod reduced;
pub(crate) mod skeleton;
pub mod spatial;
pub mod tree;
mod tree_skeleton;
pub(crate) mod trig;
pub mod urdf;

pub(crate) use closed_form::{solve_spd, GeometryInverses, MobileManipulator, ModelKind, Vector4, Vector5};
pub use closed_form::{
    ArmTrig, FullDynamics, Matrix4, Matrix5, Matrix5x4, ReducedDynamics, Regressor, MIN_PIVOT_RATIO,
};
pub use dynamics::UrdfModelWorkspace;
pub use frames::{FrameKinematics, FrameWorkspace, Frames, CLOSED_FORM_FRAMES};
pub use params::{parameter_range, Alpha, Geometry, ALPHA_NAMES, N_ALPHA, PARAMETER_NAMES};
pub use reduced::{JointLimits, Reduced, UrdfWorkspace, WheelGeometry};
pub use skeleton::{BodyKind, Polyline, Skeleton, StickFigure};
