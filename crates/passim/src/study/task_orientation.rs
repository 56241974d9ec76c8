//! `[task] orientation`: the reference orientation of the task frame (`"fixed"`: its
//! initial world orientation; `{ rpy = [roll, pitch, yaw] }`; `{ rows = [[…], […], […]] }`),
//! and the controllers' `lambda_orientation` that makes the task 6-D
//! (`docs/task-space.md`, `docs/model.md` §9).

use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::control::orientation::{rpy_rotation, OrientationTask};
use crate::model::spatial::Mat3;
use crate::{Frames, ScenarioError, TaskSection, UrdfRobot};

/// How far the rows of `orientation = { rows = … }` may be from a rotation
/// (`‖RᵀR − I‖_max`, and `det R > 0`); within it they are orthonormalised.
pub const ROTATION_TOLERANCE: f64 = 1e-6;

/// The reference orientation of `[task]`'s frame.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum OrientationSpec {
    /// `"fixed"`: hold the frame's world orientation at the initial state.
    Fixed,
    /// `{ rpy = [roll, pitch, yaw] }` (rad): `R_d = R_z(yaw) R_y(pitch) R_x(roll)`, as URDF.
    Rpy([f64; 3]),
    /// `{ rows = [[…], […], […]] }`: `R_d` by rows (the world coordinates of the frame's
    /// axes as columns).
    Rows([[f64; 3]; 3]),
}

/// The table form of [`OrientationSpec`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OrientationTable {
    rpy: Option<[f64; 3]>,
    rows: Option<[[f64; 3]; 3]>,
}

const EXPECTED: &str = "\"fixed\", { rpy = [roll, pitch, yaw] } or { rows = [[…], […], […]] }";

impl<'de> Deserialize<'de> for OrientationSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = OrientationSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<OrientationSpec, E> {
                match v {
                    "fixed" => Ok(OrientationSpec::Fixed),
                    other => Err(E::custom(format!(
                        "unknown orientation mode \"{other}\"; allowed: {EXPECTED}"
                    ))),
                }
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<OrientationSpec, A::Error> {
                let t = OrientationTable::deserialize(de::value::MapAccessDeserializer::new(map))?;
                match (t.rpy, t.rows) {
                    (Some(rpy), None) => Ok(OrientationSpec::Rpy(rpy)),
                    (None, Some(rows)) => Ok(OrientationSpec::Rows(rows)),
                    _ => Err(de::Error::custom(format!(
                        "an orientation has exactly one of `rpy` and `rows`; allowed: {EXPECTED}"
                    ))),
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl Serialize for OrientationSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        match self {
            Self::Fixed => s.serialize_str("fixed"),
            Self::Rpy(rpy) => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry("rpy", rpy)?;
                m.end()
            }
            Self::Rows(rows) => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry("rows", rows)?;
                m.end()
            }
        }
    }
}

impl OrientationSpec {
    /// Checks the numbers: finite, and `rows` a rotation to [`ROTATION_TOLERANCE`].
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming `task.orientation` of file `source`.
    pub fn validate(&self, source: &str) -> Result<(), ScenarioError> {
        let bad = |key: &str, value: String, allowed: &str| ScenarioError::Invalid {
            file: source.to_string(),
            key: format!("task.orientation.{key}"),
            value,
            allowed: allowed.to_string(),
        };
        match self {
            Self::Fixed => Ok(()),
            Self::Rpy(rpy) => match rpy.iter().position(|v| !v.is_finite()) {
                Some(i) => Err(bad(&format!("rpy[{i}]"), rpy[i].to_string(), "a finite angle (rad)")),
                None => Ok(()),
            },
            Self::Rows(rows) => {
                if let Some((i, k)) = (0..9).map(|x| (x / 3, x % 3)).find(|&(i, k)| !rows[i][k].is_finite()) {
                    return Err(bad(
                        &format!("rows[{i}][{k}]"),
                        rows[i][k].to_string(),
                        "a finite number",
                    ));
                }
                let m = rows_matrix(rows);
                let off = (m.transpose() * m - Mat3::identity()).abs().max();
                if off > ROTATION_TOLERANCE || m.determinant() <= 0.0 {
                    return Err(bad(
                        "rows",
                        format!("a matrix with ‖RᵀR − I‖ = {off:.3e}, det = {:.6}", m.determinant()),
                        &format!("a rotation: orthonormal rows to {ROTATION_TOLERANCE:e}, determinant +1"),
                    ));
                }
                Ok(())
            }
        }
    }

    /// `R_d`; `None` for [`Self::Fixed`] (it needs the initial state:
    /// the scenario replaces it by the rotation at the initial state).
    pub fn rotation(&self) -> Option<Mat3> {
        match self {
            Self::Fixed => None,
            Self::Rpy(rpy) => Some(rpy_rotation(*rpy)),
            Self::Rows(rows) => {
                let m = rows_matrix(rows);
                // The nearest rotation (rows within ROTATION_TOLERANCE of one).
                let r = nalgebra::Rotation3::from_matrix_eps(&m, 1e-15, 100, nalgebra::Rotation3::identity());
                Some(r.into_inner())
            }
        }
    }
}

fn rows_matrix(rows: &[[f64; 3]; 3]) -> Mat3 {
    Mat3::from_fn(|i, k| rows[i][k])
}

/// `task` with `orientation = "fixed"` replaced by the frame's world rotation (as rows) at
/// the initial configuration `q = [x, y, θ, η…]` of `robot`; other tasks as they are.
///
/// # Errors
/// [`ScenarioError::Invalid`] naming `task.frame` if the frame cannot be evaluated there.
pub(crate) fn with_initial_orientation(
    task: &TaskSection,
    robot: &UrdfRobot,
    q: &[f64],
    source: &str,
) -> Result<TaskSection, ScenarioError> {
    let mut out = task.clone();
    if out.orientation == Some(OrientationSpec::Fixed) {
        let mut ws = robot.frame_workspace();
        let f = robot
            .frame(&mut ws, q, &vec![0.0; q.len() - 3], &task.frame)
            .map_err(|e| ScenarioError::Invalid {
                file: source.to_string(),
                key: "task.frame".into(),
                value: format!("\"{}\"", task.frame),
                allowed: format!("a link of the robot ({e})"),
            })?;
        let r = f.rotation;
        out.orientation = Some(OrientationSpec::Rows(std::array::from_fn(|i| {
            std::array::from_fn(|k| r[(i, k)])
        })));
    }
    Ok(out)
}

/// The orientation part of run `key`'s task: `None` without `lambda_orientation`, else
/// [`OrientationTask`] with `[task]`'s (resolved) orientation.
///
/// # Errors
/// [`ScenarioError::Invalid`] for a `lambda_orientation` not finite and > 0, or without
/// `[task] orientation`.
pub(crate) fn orientation_task(
    task: &TaskSection,
    lambda_orientation: Option<f64>,
    source: &str,
    key: &str,
) -> Result<Option<OrientationTask>, ScenarioError> {
    let Some(lambda) = lambda_orientation else {
        return Ok(None);
    };
    if !(lambda.is_finite() && lambda > 0.0) {
        return Err(ScenarioError::Invalid {
            file: source.to_string(),
            key: format!("{key}.lambda_orientation"),
            value: lambda.to_string(),
            allowed: "a finite number > 0".into(),
        });
    }
    let rotation = task.orientation.as_ref().and_then(OrientationSpec::rotation);
    let Some(rotation) = rotation else {
        return Err(ScenarioError::Invalid {
            file: source.to_string(),
            key: "task.orientation".into(),
            value: "missing".into(),
            allowed: format!("an orientation ({EXPECTED}) for {key}.lambda_orientation"),
        });
    };
    Ok(Some(OrientationTask { rotation, lambda }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[derive(Debug, Deserialize, Serialize, PartialEq)]
    struct Holder {
        orientation: OrientationSpec,
    }

    fn parse(text: &str) -> Result<OrientationSpec, String> {
        toml::from_str::<Holder>(text)
            .map(|h| h.orientation)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn every_form_parses_and_writes_back() {
        let c = std::f64::consts::FRAC_1_SQRT_2;
        for (text, want) in [
            ("orientation = \"fixed\"", OrientationSpec::Fixed),
            ("orientation = { rpy = [0.1, 0.2, 0.3] }", OrientationSpec::Rpy([0.1, 0.2, 0.3])),
            (
                "orientation = { rows = [[0.7071067811865476, -0.7071067811865476, 0.0], [0.7071067811865476, 0.7071067811865476, 0.0], [0.0, 0.0, 1.0]] }",
                OrientationSpec::Rows([[c, -c, 0.0], [c, c, 0.0], [0.0, 0.0, 1.0]]),
            ),
        ] {
            let spec = parse(text).unwrap();
            assert_eq!(spec, want);
            let back = toml::to_string(&Holder { orientation: spec.clone() }).unwrap();
            assert_eq!(parse(&back).unwrap(), spec, "{back}");
        }
        let e = parse("orientation = \"upright\"").unwrap_err();
        assert!(e.contains("unknown orientation mode \"upright\""), "{e}");
    }

    #[test]
    fn rows_near_a_rotation_are_orthonormalised() {
        // A 45° turn about z rounded to four digits is 1e-5 off a rotation: refused.
        let d = (0.5f64.sqrt() * 1e4).floor() / 1e4;
        let rough = OrientationSpec::Rows([[d, -d, 0.0], [d, d, 0.0], [0.0, 0.0, 1.0]]);
        assert!(rough.validate("t.toml").is_err());
        let r = rpy_rotation([0.3, -0.2, 1.0]);
        let near = OrientationSpec::Rows(std::array::from_fn(|i| std::array::from_fn(|k| r[(i, k)] + 1e-8)));
        near.validate("t.toml").unwrap();
        let m = near.rotation().unwrap();
        assert_abs_diff_eq!(m.transpose() * m, Mat3::identity(), epsilon = 1e-14);
        assert_abs_diff_eq!(m, r, epsilon = 1e-7);
        assert_eq!(OrientationSpec::Fixed.rotation(), None);
        assert_abs_diff_eq!(
            OrientationSpec::Rpy([0.3, -0.2, 1.0]).rotation().unwrap(),
            r,
            epsilon = 0.0
        );
    }
}
