//! `[[payload]]`: a point mass attached to a link at `start`, unknown to the controllers,
//! on every robot.
//!
//! On a URDF robot it adds the point mass's 10 inertial parameters to its body's. The
//! closed-form models' `α` has no first moments, so there a payload is the change of `α`
//! that gives the point mass's kinetic and potential energy exactly, where one exists
//! (`docs/model.md`, "Payloads on the closed-form models"). Their links and link frames
//! are those of `robots/paper-rigid.urdf`: `base` (origin at the axle midpoint),
//! `link1` (origin there, `z` up its axis), `link2` (origin at joint 2, `x` along the
//! link). For a mass `m`:
//!
//! | link | point | model | change of `α` |
//! |---|---|---|---|
//! | `base`, `link1` | `[0, 0, z]` (on the vertical axis) | both | `Δm_p = m` (it moves with the base) |
//! | `link2` | `[d, 0, 0]` (on the link's axis) | `rigid` | `Δm_2 = 2 m d / l2`, `Δm_p = m − Δm_2`, `ΔI_2 = m d (d − l2/2)` |
//!
//! Any other point is refused with the reason: off an axis it would need first moments,
//! and the `paper` model's energies (eqs. 10–11) are not those of a rigid link 2 (its mass
//! moves with the tip in `T` and sits at mid-length in `V`).

use serde::{Deserialize, Serialize};

use crate::{Alpha, Geometry, ModelKind, ScenarioError};

/// `[[payload]]`: a point mass attached to a link at `start`, unknown to the controllers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// A link of the robot: a body, or a link merged into one by fixed joints (the
    /// payload is then on that body, at the point carried over from the link's frame).
    pub link: String,
    /// Mass (kg).
    pub mass: f64,
    /// Where, in the link's frame (m).
    #[serde(default)]
    pub point: [f64; 3],
    /// Time it is attached (s).
    pub start: f64,
}

/// The links of the closed-form models (those of `robots/paper-rigid.urdf`).
pub const CLOSED_FORM_LINKS: [&str; 3] = ["base", "link1", "link2"];

/// The change of `α` of payload `p` (`payload[i]` in `file`) on the closed-form model
/// `kind` with `geometry`; mass, point and link checked.
pub(crate) fn closed_form_step(
    file: &str,
    i: usize,
    p: &Payload,
    kind: ModelKind,
    geometry: &Geometry,
) -> Result<Alpha, ScenarioError> {
    let bad = |key: &str, value: String, allowed: String| ScenarioError::Invalid {
        file: file.to_string(),
        key: format!("payload[{i}].{key}"),
        value,
        allowed,
    };
    if !(p.mass.is_finite() && p.mass > 0.0) {
        return Err(bad("mass", p.mass.to_string(), "a finite mass > 0 (kg)".into()));
    }
    for (k, c) in p.point.iter().enumerate() {
        if !c.is_finite() {
            return Err(bad(&format!("point[{k}]"), c.to_string(), "a finite number (m)".into()));
        }
    }
    let point = || format!("[{}, {}, {}]", p.point[0], p.point[1], p.point[2]);
    let [x, y, z] = p.point;
    let m = p.mass;
    let mut delta = Alpha::zeros();
    match p.link.as_str() {
        "base" | "link1" => {
            if x != 0.0 || y != 0.0 {
                return Err(bad(
                    "point",
                    point(),
                    format!(
                        "a point on {}'s vertical axis, [0, 0, z]: α has no first moments to place a mass off it \
                         (robots/paper-rigid.urdf carries it anywhere)",
                        p.link
                    ),
                ));
            }
            delta[0] = m;
        }
        "link2" if kind == ModelKind::Paper => {
            return Err(bad(
                "link",
                "`link2`".into(),
                "base or link1 on model `paper`: its energies (eqs. 10–11) move link 2's mass with the tip in T \
                 and hold it at mid-length in V, so no point mass on link 2 is a change of α (model = \"rigid\" \
                 or robots/paper-rigid.urdf carries it)"
                    .into(),
            ));
        }
        "link2" => {
            if y != 0.0 || z != 0.0 {
                return Err(bad(
                    "point",
                    point(),
                    "a point on link2's axis, [d, 0, 0]: α has no first moments to place a mass off it \
                     (robots/paper-rigid.urdf carries it anywhere)"
                        .into(),
                ));
            }
            let l2 = geometry.l2;
            let m2 = 2.0 * m * x / l2;
            delta[0] = m - m2;
            delta[2] = m2;
            delta[5] = m * x * (x - 0.5 * l2);
        }
        other => {
            return Err(bad(
                "link",
                format!("`{other}`"),
                format!(
                    "one of {} (the links of robots/paper-rigid.urdf)",
                    CLOSED_FORM_LINKS.join(", ")
                ),
            ));
        }
    }
    Ok(delta)
}
