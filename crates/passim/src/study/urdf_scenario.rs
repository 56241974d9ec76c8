//! Scenario files for a robot read from a URDF file: `[model] urdf = "…"`.
//!
//! The same study layout as the paper's scenarios ([`crate::Scenario`]), with every
//! per-coordinate number given **by joint name** and the adaptive controller's parameters
//! chosen **by body**. A per-joint value ([`PerName`]) is written in one of three ways:
//!
//! - a number: the same value for every joint (`kd = 2.0`);
//! - an array in the order of the robot's coordinates (`wheel_right_joint`,
//!   `wheel_left_joint`, then the other movable joints in tree order, as `passim dynamics
//!   --urdf` prints them);
//! - a table keyed by joint name, with `"*"` for every joint not named
//!   (`kp = { "*" = 10.0, torso_lift_joint = 2000.0 }`).
//!
//! Every key is documented in `docs/scenario.md`, section "URDF scenarios";
//! `scenarios/tiago.toml` is a complete, commented example.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::model::spatial::{Inertia, Mat3, Vec3, BODY_PARAM_NAMES, N_BODY_PARAMS};
use crate::sim::integrate::Dopri5Settings;
use crate::study::payload::Payload;
use crate::study::scenario::{
    check_figures, is_multiple, parse_message, IntegratorName, MetricsSection, SimulationSection,
};
use crate::{
    AlphaPerturbation, BaseReference, DynController, DynInitial, DynObserver, DynPlant, DynReference, DynSimulation,
    FigureSpec, Harmonic, JointDisturbance, LoopError, Method, Outcome, ParameterStep, ScenarioError, Signal,
    SimulationSettings, UrdfOptions, UrdfRobot,
};

/// A value per name (joint, or parameter of a body): one number for all, an array in
/// order, or a table by name with `"*"` for the rest (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum PerName {
    /// One value for every name.
    All(f64),
    /// One value per name, in order.
    List(Vec<f64>),
    /// Values by name; `"*"` for every name not given.
    Named(BTreeMap<String, f64>),
}

impl<'de> Deserialize<'de> for PerName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = PerName;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number, an array of numbers (one per name, in order) or a table of numbers by name")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<PerName, E> {
                Ok(PerName::All(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<PerName, E> {
                Ok(PerName::All(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<PerName, E> {
                Ok(PerName::All(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<PerName, A::Error> {
                let mut out = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    out.push(v);
                }
                Ok(PerName::List(out))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<PerName, A::Error> {
                let mut out = BTreeMap::new();
                while let Some((k, v)) = map.next_entry::<String, f64>()? {
                    out.insert(k, v);
                }
                Ok(PerName::Named(out))
            }
        }
        d.deserialize_any(Visitor)
    }
}

impl PerName {
    /// The values for `names`, in order; `default` for names neither given nor covered by
    /// `"*"` (`None`: every name must be covered).
    ///
    /// # Errors
    /// A list of the wrong length, an unknown name, or a name not covered, each naming
    /// `file`, `key` and the allowed names.
    pub fn resolve(
        &self,
        names: &[String],
        file: &str,
        key: &str,
        default: Option<f64>,
    ) -> Result<Vec<f64>, ScenarioError> {
        match self {
            Self::All(v) => Ok(vec![*v; names.len()]),
            Self::List(v) => {
                if v.len() == names.len() {
                    Ok(v.clone())
                } else {
                    Err(ScenarioError::Length {
                        file: file.to_string(),
                        key: key.to_string(),
                        entries: v.len(),
                        needed: names.len(),
                        needed_by: "the robot".to_string(),
                        per: format!("name, in order: {}", names.join(", ")),
                    })
                }
            }
            Self::Named(map) => {
                if let Some(unknown) = map.keys().find(|k| *k != "*" && !names.contains(k)) {
                    return Err(unknown_name(file, &format!("{key}.{unknown}"), unknown, names));
                }
                let rest = map.get("*").copied().or(default);
                names
                    .iter()
                    .map(|n| {
                        map.get(n).copied().or(rest).ok_or_else(|| ScenarioError::Invalid {
                            file: file.to_string(),
                            key: format!("{key}.{n}"),
                            value: "missing".to_string(),
                            allowed: format!("a number for every name (or \"*\" for the rest): {}", names.join(", ")),
                        })
                    })
                    .collect()
            }
        }
    }
}

fn unknown_name(file: &str, key: &str, name: &str, names: &[String]) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.to_string(),
        key: key.to_string(),
        value: format!("`{name}`"),
        allowed: format!("one of {}", names.join(", ")),
    }
}

fn yes() -> bool {
    true
}

/// `[model]` of a URDF scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfModelSection {
    /// The URDF file, relative to the scenario file.
    pub urdf: String,
    /// The wheel joints `[right, left]` (default: found, see `docs/model.md`).
    #[serde(default)]
    pub wheels: Option<[String; 2]>,
    /// Wheel radius (m; default: the wheel centre's height above the root frame).
    #[serde(default)]
    pub wheel_radius: Option<f64>,
    /// Gravitational acceleration (m/s², default 9.81).
    #[serde(default)]
    pub gravity: Option<f64>,
    /// The URDF file's [`urdf_hash`]; when given, a file with other bytes is refused (the
    /// `scenario.toml` of an output directory records it for its copy of the URDF).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf_hash: Option<String>,
}

/// The hash of a URDF file's bytes, as `scenario.toml`, `summary.json` and a sweep's
/// `sweep.json` record it: FNV-1a (64 bit), written `fnv1a64:` and 16 hex digits.
pub fn urdf_hash(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// `[plant]`: the true plant against the nominal model the controllers know, as factors
/// on each named body's 10 parameters (bodies not named: 1).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UrdfPlantSection {
    /// Factor per body (link name) on its mass, first moment and rotational inertia.
    pub factors: BTreeMap<String, f64>,
}

/// `[initial]`: the initial state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UrdfInitialSection {
    /// `[x, y, θ]` of the root frame (m, m, rad).
    pub base: [f64; 3],
    /// `η(0)` by joint (default 0).
    pub eta: Option<PerName>,
    /// `v(0)` by joint (default 0).
    pub v: Option<PerName>,
}

/// `[reference]`: the base's path and one signal per joint (by name).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfReferenceSection {
    /// The base's path (through the wheels).
    pub base: BaseReference,
    /// Signals by joint name; a joint not named holds its initial position.
    #[serde(default)]
    pub joints: BTreeMap<String, Signal>,
}

/// `[disturbance]`: external torques by joint from `start` on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UrdfDisturbanceSection {
    /// Switch-on time (s).
    pub start: f64,
    /// Factor on every channel.
    pub scale: f64,
    /// Harmonics by joint name (N·m or N).
    pub joints: BTreeMap<String, Vec<Harmonic>>,
}

impl Default for UrdfDisturbanceSection {
    fn default() -> Self {
        Self {
            start: 0.0,
            scale: 1.0,
            joints: BTreeMap::new(),
        }
    }
}

/// `[perturbation]`: time-varying plant parameters from `start` on (the paper's eqs.
/// 52–53 on any robot): a body's parameter (by its name in [`BODY_PARAM_NAMES`]) becomes
/// its plant value plus the sum of its harmonics, in runs with `perturbation = true`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UrdfPerturbationSection {
    /// Switch-on time (s).
    pub start: f64,
    /// Harmonics by body and parameter name (kg, kg·m, kg·m²).
    pub bodies: BTreeMap<String, BTreeMap<String, Vec<Harmonic>>>,
}

impl UrdfPerturbationSection {
    /// Whether the section is absent (nothing to write back).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// `controller = { type = "pid", … }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfPid {
    /// Proportional gains by joint.
    pub kp: PerName,
    /// Integral gains by joint.
    pub ki: PerName,
    /// Derivative gains by joint.
    pub kd: PerName,
}

/// `controller = { type = "pbc", … }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfPbc {
    /// `γ` by joint.
    pub gamma: PerName,
    /// `kd1` by joint.
    pub kd1: PerName,
}

/// `controller = { type = "apbc", … }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfApbc {
    /// `γ` by joint.
    pub gamma: PerName,
    /// `kd1` by joint.
    pub kd1: PerName,
    /// `Γ_α` for each adapted body's 10 parameters: a number, or by parameter name (`m`,
    /// `mcx`, `mcy`, `mcz`, `Ixx`, `Ixy`, `Iyy`, `Ixz`, `Iyz`, `Izz`, `"*"`).
    pub gamma_alpha: PerName,
    /// The bodies (link names) whose parameters adapt; default: every body.
    #[serde(default)]
    pub adapt_bodies: Option<Vec<String>>,
    /// `Γ_d` by joint.
    pub gamma_d: PerName,
    /// Adapt `α̂`.
    #[serde(default = "yes")]
    pub adapt_parameters: bool,
    /// Adapt `τ̂_p`.
    #[serde(default = "yes")]
    pub adapt_disturbance: bool,
    /// Robust modification of the adaptive law (none: the pure integrators).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<crate::Robust<PerName>>,
}

/// `controller = { type = "computed-torque", … }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfComputedTorque {
    /// Proportional gains by joint.
    pub kp: PerName,
    /// Derivative gains by joint.
    pub kd: PerName,
}

/// `controller = { type = "apbc-rbf", … }`: the keys of `apbc` and a `network`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfApbcRbf {
    /// `γ` by joint.
    pub gamma: PerName,
    /// `kd1` by joint.
    pub kd1: PerName,
    /// `Γ_α` for each adapted body's 10 parameters, as `apbc`'s.
    pub gamma_alpha: PerName,
    /// The bodies whose parameters adapt; default: every body.
    #[serde(default)]
    pub adapt_bodies: Option<Vec<String>>,
    /// `Γ_d` by joint.
    pub gamma_d: PerName,
    /// Adapt `α̂`.
    #[serde(default = "yes")]
    pub adapt_parameters: bool,
    /// Adapt `τ̂_p`.
    #[serde(default = "yes")]
    pub adapt_disturbance: bool,
    /// Robust modification of the `α̂`, `τ̂_p` law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<crate::Robust<PerName>>,
    /// The RBF network (`joints` by joint name).
    #[serde(default)]
    pub network: crate::RbfSpec,
}

impl UrdfApbcRbf {
    /// The `apbc` part.
    fn apbc(&self) -> UrdfApbc {
        UrdfApbc {
            gamma: self.gamma.clone(),
            kd1: self.kd1.clone(),
            gamma_alpha: self.gamma_alpha.clone(),
            adapt_bodies: self.adapt_bodies.clone(),
            gamma_d: self.gamma_d.clone(),
            adapt_parameters: self.adapt_parameters,
            adapt_disturbance: self.adapt_disturbance,
            robust: self.robust.clone(),
        }
    }
}

/// `controller = { type = "rbf", … }`: the network alone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfRbf {
    /// `γ` by joint.
    pub gamma: PerName,
    /// `kd1` by joint.
    pub kd1: PerName,
    /// The RBF network (`joints` by joint name).
    #[serde(default)]
    pub network: crate::RbfSpec,
}

/// A run's controller, by `type`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
#[non_exhaustive]
pub enum UrdfControllerSpec {
    /// `type = "pid"`.
    Pid(UrdfPid),
    /// `type = "pbc"`.
    Pbc(UrdfPbc),
    /// `type = "apbc"`.
    Apbc(UrdfApbc),
    /// `type = "computed-torque"`.
    ComputedTorque(UrdfComputedTorque),
    /// `type = "apbc-rbf"`.
    ApbcRbf(UrdfApbcRbf),
    /// `type = "rbf"`.
    Rbf(UrdfRbf),
    /// `type = "task-pbc"` (with `[task]`).
    TaskPbc(crate::study::task_scenario::UrdfTaskPbc),
    /// `type = "task-apbc"` (with `[task]`).
    TaskApbc(crate::study::task_scenario::UrdfTaskApbc),
    /// `type = "task-kinematic"` (with `[task]`): the kinematic resolved-rate baseline.
    TaskKinematic(crate::study::task_kinematic::UrdfTaskKinematic),
}

/// `[[run]]` of a URDF scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfRunSpec {
    /// Unique name (file names of the outputs).
    pub name: String,
    /// Apply `[disturbance]`.
    #[serde(default)]
    pub disturbance: bool,
    /// Attach every `[[payload]]`.
    #[serde(default)]
    pub payload: bool,
    /// Apply `[perturbation]`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub perturbation: bool,
    /// Apply `[actuators]`.
    #[serde(default)]
    pub actuators: bool,
    /// Apply `[friction]`.
    #[serde(default)]
    pub friction: bool,
    /// Apply `[sensors]` (the controllers see the measured state).
    #[serde(default)]
    pub sensors: bool,
    /// The controller.
    pub controller: UrdfControllerSpec,
}

/// The file as written (see [`UrdfScenario`] for the loaded study).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfScenarioFile {
    /// Short name.
    pub name: String,
    /// One line.
    #[serde(default)]
    pub description: String,
    /// The robot.
    pub model: UrdfModelSection,
    /// Plant errors.
    #[serde(default)]
    pub plant: UrdfPlantSection,
    /// Initial state.
    #[serde(default)]
    pub initial: UrdfInitialSection,
    /// Reference.
    pub reference: UrdfReferenceSection,
    /// External torques.
    #[serde(default)]
    pub disturbance: UrdfDisturbanceSection,
    /// Payloads (TOML `[[payload]]`).
    #[serde(default, rename = "payload")]
    pub payloads: Vec<Payload>,
    /// Time-varying plant parameters.
    #[serde(default, skip_serializing_if = "UrdfPerturbationSection::is_default")]
    pub perturbation: UrdfPerturbationSection,
    /// Actuator limits.
    #[serde(default)]
    pub actuators: crate::ActuatorSection,
    /// Friction in the plant.
    #[serde(default)]
    pub friction: crate::FrictionSection,
    /// What the controllers measure.
    #[serde(default)]
    pub sensors: crate::SensorSection,
    /// The URDF's joint limits as stops in the plant.
    #[serde(default, skip_serializing_if = "crate::LimitsSection::is_default")]
    pub limits: crate::LimitsSection,
    /// Integration and output.
    pub simulation: SimulationSection,
    /// Metric windows.
    #[serde(default)]
    pub metrics: MetricsSection,
    /// The runs (TOML `[[run]]`).
    #[serde(rename = "run")]
    pub runs: Vec<UrdfRunSpec>,
    /// Figures (TOML `[[figure]]`); none: the default figures.
    #[serde(default, rename = "figure", skip_serializing_if = "Vec::is_empty")]
    pub figures: Vec<FigureSpec>,
    /// `[task]`: the frame of the task-space controllers and its reference.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<crate::study::task_scenario::TaskSection>,
    /// What the report compares.
    #[serde(default)]
    pub report: Option<crate::study::ReportSection>,
}

/// A loaded and validated URDF scenario: the file, the robot, and every per-joint value
/// resolved in the robot's coordinate order.
#[derive(Clone, Debug)]
pub struct UrdfScenario {
    /// The file as written.
    pub file: UrdfScenarioFile,
    /// The file's name, for messages.
    pub source: String,
    /// The robot (nominal parameters: the URDF's).
    pub robot: UrdfRobot,
    /// The true plant's parameters (after `[plant]`).
    pub plant_alpha: DVector<f64>,
    /// The reference in coordinate order.
    pub reference: DynReference,
    /// The initial state.
    pub initial: DynInitial,
    /// The disturbance in coordinate order.
    pub disturbance: JointDisturbance,
    /// The payloads as parameter steps.
    pub payload_steps: Vec<ParameterStep>,
    /// The perturbation, one list of harmonics per parameter (`[perturbation]`).
    pub perturbation: AlphaPerturbation,
    /// Each run's controller.
    pub controllers: Vec<DynController>,
    /// The actuator limits by coordinate (`None` where no run uses them).
    pub actuators: Option<crate::Actuators>,
    /// The plant's friction by coordinate (`None` where no run uses it).
    pub friction: Option<crate::Friction>,
    /// The sensors by coordinate (`None` where no run uses them).
    pub sensors: Option<crate::Sensors>,
    /// The joint stops of every run's plant (`None` unless `[limits] enforce = true`).
    pub stops: Option<crate::JointStops>,
    /// What is valid but suspect (a friction law, a joint stop or a run's gains too stiff
    /// for the step), one line each.
    pub warnings: Vec<String>,
}

impl UrdfScenario {
    /// Whether `text` (TOML) is a URDF scenario: it has `[model] urdf = "…"`.
    pub fn is_urdf_scenario(text: &str) -> bool {
        toml::from_str::<toml::Table>(text)
            .ok()
            .and_then(|t| t.get("model")?.get("urdf").map(|_| ()))
            .is_some()
    }

    /// Reads, parses, loads the robot and validates the scenario at `path`.
    ///
    /// # Errors
    /// A file that cannot be read, does not parse, names an unknown joint or body, or
    /// holds a value out of range: one [`ScenarioError`] naming file and key.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Parse {
            file: source.clone(),
            message: format!("cannot read: {e}"),
        })?;
        Self::from_toml(&text, &source, path.parent().unwrap_or(Path::new(".")))
    }

    /// Parses `text` (named `source` in messages); the URDF path is relative to `dir`.
    ///
    /// # Errors
    /// As [`Self::load`].
    pub fn from_toml(text: &str, source: &str, dir: &Path) -> Result<Self, ScenarioError> {
        let file: UrdfScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: source.to_string(),
            message: parse_message(text, &e),
        })?;
        Self::resolve(file, source, dir)
    }

    /// The URDF file's path.
    pub fn urdf_path(file: &UrdfScenarioFile, dir: &Path) -> PathBuf {
        dir.join(&file.model.urdf)
    }

    pub(crate) fn resolve(file: UrdfScenarioFile, source: &str, dir: &Path) -> Result<Self, ScenarioError> {
        let bad = |key: &str, value: String, allowed: &str| ScenarioError::Invalid {
            file: source.to_string(),
            key: key.to_string(),
            value,
            allowed: allowed.to_string(),
        };
        let m = &file.model;
        if let Some(r) = m.wheel_radius.filter(|r| !(r.is_finite() && *r > 0.0)) {
            return Err(bad("model.wheel_radius", r.to_string(), "a finite radius > 0 (m)"));
        }
        if let Some(g) = m.gravity.filter(|g| !(g.is_finite() && *g >= 0.0)) {
            return Err(bad("model.gravity", g.to_string(), "a finite number >= 0 (m/s²)"));
        }
        let options = UrdfOptions {
            wheels: m.wheels.clone(),
            wheel_radius: m.wheel_radius,
            gravity: m.gravity.unwrap_or(UrdfOptions::default().gravity),
        };
        let path = Self::urdf_path(&file, dir);
        if let Some(expected) = &m.urdf_hash {
            // An unreadable file is the loader's error below.
            if let Some(actual) = std::fs::read(&path).ok().map(|b| urdf_hash(&b)) {
                if &actual != expected {
                    return Err(bad(
                        "model.urdf_hash",
                        format!("\"{expected}\""),
                        &format!(
                            "the hash of {} (\"{actual}\"): the URDF file has changed",
                            path.display()
                        ),
                    ));
                }
            }
        }
        let robot = crate::urdf::load(&path, &options).map_err(|e| ScenarioError::Invalid {
            file: source.to_string(),
            key: "model.urdf".to_string(),
            value: format!("\"{}\"", m.urdf),
            allowed: format!("a readable differential-drive URDF ({e})"),
        })?;
        Self::resolve_with_robot(file, source, robot)
    }

    /// Resolves `file` on `robot`, already loaded from `file.model` (a sweep's samples
    /// that leave `[model]` as it is share the base scenario's robot).
    pub(crate) fn resolve_with_robot(
        file: UrdfScenarioFile,
        source: &str,
        robot: UrdfRobot,
    ) -> Result<Self, ScenarioError> {
        let bad = |key: &str, value: String, allowed: &str| ScenarioError::Invalid {
            file: source.to_string(),
            key: key.to_string(),
            value,
            allowed: allowed.to_string(),
        };
        let names: Vec<String> = robot.coordinates().to_vec();
        let n = names.len();
        let bodies: Vec<String> = robot.bodies().map(String::from).collect();
        let body_index = |key: &str, link: &str| {
            bodies
                .iter()
                .position(|b| b == link)
                .ok_or_else(|| unknown_name(source, key, link, &bodies))
        };
        let finite = |key: String, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(bad(&key, v.to_string(), "a finite number"))
            }
        };

        // Plant errors.
        let mut plant_alpha = robot.parameters();
        for (link, f) in &file.plant.factors {
            let key = format!("plant.factors.{link}");
            let b = body_index(&key, link)?;
            if !(f.is_finite() && *f > 0.0) {
                return Err(bad(&key, f.to_string(), "a finite factor > 0"));
            }
            for k in 0..N_BODY_PARAMS {
                plant_alpha[b * N_BODY_PARAMS + k] *= f;
            }
        }

        // Initial state.
        for (i, v) in file.initial.base.iter().enumerate() {
            finite(format!("initial.base[{i}]"), *v)?;
        }
        let per_joint = |v: &Option<PerName>, key: &str| match v {
            Some(p) => p.resolve(&names, source, key, Some(0.0)),
            None => Ok(vec![0.0; n]),
        };
        let eta0 = per_joint(&file.initial.eta, "initial.eta")?;
        let v0 = per_joint(&file.initial.v, "initial.v")?;
        for (i, (e, v)) in eta0.iter().zip(&v0).enumerate() {
            finite(format!("initial.eta.{}", names[i]), *e)?;
            finite(format!("initial.v.{}", names[i]), *v)?;
        }
        let initial = DynInitial {
            base: file.initial.base,
            eta: eta0.clone(),
            v: v0,
        };

        // Reference.
        let b = &file.reference.base;
        finite("reference.base.speed".into(), b.speed)?;
        finite("reference.base.yaw_rate".into(), b.yaw_rate)?;
        finite("reference.base.heading0".into(), b.heading0)?;
        for (joint, sig) in &file.reference.joints {
            let key = format!("reference.joints.{joint}");
            match names.iter().position(|c| c == joint) {
                Some(0 | 1) => {
                    return Err(bad(
                        &key,
                        format!("`{joint}`"),
                        &format!(
                            "a joint other than the wheels (their reference is reference.base): {}",
                            names[2..].join(", ")
                        ),
                    ))
                }
                Some(_) => {}
                None => return Err(unknown_name(source, &key, joint, &names[2..])),
            }
            for (k, v) in sig.numbers() {
                finite(format!("{key}.{k}"), v)?;
            }
        }
        let reference = DynReference {
            base: *b,
            joints: (2..n)
                .map(|i| {
                    file.reference.joints.get(&names[i]).cloned().unwrap_or(Signal {
                        offset: eta0[i],
                        rate: 0.0,
                        harmonics: Vec::new(),
                    })
                })
                .collect(),
        };

        // Simulation and metrics.
        let sim = &file.simulation;
        validate_simulation(sim, &file.metrics, source)?;
        let step_time = |key: &str, start: f64, applied: bool| -> Result<(), ScenarioError> {
            if !(start.is_finite() && start >= 0.0) {
                return Err(bad(key, start.to_string(), "a finite time >= 0 (s)"));
            }
            if applied && start >= sim.horizon {
                return Err(bad(
                    key,
                    start.to_string(),
                    &format!("a time before simulation.horizon = {} s", sim.horizon),
                ));
            }
            // The adaptive integrator lands a step on every switch-on time by itself.
            if sim.integrator == IntegratorName::Rk4 && start > 0.0 && !is_multiple(start, sim.step) {
                return Err(bad(
                    key,
                    start.to_string(),
                    &format!(
                        "a multiple of the step {} s, so that a step ends where it switches on",
                        sim.step
                    ),
                ));
            }
            Ok(())
        };

        // Disturbance.
        let d = &file.disturbance;
        step_time("disturbance.start", d.start, file.runs.iter().any(|r| r.disturbance))?;
        finite("disturbance.scale".into(), d.scale)?;
        let mut channels = vec![Vec::new(); n];
        for (joint, hs) in &d.joints {
            let key = format!("disturbance.joints.{joint}");
            let i = names
                .iter()
                .position(|c| c == joint)
                .ok_or_else(|| unknown_name(source, &key, joint, &names))?;
            for (k, h) in hs.iter().enumerate() {
                finite(format!("{key}[{k}].amplitude"), h.amplitude)?;
                finite(format!("{key}[{k}].frequency"), h.frequency)?;
                finite(format!("{key}[{k}].phase"), h.phase)?;
            }
            channels[i] = hs.clone();
        }
        let disturbance = JointDisturbance {
            start: d.start,
            scale: d.scale,
            channels,
        };

        // Payloads.
        let with_payload = file.runs.iter().any(|r| r.payload);
        if with_payload && file.payloads.is_empty() {
            return Err(bad(
                "run.payload",
                "true".into(),
                "false, or at least one [[payload]] to attach",
            ));
        }
        let mut payload_steps = Vec::new();
        for (i, p) in file.payloads.iter().enumerate() {
            let key = |k: &str| format!("payload[{i}].{k}");
            let links: Vec<String> = robot.links().map(String::from).collect();
            let (b, rot, origin) = robot
                .link_frame(&p.link)
                .ok_or_else(|| unknown_name(source, &key("link"), &p.link, &links))?;
            if !(p.mass.is_finite() && p.mass > 0.0) {
                return Err(bad(&key("mass"), p.mass.to_string(), "a finite mass > 0 (kg)"));
            }
            for (k, c) in p.point.iter().enumerate() {
                finite(key(&format!("point[{k}]")), *c)?;
            }
            step_time(&key("start"), p.start, with_payload)?;
            let mut delta = vec![0.0; robot.n_params()];
            let point = Vec3::new(p.point[0], p.point[1], p.point[2]);
            // A link merged into its body by fixed joints: the point in the body's frame.
            let is_body = bodies[b] == p.link;
            let point = if is_body { point } else { origin + rot * point };
            let params = Inertia::from_com(p.mass, &point, &Mat3::zeros()).to_params();
            delta[b * N_BODY_PARAMS..(b + 1) * N_BODY_PARAMS].copy_from_slice(&params);
            payload_steps.push(ParameterStep { start: p.start, delta });
        }

        // Perturbation.
        let q = &file.perturbation;
        let with_perturbation = file.runs.iter().any(|r| r.perturbation);
        step_time("perturbation.start", q.start, with_perturbation)?;
        let mut alpha_channels = vec![Vec::new(); robot.n_params()];
        for (link, params) in &q.bodies {
            let b = body_index(&format!("perturbation.bodies.{link}"), link)?;
            for (param, hs) in params {
                let key = format!("perturbation.bodies.{link}.{param}");
                let k = BODY_PARAM_NAMES.iter().position(|p| p == param).ok_or_else(|| {
                    let known: Vec<String> = BODY_PARAM_NAMES.iter().map(|p| p.to_string()).collect();
                    unknown_name(source, &key, param, &known)
                })?;
                for (h, x) in hs.iter().enumerate() {
                    finite(format!("{key}[{h}].amplitude"), x.amplitude)?;
                    finite(format!("{key}[{h}].frequency"), x.frequency)?;
                    finite(format!("{key}[{h}].phase"), x.phase)?;
                }
                alpha_channels[b * N_BODY_PARAMS + k] = hs.clone();
            }
        }
        if with_perturbation && alpha_channels.iter().all(Vec::is_empty) {
            return Err(bad(
                "run.perturbation",
                "true".into(),
                "false, or a [perturbation] with at least one harmonic",
            ));
        }
        let perturbation = AlphaPerturbation {
            start: q.start,
            channels: alpha_channels,
        };
        // As the paper's scenarios: every run's oscillators in one table of the loop.
        let harmonics = file.reference.joints.values().map(|s| s.harmonics.len()).sum::<usize>()
            + disturbance.channels.iter().map(Vec::len).sum::<usize>()
            + perturbation.channels.iter().map(Vec::len).sum::<usize>();
        if harmonics > crate::MAX_HARMONICS {
            return Err(bad(
                "reference, disturbance, perturbation",
                format!("{harmonics} harmonics"),
                &format!("at most {} harmonics in all", crate::MAX_HARMONICS),
            ));
        }

        // Runs.
        if file.runs.is_empty() {
            return Err(bad("run", "none".into(), "at least one [[run]]"));
        }
        if let Some(task) = &file.task {
            task.validate(&robot, source)?;
            task.check_reach(&robot, sim.horizon, source)?;
        }
        // `[task] orientation = "fixed"`: the frame's rotation at the initial state.
        let q0: Vec<f64> = file.initial.base.iter().chain(&eta0).copied().collect();
        let task = match &file.task {
            Some(t) => Some(crate::study::task_orientation::with_initial_orientation(
                t, &robot, &q0, source,
            )?),
            None => None,
        };
        let mut controllers = Vec::new();
        for (r, run) in file.runs.iter().enumerate() {
            if file.runs[..r].iter().any(|o| o.name == run.name) {
                return Err(bad(
                    &format!("run[{r}].name"),
                    format!("\"{}\"", run.name),
                    "a name no other run has",
                ));
            }
            if run.name.is_empty() || !run.name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)) {
                return Err(bad(
                    &format!("run[{r}].name"),
                    format!("\"{}\"", run.name),
                    "a non-empty name of letters, digits, '-', '_' and '.' (it names output files)",
                ));
            }
            // A neural controller: its apbc or pbc part, then its network.
            let base = run.controller.without_network();
            let c = resolve_controller(&base, &robot, &names, &bodies, source, r, task.as_ref())?;
            if let (Some(task), Some(g)) = (&task, c.task()) {
                let q0: Vec<f64> = initial.base.iter().chain(initial.eta.iter()).copied().collect();
                let v0 = vec![0.0; initial.eta.len()];
                task.check_singular(&robot, &q0, &v0, g.damping, source, &format!("run[{r}].controller"))?;
            }
            let c = with_robust(c, &base, &robot, sim.divergence_bound, source, r)?;
            let wheel_rates = crate::RobotModel::wheel_rates(&robot, reference.base.speed, reference.base.yaw_rate);
            let c = with_network(
                c,
                &run.controller,
                &names,
                &reference,
                wheel_rates,
                (sim.horizon, sim.divergence_bound),
                source,
                r,
            )?;
            controllers.push(c);
        }
        check_urdf_figures(&file, source)?;
        if let Some(rep) = &file.report {
            let runs: Vec<String> = file.runs.iter().map(|r| r.name.clone()).collect();
            let windows: Vec<String> = file.metrics.windows.iter().map(|w| w.name.clone()).collect();
            rep.validate(&runs, &windows, &bad)?;
        }
        let (realism, mut warnings) = resolve_realism(&file, &robot, &names, &plant_alpha, &initial, source)?;
        let stops = file.limits.validate(&names, robot.limits(), source)?;
        let d = crate::study::realism::inertia_at(&robot, &initial.base, &initial.eta, &plant_alpha);
        // The adaptive integrator picks its own step: nothing to check it against.
        let rk4 = sim.integrator == IntegratorName::Rk4;
        if let Some(s) = stops.as_ref().filter(|_| rk4) {
            warnings.extend(crate::study::limits_section::stiff_stop_warnings(
                s, &d, sim.step, &names, source,
            ));
        }
        for (run, c) in file.runs.iter().zip(&controllers).filter(|_| rk4) {
            warnings.extend(crate::stiff_gain_warnings(
                &run.name,
                c,
                &d,
                (sim.step, sim.sample_period),
                &names,
                source,
            ));
        }
        Ok(Self {
            file,
            source: source.to_string(),
            robot,
            plant_alpha,
            reference,
            initial,
            disturbance,
            payload_steps,
            perturbation,
            controllers,
            actuators: realism.actuators,
            friction: realism.friction,
            sensors: realism.sensors,
            stops,
            warnings,
        })
    }

    /// The plant of run `index`.
    pub fn plant(&self, index: usize) -> DynPlant<UrdfRobot> {
        let run = &self.file.runs[index];
        DynPlant {
            robot: self.robot.clone(),
            alpha: self.plant_alpha.clone(),
            disturbance: run.disturbance.then(|| self.disturbance.clone()),
            perturbation: run.perturbation.then(|| self.perturbation.clone()),
            steps: if run.payload {
                self.payload_steps.clone()
            } else {
                Vec::new()
            },
            actuators: self.actuators.clone().filter(|_| run.actuators),
            friction: self.friction.clone().filter(|_| run.friction),
            sensors: self.sensors.clone().filter(|_| run.sensors),
            stops: self.stops.clone(),
        }
    }

    /// Integration settings.
    pub fn settings(&self) -> SimulationSettings {
        let s = &self.file.simulation;
        SimulationSettings {
            horizon: s.horizon,
            step: s.step,
            method: match s.integrator {
                IntegratorName::Rk4 => Method::Rk4,
                IntegratorName::Dopri5 => Method::Dopri5(Dopri5Settings {
                    rtol: s.rtol,
                    atol: s.atol,
                    ..Dopri5Settings::default()
                }),
            },
            output_interval: s.output_interval,
            sample_period: (s.sample_period > 0.0).then_some(s.sample_period),
            divergence_bound: s.divergence_bound,
        }
    }

    /// Simulates run `index`, sending its records to `observer`.
    ///
    /// # Errors
    /// [`LoopError`] only for a scenario changed after loading so that its parts no
    /// longer fit.
    ///
    /// # Panics
    /// If `index` is out of range.
    pub fn simulate<O: DynObserver>(&self, index: usize, observer: &mut O) -> Result<Outcome, LoopError> {
        let plant = self.plant(index);
        DynSimulation {
            plant: &plant,
            nominal: self.robot.parameters(),
            reference: &self.reference,
            controller: &self.controllers[index],
            initial: self.initial.clone(),
            settings: self.settings(),
        }
        .run(observer)
    }

    /// Index of the run called `name`.
    pub fn run_index(&self, name: &str) -> Option<usize> {
        self.file.runs.iter().position(|r| r.name == name)
    }

    /// The indices into `α` over which the drift of run `index`'s estimates is taken
    /// ([`crate::study::AdaptedDrift`]): those its controller adapts
    /// ([`DynController::adapted_parameters`]); every parameter for a controller that
    /// adapts none, so that the norm of its (constant) estimate is still defined.
    ///
    /// # Panics
    /// If `index` is out of range.
    pub fn adapted_parameters(&self, index: usize) -> Vec<usize> {
        let adapted = self.controllers[index].adapted_parameters();
        if adapted.is_empty() {
            (0..self.robot.n_params()).collect()
        } else {
            adapted
        }
    }

    /// The file with every per-joint value written out as a table of every joint by name
    /// (`Γ_α` by parameter name) and a `[plant] factors` entry for every body (1 where the
    /// file has none): the same scenario, in the form in which a sweep's key path
    /// `run[2].controller.kd1.arm_7_joint` or `plant.factors.arm_7_link` names one number
    /// however the file wrote it (and `model.gravity` is written out too).
    pub fn expanded_file(&self) -> UrdfScenarioFile {
        let names = self.robot.coordinates();
        let by_name = |names: &[String], values: Vec<f64>| {
            PerName::Named(names.iter().cloned().zip(values).collect::<BTreeMap<_, _>>())
        };
        let joints = |values: &[f64]| by_name(names, values.to_vec());
        // `Γ_α` as a table of the 10 parameter names (as written where it does not resolve).
        let params: Vec<String> = BODY_PARAM_NAMES.iter().map(|p| p.to_string()).collect();
        let per_parameter = |g: &PerName| match g.resolve(&params, &self.source, "gamma_alpha", None) {
            Ok(per_param) => by_name(&params, per_param),
            Err(_) => g.clone(),
        };
        let mut f = self.file.clone();
        f.model.gravity = Some(f.model.gravity.unwrap_or(UrdfOptions::default().gravity));
        for body in self.robot.bodies() {
            f.plant.factors.entry(body.to_string()).or_insert(1.0);
        }
        f.initial.eta = Some(joints(&self.initial.eta));
        f.initial.v = Some(joints(&self.initial.v));
        for (run, c) in f.runs.iter_mut().zip(&self.controllers) {
            match (&mut run.controller, c) {
                (UrdfControllerSpec::Pid(s), DynController::Pid { kp, ki, kd }) => {
                    s.kp = joints(kp);
                    s.ki = joints(ki);
                    s.kd = joints(kd);
                }
                (UrdfControllerSpec::Pbc(s), DynController::Pbc { gamma, kd1 }) => {
                    s.gamma = joints(gamma);
                    s.kd1 = joints(kd1);
                }
                (UrdfControllerSpec::ComputedTorque(s), DynController::ComputedTorque { kp, kd }) => {
                    s.kp = joints(kp);
                    s.kd = joints(kd);
                }
                (
                    UrdfControllerSpec::Apbc(s),
                    DynController::Apbc {
                        gamma, kd1, gamma_d, ..
                    },
                ) => {
                    s.gamma = joints(gamma);
                    s.kd1 = joints(kd1);
                    s.gamma_d = joints(gamma_d);
                    s.gamma_alpha = per_parameter(&s.gamma_alpha);
                }
                // The neural and task-space laws: their per-joint gains by name too, so
                // that a sweep key names one joint's gain of any run.
                (
                    UrdfControllerSpec::ApbcRbf(s),
                    DynController::ApbcRbf {
                        gamma, kd1, gamma_d, ..
                    },
                ) => {
                    s.gamma = joints(gamma);
                    s.kd1 = joints(kd1);
                    s.gamma_d = joints(gamma_d);
                    s.gamma_alpha = per_parameter(&s.gamma_alpha);
                }
                (UrdfControllerSpec::Rbf(s), DynController::Rbf { gamma, kd1, .. }) => {
                    s.gamma = joints(gamma);
                    s.kd1 = joints(kd1);
                }
                (UrdfControllerSpec::TaskPbc(s), DynController::TaskPbc { gamma, kd1, .. }) => {
                    s.gamma = joints(gamma);
                    s.kd1 = joints(kd1);
                }
                (
                    UrdfControllerSpec::TaskApbc(s),
                    DynController::TaskApbc {
                        gamma, kd1, gamma_d, ..
                    },
                ) => {
                    s.gamma = joints(gamma);
                    s.kd1 = joints(kd1);
                    s.gamma_d = joints(gamma_d);
                    s.gamma_alpha = per_parameter(&s.gamma_alpha);
                }
                (UrdfControllerSpec::TaskKinematic(s), DynController::TaskKinematic { gamma, kp, kd, .. }) => {
                    s.gamma = joints(gamma);
                    s.kp = joints(kp);
                    s.kd = joints(kd);
                }
                // A scenario whose fields were changed after loading so that a run's
                // controller no longer fits its spec: that spec stays as written.
                _ => {}
            }
        }
        f
    }
}

impl UrdfControllerSpec {
    /// Short name (`pid`, `pbc`, `apbc`, `computed-torque`), as in the file's `type`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Pid(_) => "pid",
            Self::Pbc(_) => "pbc",
            Self::Apbc(_) => "apbc",
            Self::ComputedTorque(_) => "computed-torque",
            Self::ApbcRbf(_) => "apbc-rbf",
            Self::Rbf(_) => "rbf",
            Self::TaskPbc(_) => "task-pbc",
            Self::TaskApbc(_) => "task-apbc",
            Self::TaskKinematic(_) => "task-kinematic",
        }
    }

    /// The controller without its network: `apbc` for `apbc-rbf`, `pbc` for `rbf`, the
    /// others as they are.
    fn without_network(&self) -> std::borrow::Cow<'_, Self> {
        match self {
            Self::ApbcRbf(c) => std::borrow::Cow::Owned(Self::Apbc(c.apbc())),
            Self::Rbf(c) => std::borrow::Cow::Owned(Self::Pbc(UrdfPbc {
                gamma: c.gamma.clone(),
                kd1: c.kd1.clone(),
            })),
            _ => std::borrow::Cow::Borrowed(self),
        }
    }

    /// The network of a neural controller.
    pub fn network(&self) -> Option<&crate::RbfSpec> {
        match self {
            Self::ApbcRbf(c) => Some(&c.network),
            Self::Rbf(c) => Some(&c.network),
            _ => None,
        }
    }
}

/// Run `r`'s controller `c` (resolved without its network) with the network of `spec`, its
/// centres over the range of `reference` over `horizon` seconds (`wheel_rates` of its base
/// path); other controllers as they are.
#[allow(clippy::too_many_arguments)]
fn with_network(
    c: DynController,
    spec: &UrdfControllerSpec,
    names: &[String],
    reference: &DynReference,
    wheel_rates: [f64; 2],
    (horizon, divergence_bound): (f64, f64),
    source: &str,
    r: usize,
) -> Result<DynController, ScenarioError> {
    let Some(net) = spec.network() else {
        return Ok(c);
    };
    if let Err(e) = net.validate(names, divergence_bound) {
        let (key, value, allowed) = e.parts();
        return Err(ScenarioError::Invalid {
            file: source.to_string(),
            key: format!("run[{r}].controller.network.{key}"),
            value,
            allowed,
        });
    }
    let n = names.len();
    let mut a = vec![0.0; n];
    let ranges = crate::reference_ranges(n, horizon, crate::sim::general::REFERENCE_RANGE_SAMPLES, |t, eta, v| {
        reference.sample_into(t, wheel_rates, eta, v, &mut a)
    });
    let network = crate::RbfNetwork::new(net, names, &ranges);
    Ok(match c {
        DynController::Apbc {
            gamma,
            kd1,
            gamma_alpha,
            gamma_d,
            adapt_parameters,
            adapt_disturbance,
            robust,
        } => DynController::ApbcRbf {
            gamma,
            kd1,
            gamma_alpha,
            gamma_d,
            adapt_parameters,
            adapt_disturbance,
            robust,
            network,
        },
        DynController::Pbc { gamma, kd1 } => DynController::Rbf { gamma, kd1, network },
        other => other,
    })
}

/// Resolves the gains of run `r`'s controller by joint and body.
fn resolve_controller(
    spec: &UrdfControllerSpec,
    robot: &UrdfRobot,
    names: &[String],
    bodies: &[String],
    source: &str,
    r: usize,
    task: Option<&crate::study::task_scenario::TaskSection>,
) -> Result<DynController, ScenarioError> {
    let key = |k: &str| format!("run[{r}].controller.{k}");
    let gains = |p: &PerName, k: &str, strict: bool| -> Result<Vec<f64>, ScenarioError> {
        let v = p.resolve(names, source, &key(k), None)?;
        check_gains(&v, names, source, &key(k), strict)?;
        Ok(v)
    };
    Ok(match spec {
        UrdfControllerSpec::Pid(c) => DynController::Pid {
            kp: gains(&c.kp, "kp", true)?,
            ki: gains(&c.ki, "ki", false)?,
            kd: gains(&c.kd, "kd", true)?,
        },
        UrdfControllerSpec::Pbc(c) => DynController::Pbc {
            gamma: gains(&c.gamma, "gamma", true)?,
            kd1: gains(&c.kd1, "kd1", true)?,
        },
        UrdfControllerSpec::ComputedTorque(c) => DynController::ComputedTorque {
            kp: gains(&c.kp, "kp", true)?,
            kd: gains(&c.kd, "kd", true)?,
        },
        // The caller resolves a neural controller's apbc or pbc part (`without_network`).
        UrdfControllerSpec::ApbcRbf(c) => {
            return resolve_controller(
                &UrdfControllerSpec::Apbc(c.apbc()),
                robot,
                names,
                bodies,
                source,
                r,
                None,
            )
        }
        UrdfControllerSpec::Rbf(c) => DynController::Pbc {
            gamma: gains(&c.gamma, "gamma", true)?,
            kd1: gains(&c.kd1, "kd1", true)?,
        },
        UrdfControllerSpec::TaskPbc(c) => {
            let (gamma, kd1) = (gains(&c.gamma, "gamma", true)?, gains(&c.kd1, "kd1", true)?);
            crate::study::task_scenario::resolve(c, task, gamma, kd1, source, r)?
        }
        UrdfControllerSpec::TaskKinematic(c) => {
            let pd = (
                gains(&c.gamma, "gamma", true)?,
                gains(&c.kp, "kp", true)?,
                gains(&c.kd, "kd", true)?,
            );
            c.resolve(task, pd, source, r)?
        }
        UrdfControllerSpec::TaskApbc(c) => {
            let apbc = UrdfControllerSpec::Apbc(c.as_apbc());
            let apbc = resolve_controller(&apbc, robot, names, bodies, source, r, None)?;
            c.resolve(apbc, task, source, r)?
        }
        UrdfControllerSpec::Apbc(c) => {
            let param_names: Vec<String> = BODY_PARAM_NAMES.iter().map(|s| s.to_string()).collect();
            let per_param = c.gamma_alpha.resolve(&param_names, source, &key("gamma_alpha"), None)?;
            check_gains(&per_param, &param_names, source, &key("gamma_alpha"), false)?;
            let adapted: Vec<usize> = match &c.adapt_bodies {
                None => (0..bodies.len()).collect(),
                Some(list) => {
                    list.iter()
                        .enumerate()
                        .map(|(i, b)| {
                            bodies.iter().position(|x| x == b).ok_or_else(|| {
                                unknown_name(source, &format!("{}[{i}]", key("adapt_bodies")), b, bodies)
                            })
                        })
                        .collect::<Result<_, _>>()?
                }
            };
            let mut gamma_alpha = vec![0.0; robot.n_params()];
            for b in adapted {
                gamma_alpha[b * N_BODY_PARAMS..(b + 1) * N_BODY_PARAMS].copy_from_slice(&per_param);
            }
            DynController::Apbc {
                gamma: gains(&c.gamma, "gamma", true)?,
                kd1: gains(&c.kd1, "kd1", true)?,
                gamma_alpha,
                gamma_d: gains(&c.gamma_d, "gamma_d", false)?,
                adapt_parameters: c.adapt_parameters,
                adapt_disturbance: c.adapt_disturbance,
                robust: None,
            }
        }
    })
}

/// The realism sections the runs use, resolved by joint, and the warnings they give.
fn resolve_realism(
    file: &UrdfScenarioFile,
    robot: &UrdfRobot,
    names: &[String],
    plant_alpha: &DVector<f64>,
    initial: &DynInitial,
    source: &str,
) -> Result<(crate::study::realism::Resolved, Vec<String>), ScenarioError> {
    use crate::study::realism;
    let used = realism::Used {
        actuators: file.runs.iter().any(|r| r.actuators),
        friction: file.runs.iter().any(|r| r.friction),
        sensors: file.runs.iter().any(|r| r.sensors),
    };
    let sim = &file.simulation;
    let coordinates = realism::Coordinates {
        file: source,
        names,
        robot: realism::Robot::Urdf(robot.limits()),
    };
    let resolved = realism::resolve(
        &file.actuators,
        &file.friction,
        &file.sensors,
        used,
        &coordinates,
        (sim.sample_period, sim.horizon),
    )?;
    let warnings = match &resolved.friction {
        Some(f) => {
            let d = realism::inertia_at(robot, &initial.base, &initial.eta, plant_alpha);
            realism::stiff_friction_warnings(f, &d, sim.step, names, source)
        }
        None => Vec::new(),
    };
    Ok((resolved, warnings))
}

/// Run `r`'s `apbc` controller `c` with its `robust` setting (other controllers as they are).
fn with_robust(
    c: DynController,
    spec: &UrdfControllerSpec,
    robot: &UrdfRobot,
    divergence_bound: f64,
    source: &str,
    r: usize,
) -> Result<DynController, ScenarioError> {
    let robust = match spec {
        UrdfControllerSpec::Apbc(s) => s.robust.as_ref(),
        UrdfControllerSpec::TaskApbc(s) => s.robust.as_ref(),
        _ => None,
    };
    let Some(robust) = robust else {
        return Ok(c);
    };
    let (DynController::Apbc {
        gamma_alpha,
        adapt_parameters,
        ..
    }
    | DynController::TaskApbc {
        gamma_alpha,
        adapt_parameters,
        ..
    }) = &c
    else {
        return Ok(c);
    };
    // The adapted parameters: those with a gain, when the parameters adapt at all.
    let adapted: Vec<usize> = (0..gamma_alpha.len())
        .filter(|&k| *adapt_parameters && gamma_alpha[k] > 0.0)
        .collect();
    let resolved = crate::study::realism::resolve_robust(
        robust,
        &adapted,
        &robot.parameter_names(),
        &robot.parameters(),
        divergence_bound,
        source,
        &format!("run[{r}].controller.robust"),
    )?;
    let mut c = c;
    if let DynController::Apbc { robust, .. } | DynController::TaskApbc { robust, .. } = &mut c {
        *robust = Some(resolved);
    }
    Ok(c)
}

fn check_gains(v: &[f64], names: &[String], source: &str, key: &str, strict: bool) -> Result<(), ScenarioError> {
    for (g, name) in v.iter().zip(names) {
        let ok = g.is_finite() && if strict { *g > 0.0 } else { *g >= 0.0 };
        if !ok {
            return Err(ScenarioError::Invalid {
                file: source.to_string(),
                key: format!("{key}.{name}"),
                value: g.to_string(),
                allowed: if strict {
                    "a finite number > 0".into()
                } else {
                    "a finite number >= 0".into()
                },
            });
        }
    }
    Ok(())
}

/// Checks `[[figure]]` of a URDF scenario, as the paper's (every kind: per joint, the
/// base's path, and per adapted parameter).
fn check_urdf_figures(file: &UrdfScenarioFile, source: &str) -> Result<(), ScenarioError> {
    let bad = |key: &str, value: String, allowed: &str| ScenarioError::Invalid {
        file: source.to_string(),
        key: key.to_string(),
        value,
        allowed: allowed.to_string(),
    };
    let runs: Vec<(&str, &'static str)> = file
        .runs
        .iter()
        .map(|r| (r.name.as_str(), r.controller.name()))
        .collect();
    check_figures(&file.figures, &runs, file.simulation.horizon, &bad)
}

/// Checks `[simulation]` and `[metrics]` of a URDF scenario (as the paper's: RK4, or
/// dopri5 with its tolerances and without a sample period).
fn validate_simulation(sim: &SimulationSection, metrics: &MetricsSection, source: &str) -> Result<(), ScenarioError> {
    let bad = |key: &str, value: f64, allowed: String| ScenarioError::Invalid {
        file: source.to_string(),
        key: key.to_string(),
        value: value.to_string(),
        allowed,
    };
    for (key, v) in [
        ("simulation.horizon", sim.horizon),
        ("simulation.step", sim.step),
        ("simulation.output_interval", sim.output_interval),
        ("simulation.divergence_bound", sim.divergence_bound),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(key, v, "a finite number > 0".into()));
        }
    }
    let rk4 = sim.integrator == IntegratorName::Rk4;
    if !rk4 {
        for (key, v) in [("simulation.rtol", sim.rtol), ("simulation.atol", sim.atol)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(key, v, "a finite number > 0 (a tolerance of dopri5)".into()));
            }
        }
        if sim.sample_period != 0.0 {
            return Err(bad(
                "simulation.sample_period",
                sim.sample_period,
                "0 with integrator = \"dopri5\" (sampled-data control needs rk4)".into(),
            ));
        }
    }
    if sim.step > sim.horizon || sim.horizon / sim.step > 1e9 {
        return Err(bad(
            "simulation.step",
            sim.step,
            format!("between horizon / 1e9 and the horizon {} s", sim.horizon),
        ));
    }
    if sim.horizon / sim.output_interval > 1e6 {
        return Err(bad(
            "simulation.output_interval",
            sim.output_interval,
            format!("at least horizon / 1e6 = {:e} s", sim.horizon / 1e6),
        ));
    }
    if sim.output_interval < sim.step * (1.0 - 1e-9) || (rk4 && !is_multiple(sim.output_interval, sim.step)) {
        return Err(bad(
            "simulation.output_interval",
            sim.output_interval,
            if rk4 {
                format!("an integer multiple of the step {} s", sim.step)
            } else {
                format!("at least the step {} s", sim.step)
            },
        ));
    }
    if !(sim.sample_period.is_finite() && sim.sample_period >= 0.0)
        || (sim.sample_period > 0.0 && !is_multiple(sim.sample_period, sim.step))
    {
        return Err(bad(
            "simulation.sample_period",
            sim.sample_period,
            format!("0 (continuous) or an integer multiple of the step {} s", sim.step),
        ));
    }
    for (i, w) in metrics.windows.iter().enumerate() {
        if !(w.start.is_finite() && w.start >= 0.0 && w.start < w.end && w.end <= sim.horizon) {
            return Err(bad(
                &format!("metrics.windows[{i}]"),
                w.start,
                format!("start >= 0 before end, end <= the horizon {} s", sim.horizon),
            ));
        }
        if metrics.windows[..i].iter().any(|o| o.name == w.name) {
            return Err(ScenarioError::Invalid {
                file: source.to_string(),
                key: format!("metrics.windows[{i}].name"),
                value: format!("\"{}\"", w.name),
                allowed: "a name no other window has".into(),
            });
        }
    }
    Ok(())
}
