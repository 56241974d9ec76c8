//! `passim check`: every problem a URDF file has for passim, not only the first one that
//! [`super::urdf::parse`] refuses, and the smallest repair of its inertias
//! (`docs/urdf-check.md`).
//!
//! The findings reuse the loader's messages: an [`Severity::Error`] is what the loader
//! refuses (or, for `D` singular at `q = 0`, what makes every simulation fail), a
//! [`Severity::Warning`] what it accepts but is probably wrong, an [`Severity::Info`]
//! what it found (the wheels).

use std::fmt;

use nalgebra::SymmetricEigen;

use super::prescan::{XmlIndex, INERTIA_ATTRIBUTES};
use super::spatial::Mat3;
use super::urdf::{self, Checker, UrdfError, UrdfOptions};

/// Radius (m) of the solid sphere that [`repair`] gives a point mass: `I = 2/5 m r²` on
/// the diagonal (1 cm: a small part at a flange).
pub const POINT_MASS_RADIUS: f64 = 0.01;

/// Smallest principal moment [`repair`] leaves, relative to the largest.
pub const RELATIVE_FLOOR: f64 = 1e-6;

/// How serious a [`Finding`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Severity {
    /// The loader refuses the file, or its simulations cannot run.
    Error,
    /// Accepted, but probably not what the file means.
    Warning,
    /// What was found (the wheels and their radius).
    Info,
}

impl Severity {
    /// `error`, `warning` or `info`.
    pub fn name(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Info => "info",
        }
    }
}

/// One problem (or fact) of a URDF file.
#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    /// How serious it is.
    pub severity: Severity,
    /// The line (from 1) of the link or joint concerned, when there is one.
    pub line: Option<u32>,
    /// What it is, naming the link or joint and the numbers (without the file's name).
    pub message: String,
}

impl fmt::Display for Finding {
    /// `line N: severity: message`, or `severity: message` without a line.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "line {line}: {}: {}", self.severity.name(), self.message),
            None => write!(f, "{}: {}", self.severity.name(), self.message),
        }
    }
}

/// The message of a loader error without the leading `file: `.
fn message(e: &UrdfError, file: &str) -> String {
    let m = e.to_string();
    m.strip_prefix(&format!("{file}: ")).map(String::from).unwrap_or(m)
}

/// Lists every problem of the URDF text `text` (`file` names it) read with `options`.
/// An error is returned, as by [`urdf::parse`], only when the text cannot be read as a
/// URDF at all: not XML, xacro, or a document `urdf-rs` cannot parse.
pub fn check(text: &str, file: &str, options: &UrdfOptions) -> Result<Vec<Finding>, UrdfError> {
    let (doc, index) = urdf::read(text, file)?;
    let mut findings = Vec::new();
    let mut sanitised = doc.clone();
    let checker = Checker { file };
    let link_line = |name: &str| index.link_lines.get(name).copied();
    let joint_line = |name: &str| index.joint_lines.get(name).copied();
    let error = |line, e: &UrdfError| Finding {
        severity: Severity::Error,
        line,
        message: message(e, file),
    };
    let warning = |line, message: String| Finding {
        severity: Severity::Warning,
        line,
        message,
    };
    for (k, link) in doc.links.iter().enumerate() {
        let line = index.inertias.get(&link.name).map(|s| s.line).or(link_line(&link.name));
        match checker.inertia(link) {
            Err(e) => {
                findings.push(error(line, &e));
                // The rest of the checks on the repaired inertia (what `--repair` writes).
                if let Some(repaired) = repaired_inertia(link.inertial.mass.value, &inertia_values(link)) {
                    set_inertia(&mut sanitised.links[k], &repaired);
                }
            }
            Ok(_) => {
                let i = inertia_values(link);
                if link.inertial.mass.value == 0.0 && i.iter().any(|&x| x != 0.0) {
                    findings.push(warning(
                        line,
                        format!(
                            "link `{}` has a rotational inertia but zero mass (a body with inertia has mass)",
                            link.name
                        ),
                    ));
                }
            }
        }
    }
    for (k, joint) in doc.joints.iter().enumerate() {
        let line = joint_line(&joint.name);
        let name = &joint.name;
        use urdf_rs::JointType as T;
        match joint.joint_type {
            T::Floating | T::Planar | T::Spherical => {
                findings.push(error(
                    line,
                    &UrdfError::UnsupportedJoint {
                        file: file.to_string(),
                        joint: name.clone(),
                        kind: urdf::joint_type_name(&joint.joint_type),
                    },
                ));
                sanitised.joints[k].joint_type = T::Fixed;
            }
            T::Revolute | T::Prismatic => {
                let lim = &joint.limit;
                if !index.joints_with_limit.contains(name) {
                    findings.push(warning(
                        line,
                        format!(
                            "joint `{name}` ({}) has no <limit>: URDF requires one; read as lower = upper = 0, \
                             effort = velocity = 0",
                            urdf::joint_type_name(&joint.joint_type)
                        ),
                    ));
                } else {
                    if lim.lower > lim.upper {
                        findings.push(Finding {
                            severity: Severity::Error,
                            line,
                            message: format!(
                                "joint `{name}`: limit lower = {} > upper = {}: expected lower <= upper",
                                lim.lower, lim.upper
                            ),
                        });
                    }
                    for (what, value) in [("velocity", lim.velocity), ("effort", lim.effort)] {
                        if value <= 0.0 {
                            findings.push(warning(
                                line,
                                format!("joint `{name}`: limit {what} = {value}: expected a limit > 0"),
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
        if let Some(m) = &joint.mimic {
            findings.push(error(
                line,
                &UrdfError::Mimic {
                    file: file.to_string(),
                    joint: name.clone(),
                    mimicked: m.joint.clone(),
                },
            ));
            sanitised.joints[k].mimic = None;
        }
    }
    let reported: Vec<String> = findings.iter().map(|f| f.message.clone()).collect();
    match urdf::build(&sanitised, file, options) {
        Ok(robot) => {
            let w = &robot.wheels;
            let [right, left] = w.bodies.map(|b| robot.multibody.bodies[b].joint.clone());
            let from = match options.wheel_radius {
                Some(_) => "given",
                None => "the wheel centres' height above the root frame",
            };
            findings.push(Finding {
                severity: Severity::Info,
                line: None,
                message: format!(
                    "wheels: right `{right}`, left `{left}`, radius {} m ({from}), {} m apart",
                    w.radius,
                    (w.centres[0] - w.centres[1]).norm()
                ),
            });
            let massless = urdf::massless_subtrees(&robot);
            let none_massless = massless.is_empty();
            for e in &massless {
                let line = match e {
                    UrdfError::MasslessSubtree { joint, .. } => joint_line(joint),
                    _ => None,
                };
                findings.push(error(line, e));
            }
            if none_massless {
                let mut ws = robot.workspace();
                let q = vec![0.0; robot.nq()];
                let v = vec![0.0; robot.n()];
                if let Err(e) = robot.forward_dynamics(&mut ws, &q, &v, &v) {
                    findings.push(Finding {
                        severity: Severity::Error,
                        line: None,
                        message: format!("at q = 0: {e}: every simulation would fail"),
                    });
                }
            }
        }
        Err(e) => {
            let line = error_line(&e, &index);
            let m = message(&e, file);
            if !reported.contains(&m) {
                findings.push(error(line, &e));
            }
            findings.push(Finding {
                severity: Severity::Info,
                line: None,
                message: "the wheels, the massless subtrees and D were not checked: fix the errors above first"
                    .to_string(),
            });
        }
    }
    Ok(findings)
}

/// The line of the link or joint a loader error names.
fn error_line(e: &UrdfError, index: &XmlIndex) -> Option<u32> {
    match e {
        UrdfError::BadInertia { link, .. } => index.link_lines.get(link).copied(),
        UrdfError::UnknownLink { joint, .. }
        | UrdfError::UnsupportedJoint { joint, .. }
        | UrdfError::Mimic { joint, .. }
        | UrdfError::MasslessSubtree { joint, .. } => index.joint_lines.get(joint).copied(),
        UrdfError::BadNumber { element, .. } => {
            let name = element.split('`').nth(1)?;
            if element.starts_with("link") {
                index.link_lines.get(name).copied()
            } else {
                index.joint_lines.get(name).copied()
            }
        }
        _ => None,
    }
}

fn inertia_values(link: &urdf_rs::Link) -> [f64; 6] {
    let i = &link.inertial.inertia;
    [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz]
}

fn set_inertia(link: &mut urdf_rs::Link, v: &[f64; 6]) {
    let i = &mut link.inertial.inertia;
    [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz] = *v;
}

fn matrix(v: &[f64; 6]) -> Mat3 {
    let [xx, xy, xz, yy, yz, zz] = *v;
    Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// Principal moments, ascending.
fn moments(v: &[f64; 6]) -> [f64; 3] {
    let mut ev = SymmetricEigen::new(matrix(v)).eigenvalues;
    ev.as_mut_slice().sort_by(f64::total_cmp);
    [ev[0], ev[1], ev[2]]
}

/// The smallest valid rotational inertia `[ixx, ixy, ixz, iyy, iyz, izz]` for a link of
/// mass `m` whose inertia `v` is not a rigid body's, in the same frame (that of the
/// `<inertial><origin>`); `None` for a mass or values that are not finite or a negative
/// mass (no repair guesses a number).
///
/// The rule: with principal moments `λ1 ≤ λ2 ≤ λ3` and axes `V` (`I = V diag(λ) Vᵀ`),
/// - no positive moment (`λ3 ≤ 0`): a point mass (`m > 0`) becomes a solid sphere of
///   radius [`POINT_MASS_RADIUS`], `2/5 m r²` on the diagonal; a massless link gets zero;
/// - otherwise `λ1` and `λ2` are raised to at least [`RELATIVE_FLOOR`] `· λ3`, and if
///   then `λ1 + λ2 < λ3` both are raised by half the shortfall (the smallest increase in
///   the least-squares sense that meets the triangle inequality; `λ3` is kept), and the
///   moments are rotated back: `I' = V diag(λ') Vᵀ`.
pub fn repaired_inertia(m: f64, v: &[f64; 6]) -> Option<[f64; 6]> {
    if !(m.is_finite() && m >= 0.0 && v.iter().all(|x| x.is_finite())) {
        return None;
    }
    let eig = SymmetricEigen::new(matrix(v));
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let [l1, l2, l3] = order.map(|k| eig.eigenvalues[k]);
    if l3 <= 0.0 {
        let i = if m > 0.0 {
            0.4 * m * POINT_MASS_RADIUS * POINT_MASS_RADIUS
        } else {
            0.0
        };
        return Some([i, 0.0, 0.0, i, 0.0, i]);
    }
    let floor = RELATIVE_FLOOR * l3;
    let (mut a, mut b) = (l1.max(floor), l2.max(floor));
    let shortfall = l3 - a - b;
    if shortfall > 0.0 {
        a += 0.5 * shortfall;
        b += 0.5 * shortfall;
    }
    let mut lambda = eig.eigenvalues;
    lambda[order[0]] = a;
    lambda[order[1]] = b;
    lambda[order[2]] = l3;
    let r = eig.eigenvectors * Mat3::from_diagonal(&lambda) * eig.eigenvectors.transpose();
    let s = (r + r.transpose()) * 0.5;
    Some([s[(0, 0)], s[(0, 1)], s[(0, 2)], s[(1, 1)], s[(1, 2)], s[(2, 2)]])
}

/// One inertia that [`repair`] replaced.
#[derive(Clone, Debug, PartialEq)]
pub struct InertiaRepair {
    /// The link.
    pub link: String,
    /// Line (from 1) of its `<inertia>` element.
    pub line: u32,
    /// Its mass (kg).
    pub mass: f64,
    /// The published `[ixx, ixy, ixz, iyy, iyz, izz]` (kg·m²).
    pub before: [f64; 6],
    /// The repaired values ([`repaired_inertia`]).
    pub after: [f64; 6],
}

impl InertiaRepair {
    /// Principal moments before the repair, ascending.
    pub fn moments_before(&self) -> [f64; 3] {
        moments(&self.before)
    }

    /// Principal moments after the repair, ascending.
    pub fn moments_after(&self) -> [f64; 3] {
        moments(&self.after)
    }
}

/// A number as [`repair`] writes it: the shortest text that reads back as the same
/// `f64`, in exponent form when very small or large (`0`, `0.06`, `4e-6`).
pub fn number(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else if (1e-4..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `exact` rounded to the fewest significant digits (the same for all six) that stay
/// within `1e-9` of the largest principal moment of it and that the loader accepts for
/// `link`: `0.06`, not `0.060000000000000005`.
fn shortest_valid(link: &urdf_rs::Link, exact: &[f64; 6]) -> [f64; 6] {
    let scale = moments(exact)[2].abs();
    let checker = Checker { file: "" };
    for digits in 1..17 {
        let rounded = exact.map(|x| format!("{x:.*e}", digits - 1).parse::<f64>().unwrap_or(x));
        let close = rounded.iter().zip(exact).all(|(r, x)| (r - x).abs() <= 1e-9 * scale);
        let mut candidate = link.clone();
        set_inertia(&mut candidate, &rounded);
        if close && checker.inertia(&candidate).is_ok() {
            return rounded;
        }
    }
    *exact
}

/// The URDF text `text` with every inertia that the loader refuses as not a rigid body's
/// (not positive semi-definite, against the triangle inequality, a point mass) replaced
/// by [`repaired_inertia`] (rounded to the fewest digits that stay within `1e-9` of it,
/// relative to its largest moment, and that the loader accepts). Only the values of the changed `<inertia>` attributes are
/// rewritten (an attribute whose value does not change keeps its text), so the rest of
/// the file is byte for byte the same. Returns the text and the repairs, in the file's
/// order; an error when the text cannot be read as a URDF (as [`check`]).
pub fn repair(text: &str, file: &str) -> Result<(String, Vec<InertiaRepair>), UrdfError> {
    let (doc, index) = urdf::read(text, file)?;
    let checker = Checker { file };
    let mut edits = Vec::new();
    let mut repairs = Vec::new();
    for link in &doc.links {
        if !matches!(checker.inertia(link), Err(UrdfError::BadInertia { .. })) {
            continue;
        }
        let Some(span) = index.inertias.get(&link.name) else {
            continue;
        };
        let before = inertia_values(link);
        let Some(exact) = repaired_inertia(link.inertial.mass.value, &before) else {
            continue;
        };
        let after = shortest_valid(link, &exact);
        for k in 0..INERTIA_ATTRIBUTES.len() {
            if let Some(range) = &span.values[k] {
                if after[k] != before[k] {
                    edits.push((range.clone(), number(after[k])));
                }
            }
        }
        repairs.push(InertiaRepair {
            link: link.name.clone(),
            line: span.line,
            mass: link.inertial.mass.value,
            before,
            after,
        });
    }
    edits.sort_by_key(|(range, _)| std::cmp::Reverse(range.start));
    let mut out = text.to_string();
    for (range, value) in edits {
        out.replace_range(range, &value);
    }
    Ok((out, repairs))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn is_rigid(v: &[f64; 6]) -> bool {
        let [a, b, c] = moments(v);
        a >= 0.0 && a + b >= c * (1.0 - 1e-12)
    }

    #[test]
    fn repair_raises_the_small_moments_to_the_triangle_inequality() {
        // Principal moments (0.01, 0.01, 0.12) about x, y, z: raised to (0.06, 0.06, 0.12).
        let r = repaired_inertia(2.0, &[0.01, 0.0, 0.0, 0.01, 0.0, 0.12]).unwrap();
        for (got, want) in r.iter().zip([0.06, 0.0, 0.0, 0.06, 0.0, 0.12]) {
            assert_relative_eq!(*got, want, epsilon = 1e-15, max_relative = 1e-12);
        }
        assert!(is_rigid(&r));
    }

    #[test]
    fn repair_of_an_indefinite_inertia_keeps_its_axes_and_largest_moment() {
        // TIAGo's antenna: principal moments about (−3.5e-8, 3.5e-8, 9.1e-8).
        let published = [2.371e-8, 6.119e-8, 1.179e-8, 2.833e-8, 7.74e-9, 3.849e-8];
        let before = moments(&published);
        assert!(before[0] < 0.0);
        let r = repaired_inertia(1e-6, &published).unwrap();
        let after = moments(&r);
        assert!(is_rigid(&r), "{after:?}");
        assert_relative_eq!(after[2], before[2], max_relative = 1e-9);
        assert_relative_eq!(after[0] + after[1], after[2], max_relative = 1e-9);
        // Both small moments raised by the same amount: their difference is kept.
        let floored = before[0].max(RELATIVE_FLOOR * before[2]);
        assert_relative_eq!(after[1] - after[0], before[1] - floored, max_relative = 1e-6);
    }

    #[test]
    fn a_point_mass_becomes_a_small_sphere_and_bad_numbers_are_left() {
        let r = repaired_inertia(0.1, &[0.0; 6]).unwrap();
        // 2/5 · 0.1 kg · (1 cm)² = 4e-6 kg·m², TIAGo's hand repair of its wrist links.
        for k in [0, 3, 5] {
            assert_relative_eq!(r[k], 4e-6, max_relative = 1e-12);
        }
        assert_eq!([r[1], r[2], r[4]], [0.0; 3]);
        assert_eq!(
            repaired_inertia(0.0, &[-1.0, 0.0, 0.0, -1.0, 0.0, -1.0]),
            Some([0.0; 6])
        );
        assert_eq!(repaired_inertia(-1.0, &[1.0, 0.0, 0.0, 1.0, 0.0, 1.0]), None);
        assert_eq!(repaired_inertia(1.0, &[f64::NAN, 0.0, 0.0, 1.0, 0.0, 1.0]), None);
    }

    #[test]
    fn numbers_read_back_as_the_same_value() {
        for x in [0.0, 4e-6, 2.371e-8, 0.06, 1.0 / 3.0, 1234567.0, -5.5e-9] {
            assert_eq!(number(x).parse::<f64>().unwrap(), x, "{}", number(x));
        }
        assert_eq!(number(4e-6), "4e-6");
        assert_eq!(number(0.12), "0.12");
    }
}
