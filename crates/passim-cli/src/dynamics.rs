//! `passim dynamics`: the model's matrices at one state, as JSON.

use std::path::Path;

use passim::model::urdf;
use passim::model::urdf::UrdfOptions;
use passim::nalgebra::DMatrix;
use passim::{MobileManipulator, ModelKind, Parameters, Vector4, Vector5};
use serde_json::{json, Value};

use crate::UsageError;

/// The entries of `--q`, in order.
pub const Q_NAMES: [&str; 5] = ["x", "y", "θ", "θ1", "θ2"];
/// The entries of `--v`.
pub const V_NAMES: [&str; 4] = ["ωr", "ωl", "ω1", "ω2"];
/// The entries of `--tau`.
pub const TAU_NAMES: [&str; 4] = ["τr", "τl", "τ1", "τ2"];

/// Parses a comma-separated list of finite numbers for argument `arg`, one per name of
/// `names`. Messages count entries from 1 and name the coordinate.
pub fn parse_vector(arg: &str, text: &str, names: &[&str]) -> Result<Vec<f64>, UsageError> {
    let n = names.len();
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != n {
        return Err(UsageError(format!(
            "{arg}: expected {n} comma-separated numbers ({}), got {} in {text:?}",
            names.join(","),
            parts.len()
        )));
    }
    parts
        .iter()
        .zip(names)
        .enumerate()
        .map(|(i, (p, name))| {
            let k = i + 1;
            let v: f64 = p
                .parse()
                .map_err(|_| UsageError(format!("{arg}: entry {k} of {n} ({name}) = {p:?} is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(UsageError(format!(
                    "{arg}: entry {k} of {n} ({name}) = {p:?} is {v}: expected a finite number"
                )))
            }
        })
        .collect()
}

/// Applies `NAME=VALUE` settings to the default parameters.
pub fn parse_params(settings: &[String]) -> Result<Parameters, UsageError> {
    let mut p = Parameters::default();
    for s in settings {
        let Some((name, value)) = s.split_once('=') else {
            return Err(UsageError(format!("--param: expected NAME=VALUE, got {s:?}")));
        };
        let name = name.trim();
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| UsageError(format!("--param {name}: {value:?} is not a number")))?;
        p.set(name, v).map_err(|e| UsageError(format!("--param {name}: {e}")))?;
    }
    Ok(p)
}

fn rows<const R: usize, const C: usize>(m: &passim::nalgebra::SMatrix<f64, R, C>) -> Value {
    Value::Array(
        (0..R)
            .map(|i| json!((0..C).map(|j| m[(i, j)]).collect::<Vec<_>>()))
            .collect(),
    )
}

fn vector<const R: usize>(v: &passim::nalgebra::SVector<f64, R>) -> Value {
    json!(v.iter().copied().collect::<Vec<_>>())
}

/// Computes the JSON object of `passim dynamics`.
pub fn dynamics_json(model: &str, q: &str, v: &str, tau: Option<&str>, params: &[String]) -> Result<Value, UsageError> {
    let kind = ModelKind::parse(model).map_err(|e| UsageError(format!("--model: {e}")))?;
    let q = Vector5::from_column_slice(&parse_vector("--q", q, &Q_NAMES)?);
    let v = Vector4::from_column_slice(&parse_vector("--v", v, &V_NAMES)?);
    let tau = match tau {
        Some(t) => Vector4::from_column_slice(&parse_vector("--tau", t, &TAU_NAMES)?),
        None => Vector4::zeros(),
    };
    let p = parse_params(params)?;
    let robot = MobileManipulator::new(kind, p.geometry());
    let alpha = p.alpha();
    let s = robot.s_matrix(&q);
    let full = robot.full(&q, &(s * v), &alpha);
    let red = robot.reduced(&q, &v, &alpha);
    let vdot = robot
        .forward_dynamics(&q, &v, &alpha, &tau)
        .map_err(|e| UsageError(format!("--q, --param: at this state and these parameters: {e}")))?;
    // serde_json writes a non-finite number as `null`: refuse instead of printing a
    // matrix with holes (finite but huge inputs can overflow).
    let results: [(&str, &[f64]); 8] = [
        ("M", full.m.as_slice()),
        ("C", full.c.as_slice()),
        ("G", full.g.as_slice()),
        ("S", s.as_slice()),
        ("D", red.d.as_slice()),
        ("F", red.f.as_slice()),
        ("N", red.n.as_slice()),
        ("vdot", vdot.as_slice()),
    ];
    for (name, values) in results {
        if values.iter().any(|x| !x.is_finite()) {
            return Err(UsageError(format!(
                "--q, --v, --tau, --param: `{name}` is not finite at this state and these parameters \
                 (expected inputs small enough that every result is a finite number)"
            )));
        }
    }
    Ok(json!({
        "model": kind.name(),
        "M": rows(&full.m),
        "C": rows(&full.c),
        "G": vector(&full.g),
        "S": rows(&s),
        "D": rows(&red.d),
        "F": rows(&red.f),
        "N": vector(&red.n),
        "vdot": vector(&vdot),
    }))
}

fn dmatrix_rows(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| json!((0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<_>>()))
            .collect(),
    )
}

/// Parses `--wheels RIGHT,LEFT` (`passim dynamics --urdf`, `passim check`).
pub fn parse_wheels(text: &str) -> Result<[String; 2], UsageError> {
    match text.split(',').map(str::trim).collect::<Vec<_>>().as_slice() {
        [right, left] if !right.is_empty() && !left.is_empty() => Ok([right.to_string(), left.to_string()]),
        _ => Err(UsageError(format!(
            "--wheels: expected two joint names RIGHT,LEFT, got {text:?}"
        ))),
    }
}

/// Computes the JSON object of `passim dynamics --urdf FILE`: the names of `η`, `D`, `F`,
/// `N`, `h = F v + N` and `v̇` at `q = [x, y, θ, η…]`, `v = η̇`.
pub fn urdf_dynamics_json(
    file: &Path,
    q: &str,
    v: &str,
    tau: Option<&str>,
    wheels: Option<&str>,
    wheel_radius: Option<f64>,
) -> Result<Value, UsageError> {
    let wheels = wheels.map(parse_wheels).transpose()?;
    let options = UrdfOptions {
        wheels,
        wheel_radius,
        ..UrdfOptions::default()
    };
    let robot = urdf::load(file, &options).map_err(|e| UsageError(format!("--urdf: {e}")))?;
    let n = robot.n();
    let eta_names: Vec<&str> = robot.coordinates().iter().map(String::as_str).collect();
    let q_names: Vec<&str> = ["x", "y", "θ"].into_iter().chain(eta_names.iter().copied()).collect();
    let q = parse_vector("--q", q, &q_names)?;
    let v = parse_vector("--v", v, &eta_names)?;
    let tau = match tau {
        Some(t) => parse_vector("--tau", t, &eta_names)?,
        None => vec![0.0; n],
    };
    let mut ws = robot.workspace();
    let gravity = robot.dynamics(&mut ws, &q, &v).n.clone();
    let f = robot.coriolis(&mut ws, &q, &v).clone();
    let vdot = robot
        .forward_dynamics(&mut ws, &q, &v, &tau)
        .map_err(|e| UsageError(format!("--q: at this state: {e}")))?
        .clone();
    let red = &ws.reduced;
    let results: [(&str, &[f64]); 5] = [
        ("D", red.d.as_slice()),
        ("F", f.as_slice()),
        ("N", gravity.as_slice()),
        ("h", red.h.as_slice()),
        ("vdot", vdot.as_slice()),
    ];
    for (name, values) in results {
        if values.iter().any(|x| !x.is_finite()) {
            return Err(UsageError(format!(
                "--q, --v, --tau: `{name}` is not finite at this state \
                 (expected inputs small enough that every result is a finite number)"
            )));
        }
    }
    Ok(json!({
        "urdf": file.display().to_string(),
        "coordinates": robot.coordinates(),
        "D": dmatrix_rows(&red.d),
        "F": dmatrix_rows(&f),
        "N": json!(gravity.as_slice()),
        "h": json!(red.h.as_slice()),
        "vdot": json!(vdot.as_slice()),
    }))
}
