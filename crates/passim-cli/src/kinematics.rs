//! `passim kinematics`: one frame's position, rotation, reduced Jacobian and bias at one
//! state, as JSON (docs/task-space.md).

use std::path::Path;

use passim::model::urdf::UrdfOptions;
use passim::model::{urdf, FrameKinematics, Frames};
use passim::{MobileManipulator, ModelKind};
use serde_json::{json, Value};

use crate::dynamics::{parse_params, parse_vector, parse_wheels, Q_NAMES, V_NAMES};
use crate::UsageError;

/// The frame `passim kinematics` reports unless `--frame` names another.
pub const DEFAULT_FRAME: &str = "end_effector";

/// The options of `passim kinematics`.
pub struct KinematicsArgs<'a> {
    /// `--model` (ignored with `--urdf`).
    pub model: &'a str,
    /// `--urdf`.
    pub urdf: Option<&'a Path>,
    /// `--frame`.
    pub frame: &'a str,
    /// `--q`.
    pub q: &'a str,
    /// `--v`.
    pub v: &'a str,
    /// `--param` settings (closed-form models).
    pub params: &'a [String],
    /// `--wheels` (with `--urdf`).
    pub wheels: Option<&'a str>,
    /// `--wheel-radius` (with `--urdf`).
    pub wheel_radius: Option<f64>,
}

fn rows(nr: usize, nc: usize, m: impl Fn(usize, usize) -> f64) -> Value {
    Value::Array(
        (0..nr)
            .map(|i| json!((0..nc).map(|j| m(i, j)).collect::<Vec<_>>()))
            .collect(),
    )
}

/// The frame's JSON fields, or an error if a result is not finite.
fn frame_fields(f: &FrameKinematics) -> Result<[(&'static str, Value); 4], UsageError> {
    let results: [(&str, &[f64]); 4] = [
        ("position", f.position.as_slice()),
        ("rotation", f.rotation.as_slice()),
        ("jacobian", f.jacobian.as_slice()),
        ("bias", f.bias.as_slice()),
    ];
    for (name, values) in results {
        if values.iter().any(|x| !x.is_finite()) {
            return Err(UsageError(format!(
                "--q, --v: `{name}` is not finite at this state \
                 (expected inputs small enough that every result is a finite number)"
            )));
        }
    }
    let n = f.jacobian.ncols();
    Ok([
        ("position", json!(f.position.as_slice())),
        ("rotation", rows(3, 3, |i, j| f.rotation[(i, j)])),
        ("jacobian", rows(6, n, |i, j| f.jacobian[(i, j)])),
        ("bias", json!(f.bias.as_slice())),
    ])
}

/// Computes the JSON object of `passim kinematics`: `frame`, the robot (`model` or `urdf`),
/// the names of `η` (the Jacobian's columns), `position`, `rotation` (rows), `jacobian`
/// (6 rows `[ṗ; ω]`, one column per entry of `η`) and `bias` (`J̇ η̇`).
pub fn kinematics_json(args: &KinematicsArgs) -> Result<Value, UsageError> {
    let mut out = serde_json::Map::new();
    out.insert("frame".into(), json!(args.frame));
    let fields = match args.urdf {
        Some(file) => {
            let wheels = args.wheels.map(parse_wheels).transpose()?;
            let options = UrdfOptions {
                wheels,
                wheel_radius: args.wheel_radius,
                ..UrdfOptions::default()
            };
            let robot = urdf::load(file, &options).map_err(|e| UsageError(format!("--urdf: {e}")))?;
            let eta_names: Vec<&str> = robot.coordinates().iter().map(String::as_str).collect();
            let q_names: Vec<&str> = ["x", "y", "θ"].into_iter().chain(eta_names.iter().copied()).collect();
            let q = parse_vector("--q", args.q, &q_names)?;
            let v = parse_vector("--v", args.v, &eta_names)?;
            let mut ws = robot.frame_workspace();
            let f = robot
                .frame(&mut ws, &q, &v, args.frame)
                .map_err(|e| UsageError(format!("--frame: {e}")))?;
            out.insert("urdf".into(), json!(file.display().to_string()));
            out.insert("coordinates".into(), json!(robot.coordinates()));
            frame_fields(f)?
        }
        None => {
            let kind = ModelKind::parse(args.model).map_err(|e| UsageError(format!("--model: {e}")))?;
            let q = parse_vector("--q", args.q, &Q_NAMES)?;
            let v = parse_vector("--v", args.v, &V_NAMES)?;
            let p = parse_params(args.params)?;
            let robot = MobileManipulator::new(kind, p.geometry());
            let mut ws = robot.frame_workspace();
            let f = robot
                .frame(&mut ws, &q, &v, args.frame)
                .map_err(|e| UsageError(format!("--frame: {e}")))?;
            out.insert("model".into(), json!(kind.name()));
            out.insert("coordinates".into(), json!(V_NAMES));
            frame_fields(f)?
        }
    };
    for (k, v) in fields {
        out.insert(k.into(), v);
    }
    Ok(Value::Object(out))
}
