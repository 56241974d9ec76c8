//! Reading a differential-drive mobile manipulator from a URDF file (`docs/model.md`,
//! "URDF robots"): parsing with `urdf-rs`, validation, fixed joints merged, the planar root
//! and the two wheels.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::SymmetricEigen;
use thiserror::Error;

use super::reduced::{JointLimits, UrdfRobot, WheelGeometry};
use super::spatial::{Inertia, Mat3, Transform, Vec3};
use super::tree::{Body, JointKind, Multibody, ROOT_BODY};

/// Tolerance on unit axes being horizontal and collinear (sine of the angle), and on the
/// wheel centres lying on the common axis (relative to their distance).
pub const WHEEL_AXIS_TOLERANCE: f64 = 1e-6;

/// The largest magnitude accepted for any number of the file (SI units).
pub const MAX_MAGNITUDE: f64 = 1e9;

/// An error in a URDF file or in the options that say how to read it. Every variant
/// names the file and the joint or link concerned.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum UrdfError {
    /// The file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Read {
        /// The file.
        file: String,
        /// The operating system's message.
        reason: String,
    },
    /// The file is not well-formed XML (a truncated file, a binary file, a typo in a tag).
    #[error("{file}: not a complete XML document, so not a URDF: {reason}")]
    NotXml {
        /// The file.
        file: String,
        /// What is wrong, with its line when the parser gives one.
        reason: String,
    },
    /// The file is xacro (macros, includes, properties, `${…}` or `$(…)` substitutions),
    /// which must be expanded into plain URDF first.
    #[error("{file}: line {line}: {what} is xacro, not URDF: {hint}", hint = super::prescan::XACRO_HINT)]
    Xacro {
        /// The file.
        file: String,
        /// The line (from 1) of the element or attribute.
        line: u32,
        /// The element or attribute, as written.
        what: String,
    },
    /// The file is not a URDF document `urdf-rs` can parse.
    #[error("{file}: not a valid URDF document: {reason}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message.
        reason: String,
    },
    /// Two links or two joints share a name.
    #[error("{file}: {what} `{name}` is defined twice")]
    Duplicate {
        /// The file.
        file: String,
        /// `link` or `joint`.
        what: &'static str,
        /// The name.
        name: String,
    },
    /// A joint names a link that does not exist.
    #[error("{file}: joint `{joint}` refers to link `{link}`, which is not defined")]
    UnknownLink {
        /// The file.
        file: String,
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// A joint type that a differential-drive mobile manipulator cannot have in its tree.
    #[error(
        "{file}: joint `{joint}` is {kind}: only fixed, revolute, continuous and prismatic joints are allowed \
         (the base's planar motion is the root's, not a joint's)"
    )]
    UnsupportedJoint {
        /// The file.
        file: String,
        /// The joint.
        joint: String,
        /// Its type.
        kind: &'static str,
    },
    /// A mimic joint (a closed kinematic coupling).
    #[error("{file}: joint `{joint}` mimics `{mimicked}`: mimic joints are not supported")]
    Mimic {
        /// The file.
        file: String,
        /// The joint.
        joint: String,
        /// The joint it mimics.
        mimicked: String,
    },
    /// The links do not form one tree (a loop, a link with two parents, several roots).
    #[error("{file}: the links do not form a tree: {reason}")]
    NotATree {
        /// The file.
        file: String,
        /// What is wrong, naming the links or joints.
        reason: String,
    },
    /// A number that is not finite or out of its range.
    #[error("{file}: {element}: {field} = {value} is not allowed: expected {allowed}")]
    BadNumber {
        /// The file.
        file: String,
        /// `link `…`` or `joint `…``.
        element: String,
        /// The attribute.
        field: &'static str,
        /// The value found.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The rotational inertia of a link with mass is not that of a rigid body.
    #[error(
        "{file}: link `{link}` has mass {mass} kg but its rotational inertia about the centre of mass \
         (principal moments {moments:?} kg·m²) {reason}"
    )]
    BadInertia {
        /// The file.
        file: String,
        /// The link.
        link: String,
        /// Its mass.
        mass: f64,
        /// Principal moments of inertia, ascending.
        moments: [f64; 3],
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A movable joint (not a wheel) moves links that have no mass and no inertia about
    /// its axis: the reduced inertia matrix `D` would be singular at every configuration.
    #[error(
        "{file}: joint `{joint}` moves {links} with total mass {mass} kg and no inertia about its axis: \
         the reduced inertia matrix D would be singular; give one of these links an <inertial> with mass, \
         or make the joint fixed",
        links = links_list(.links)
    )]
    MasslessSubtree {
        /// The file.
        file: String,
        /// The joint.
        joint: String,
        /// The links it moves (its child and everything below it, through fixed and
        /// movable joints).
        links: Vec<String>,
        /// Their total mass (kg): 0.
        mass: f64,
    },
    /// The two wheels could not be found or do not make a differential-drive base.
    #[error("{file}: wheels: {reason}")]
    Wheels {
        /// The file.
        file: String,
        /// Which joints and why.
        reason: String,
    },
    /// A reading option out of range.
    #[error("{file}: {option} = {value} is not allowed: expected {allowed}")]
    BadOption {
        /// The file.
        file: String,
        /// The option.
        option: &'static str,
        /// The value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
}

/// `link `a``, or `links `a`, `b``, for [`UrdfError::MasslessSubtree`].
fn links_list(links: &[String]) -> String {
    match links {
        [one] => format!("link `{one}`"),
        many => format!("links `{}`", many.join("`, `")),
    }
}

/// How to read a URDF robot: the wheel joints and radius, if not found from the file.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfOptions {
    /// The right and left wheel joints; `None` finds them (the only two continuous joints
    /// whose parent is the root's rigid group).
    pub wheels: Option<[String; 2]>,
    /// The wheel radius (m); `None` takes the wheel centres' height above the root frame.
    pub wheel_radius: Option<f64>,
    /// Gravitational acceleration along the world's `−z` (m/s²).
    pub gravity: f64,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        Self {
            wheels: None,
            wheel_radius: None,
            gravity: 9.81,
        }
    }
}

/// Reads and validates the URDF file at `path`.
pub fn load(path: &Path, options: &UrdfOptions) -> Result<UrdfRobot, UrdfError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| UrdfError::Read {
        file: file.clone(),
        reason: e.to_string(),
    })?;
    parse(&text, &file, options)
}

pub(crate) fn joint_type_name(t: &urdf_rs::JointType) -> &'static str {
    match t {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Continuous => "continuous",
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Fixed => "fixed",
        urdf_rs::JointType::Floating => "floating",
        urdf_rs::JointType::Planar => "planar",
        urdf_rs::JointType::Spherical => "spherical",
    }
}

pub(crate) struct Checker<'a> {
    pub(crate) file: &'a str,
}

impl Checker<'_> {
    /// Each value finite and of magnitude at most [`MAX_MAGNITUDE`] (beyond, products
    /// of lengths, masses and inertias can overflow).
    pub(crate) fn finite(&self, element: &str, field: &'static str, values: &[f64]) -> Result<(), UrdfError> {
        for &value in values {
            if value.is_nan() || value.abs() > MAX_MAGNITUDE {
                return Err(UrdfError::BadNumber {
                    file: self.file.to_string(),
                    element: element.to_string(),
                    field,
                    value,
                    allowed: "a finite number of magnitude at most 1e9",
                });
            }
        }
        Ok(())
    }

    fn pose(&self, element: &str, pose: &urdf_rs::Pose) -> Result<(Mat3, Vec3), UrdfError> {
        self.finite(element, "origin xyz", &pose.xyz.0)?;
        self.finite(element, "origin rpy", &pose.rpy.0)?;
        let [x, y, z] = pose.xyz.0;
        let [r, p, yaw] = pose.rpy.0;
        Ok((rpy_matrix(r, p, yaw), Vec3::new(x, y, z)))
    }

    /// The link's inertia in its own frame, after checking it is a rigid body's.
    pub(crate) fn inertia(&self, link: &urdf_rs::Link) -> Result<Inertia, UrdfError> {
        let element = format!("link `{}`", link.name);
        let inertial = &link.inertial;
        let m = inertial.mass.value;
        let i = &inertial.inertia;
        self.finite(&element, "mass", &[m])?;
        self.finite(&element, "inertia", &[i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz])?;
        if m < 0.0 {
            return Err(UrdfError::BadNumber {
                file: self.file.to_string(),
                element,
                field: "mass",
                value: m,
                allowed: "a mass ≥ 0 kg",
            });
        }
        let (rot, com) = self.pose(&format!("{element} inertial"), &inertial.origin)?;
        let i_frame = Mat3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
        let moments = {
            let mut ev = SymmetricEigen::new(i_frame).eigenvalues;
            ev.as_mut_slice().sort_by(f64::total_cmp);
            [ev[0], ev[1], ev[2]]
        };
        let scale = moments[2].abs().max(moments[0].abs());
        let bad = |reason| UrdfError::BadInertia {
            file: self.file.to_string(),
            link: link.name.clone(),
            mass: m,
            moments,
            reason,
        };
        if m > 0.0 && scale == 0.0 {
            return Err(bad(
                "is zero (a point mass): give the body's inertia, or remove <inertial> if it has no mass",
            ));
        }
        if moments[0] < -1e-12 * scale {
            return Err(bad("is not positive semi-definite"));
        }
        if moments[0] + moments[1] < moments[2] * (1.0 - 1e-9) {
            return Err(bad(
                "violates the triangle inequality I1 + I2 ≥ I3 that every rigid body satisfies",
            ));
        }
        let i_com = rot * i_frame * rot.transpose();
        Ok(Inertia::from_com(m, &com, &i_com))
    }
}

/// `R = Rz(yaw) Ry(pitch) Rx(roll)`, the URDF convention (fixed axes x, y, z).
pub fn rpy_matrix(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    let rx = Mat3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let ry = Mat3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rz = Mat3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

/// The tree being built: the bodies, and for each movable joint its URDF type and limits.
struct Builder<'a> {
    check: Checker<'a>,
    robot: &'a urdf_rs::Robot,
    children: Vec<Vec<usize>>,
    link_of: HashMap<&'a str, usize>,
    multibody: Multibody,
    continuous: Vec<bool>,
    limits: Vec<JointLimits>,
    /// Every link: name, body, its frame's rotation and origin in the body's frame.
    frames: Vec<(String, usize, Mat3, Vec3)>,
}

impl Builder<'_> {
    /// Adds link `link` (pose `(rot, pos)` in body `body`'s frame) to that body, and its
    /// child joints to the work stack, first child on top.
    fn add_link(
        &mut self,
        link: usize,
        body: usize,
        rot: Mat3,
        pos: Vec3,
        stack: &mut Vec<(usize, usize, Mat3, Vec3)>,
    ) -> Result<(), UrdfError> {
        let inertia = self.check.inertia(&self.robot.links[link])?;
        self.frames.push((self.robot.links[link].name.clone(), body, rot, pos));
        // The link's inertia in the body's frame: X from the body frame to the link frame.
        let x_link = Transform::from_pose(&rot, &pos);
        let merged = self.multibody.bodies[body].inertia.add(&inertia.to_parent(&x_link));
        self.multibody.bodies[body].inertia = merged;
        stack.extend(self.children[link].iter().rev().map(|&j| (j, body, rot, pos)));
        Ok(())
    }

    /// Builds the bodies depth-first from `root`, children in the file's order (an explicit
    /// stack: no recursion, so no depth limit).
    fn build(&mut self, root: usize) -> Result<(), UrdfError> {
        let mut stack = Vec::new();
        self.add_link(root, ROOT_BODY, Mat3::identity(), Vec3::zeros(), &mut stack)?;
        // Each entry: a joint, the body of its parent link and that link's pose in the body.
        while let Some((j, body, rot, pos)) = stack.pop() {
            let joint = &self.robot.joints[j];
            let element = format!("joint `{}`", joint.name);
            let (jrot, jpos) = self.check.pose(&element, &joint.origin)?;
            let child = self.link_of[joint.child.link.as_str()];
            let (crot, cpos) = (rot * jrot, pos + rot * jpos);
            let kind = match joint.joint_type {
                urdf_rs::JointType::Fixed => {
                    self.add_link(child, body, crot, cpos, &mut stack)?;
                    continue;
                }
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                ref other => {
                    return Err(UrdfError::UnsupportedJoint {
                        file: self.check.file.to_string(),
                        joint: joint.name.clone(),
                        kind: joint_type_name(other),
                    })
                }
            };
            self.check.finite(&element, "axis", &joint.axis.xyz.0)?;
            let axis = Vec3::from(joint.axis.xyz.0);
            let norm = axis.norm();
            if norm.is_nan() || norm < 1e-9 {
                return Err(UrdfError::BadNumber {
                    file: self.check.file.to_string(),
                    element,
                    field: "axis length",
                    value: norm,
                    allowed: "a non-zero axis",
                });
            }
            let lim = &joint.limit;
            self.check
                .finite(&element, "limit effort and velocity", &[lim.effort, lim.velocity])?;
            // Position limits may be ±inf (URDF 1.2: none), but not NaN.
            if lim.lower.is_nan() || lim.upper.is_nan() {
                self.check.finite(&element, "limit lower and upper", &[f64::NAN])?;
            }
            let continuous = joint.joint_type == urdf_rs::JointType::Continuous;
            let dynamics = joint.dynamics.clone().unwrap_or_default();
            self.check.finite(
                &element,
                "dynamics damping and friction",
                &[dynamics.damping, dynamics.friction],
            )?;
            self.limits.push(JointLimits {
                lower: if continuous { f64::NEG_INFINITY } else { lim.lower },
                upper: if continuous { f64::INFINITY } else { lim.upper },
                effort: lim.effort,
                velocity: lim.velocity,
                damping: dynamics.damping,
                friction: dynamics.friction,
            });
            self.continuous.push(continuous);
            self.multibody.bodies.push(Body {
                joint: joint.name.clone(),
                link: joint.child.link.clone(),
                parent: Some(body),
                x_tree: Transform::from_pose(&crot, &cpos),
                kind,
                axis: axis / norm,
                inertia: Inertia::zero(),
            });
            let new_body = self.multibody.bodies.len() - 1;
            self.add_link(child, new_body, Mat3::identity(), Vec3::zeros(), &mut stack)?;
        }
        Ok(())
    }
}

/// Parses and validates URDF text; `file` names it in errors.
pub fn parse(text: &str, file: &str, options: &UrdfOptions) -> Result<UrdfRobot, UrdfError> {
    if !(options.gravity.is_finite() && options.gravity >= 0.0) {
        return Err(UrdfError::BadOption {
            file: file.to_string(),
            option: "gravity",
            value: options.gravity,
            allowed: "a finite number ≥ 0 (m/s²)",
        });
    }
    let (robot, _) = read(text, file)?;
    let robot = build(&robot, file, options)?;
    if let Some(e) = massless_subtrees(&robot).into_iter().next() {
        return Err(e);
    }
    Ok(robot)
}

/// Reads URDF text after [`super::prescan::scan`] (well-formed XML, no xacro): the
/// document as `urdf-rs` reads it and where its elements are.
pub(crate) fn read(text: &str, file: &str) -> Result<(urdf_rs::Robot, super::prescan::XmlIndex), UrdfError> {
    let index = super::prescan::scan(text, file)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| {
        let message = e.to_string();
        let first = message.lines().next().unwrap_or("");
        UrdfError::Parse {
            file: file.to_string(),
            // serde's `custom:` prefix says nothing to the reader.
            reason: first.strip_prefix("custom: ").unwrap_or(first).to_string(),
        }
    })?;
    Ok((robot, index))
}

/// Validates the document `robot` and builds its tree and wheels; every check of
/// [`parse`] but [`massless_subtrees`].
pub(crate) fn build(robot: &urdf_rs::Robot, file: &str, options: &UrdfOptions) -> Result<UrdfRobot, UrdfError> {
    let err_tree = |reason: String| UrdfError::NotATree {
        file: file.to_string(),
        reason,
    };
    let mut link_of = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_of.insert(l.name.as_str(), i).is_some() {
            return Err(UrdfError::Duplicate {
                file: file.to_string(),
                what: "link",
                name: l.name.clone(),
            });
        }
    }
    if robot.links.is_empty() {
        return Err(err_tree("it has no link".to_string()));
    }
    let mut joint_names = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children = vec![Vec::new(); robot.links.len()];
    for (j, joint) in robot.joints.iter().enumerate() {
        if joint_names.insert(joint.name.as_str(), j).is_some() {
            return Err(UrdfError::Duplicate {
                file: file.to_string(),
                what: "joint",
                name: joint.name.clone(),
            });
        }
        match joint.joint_type {
            urdf_rs::JointType::Floating | urdf_rs::JointType::Planar | urdf_rs::JointType::Spherical => {
                return Err(UrdfError::UnsupportedJoint {
                    file: file.to_string(),
                    joint: joint.name.clone(),
                    kind: joint_type_name(&joint.joint_type),
                })
            }
            _ => {}
        }
        if let Some(m) = &joint.mimic {
            return Err(UrdfError::Mimic {
                file: file.to_string(),
                joint: joint.name.clone(),
                mimicked: m.joint.clone(),
            });
        }
        let find = |name: &str| {
            link_of.get(name).copied().ok_or_else(|| UrdfError::UnknownLink {
                file: file.to_string(),
                joint: joint.name.clone(),
                link: name.to_string(),
            })
        };
        let parent = find(&joint.parent.link)?;
        let child = find(&joint.child.link)?;
        if parent == child {
            return Err(err_tree(format!(
                "joint `{}` connects link `{}` to itself",
                joint.name, joint.child.link
            )));
        }
        if let Some(other) = parent_joint[child] {
            return Err(err_tree(format!(
                "link `{}` is the child of two joints, `{}` and `{}` (a loop)",
                joint.child.link, robot.joints[other].name, joint.name
            )));
        }
        parent_joint[child] = Some(j);
        children[parent].push(j);
    }
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&l| parent_joint[l].is_none()).collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => return Err(err_tree("every link has a parent (a loop)".to_string())),
        many => {
            let names: Vec<&str> = many.iter().map(|&l| robot.links[l].name.as_str()).collect();
            return Err(err_tree(format!("several links have no parent: {}", names.join(", "))));
        }
    };
    // Reachability from the root: a link not reached sits on a loop.
    let mut reached = vec![false; robot.links.len()];
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        reached[l] = true;
        stack.extend(
            children[l]
                .iter()
                .map(|&j| link_of[robot.joints[j].child.link.as_str()]),
        );
    }
    if let Some(l) = reached.iter().position(|r| !r) {
        return Err(err_tree(format!(
            "link `{}` is on a loop not connected to the root `{}`",
            robot.links[l].name, robot.links[root].name
        )));
    }

    let root_name = robot.links[root].name.clone();
    let mut b = Builder {
        check: Checker { file },
        robot,
        children,
        link_of,
        multibody: Multibody::planar_root(&root_name, Inertia::zero(), options.gravity),
        continuous: vec![false; ROOT_BODY + 1],
        limits: Vec::new(),
        frames: Vec::new(),
    };
    b.build(root)?;
    let Builder {
        multibody,
        continuous,
        limits,
        frames,
        ..
    } = b;
    let wheels = find_wheels(file, &multibody, &continuous, options)?;
    let mut robot = UrdfRobot::new(file, multibody, wheels, limits).map_err(|reason| UrdfError::Wheels {
        file: file.to_string(),
        reason,
    })?;
    robot.set_link_frames(frames);
    Ok(robot)
}

/// Every movable joint other than the wheels whose subtree (its child link and every link
/// below it) has zero total mass and no rotational inertia about the joint's axis: its
/// column of `D = SᵀMS` is zero, so `D` is singular at every configuration. (A wheel's
/// rate moves the whole robot, so a massless wheel is allowed.) Ordered as the tree.
pub(crate) fn massless_subtrees(robot: &UrdfRobot) -> Vec<UrdfError> {
    let bodies = &robot.multibody.bodies;
    // Composite inertia of each body's subtree in its frame at q = 0, children first.
    let mut composite: Vec<Inertia> = bodies.iter().map(|b| b.inertia).collect();
    for i in (ROOT_BODY + 1..bodies.len()).rev() {
        if let Some(p) = bodies[i].parent {
            composite[p] = composite[p].add(&composite[i].to_parent(&bodies[i].x_tree));
        }
    }
    let in_subtree = |mut j: usize, i: usize| loop {
        if j == i {
            return true;
        }
        match bodies[j].parent {
            Some(p) if p >= i => j = p,
            _ => return false,
        }
    };
    let mut found = Vec::new();
    for i in ROOT_BODY + 1..bodies.len() {
        if robot.wheels.bodies.contains(&i) {
            continue;
        }
        let c = &composite[i];
        let s = bodies[i].motion_subspace();
        let about_axis = s.dot(&c.mul_motion(&s));
        let trace = c.ibar.trace().abs();
        if c.m == 0.0 && about_axis <= 1e-12 * trace {
            let links: Vec<String> = robot
                .links()
                .filter(|l| {
                    robot
                        .link_frame(l)
                        .is_some_and(|(block, ..)| in_subtree(block + ROOT_BODY, i))
                })
                .map(String::from)
                .collect();
            found.push(UrdfError::MasslessSubtree {
                file: robot.source.clone(),
                joint: bodies[i].joint.clone(),
                links,
                mass: c.m,
            });
        }
    }
    found
}

fn find_wheels(
    file: &str,
    mb: &Multibody,
    continuous: &[bool],
    options: &UrdfOptions,
) -> Result<WheelGeometry, UrdfError> {
    let err = |reason: String| UrdfError::Wheels {
        file: file.to_string(),
        reason,
    };
    let on_root = |i: usize| mb.bodies[i].parent == Some(ROOT_BODY) && continuous[i];
    let (first, second, given) =
        match &options.wheels {
            Some([right, left]) => {
                let find = |name: &String| -> Result<usize, UrdfError> {
                    let i = (ROOT_BODY + 1..mb.dof())
                        .find(|&i| &mb.bodies[i].joint == name)
                        .ok_or_else(|| err(format!("no movable joint is called `{name}`")))?;
                    if !on_root(i) {
                        return Err(err(format!(
                            "joint `{name}` is not a continuous joint whose parent is the root's rigid group `{}`",
                            mb.bodies[ROOT_BODY].link
                        )));
                    }
                    Ok(i)
                };
                let (r, l) = (find(right)?, find(left)?);
                if r == l {
                    return Err(err(format!("the right and left wheels are the same joint `{right}`")));
                }
                (r, l, true)
            }
            None => {
                let found: Vec<usize> = (ROOT_BODY + 1..mb.dof()).filter(|&i| on_root(i)).collect();
                match found.as_slice() {
                    [a, b] => (*a, *b, false),
                    other => {
                        let names: Vec<&str> = other.iter().map(|&i| mb.bodies[i].joint.as_str()).collect();
                        return Err(err(format!(
                        "expected exactly two continuous joints whose parent is the root's rigid group `{}`, found {} \
                         ({}): name them with --wheels RIGHT,LEFT",
                        mb.bodies[ROOT_BODY].link,
                        other.len(),
                        if names.is_empty() { "none".to_string() } else { names.join(", ") }
                    )));
                    }
                }
            }
        };
    // Wheel centre and axis in the root frame.
    let centre = |i: usize| mb.bodies[i].x_tree.r;
    let axis = |i: usize| mb.bodies[i].x_tree.e.tr_mul(&mb.bodies[i].axis);
    let name = |i: usize| mb.bodies[i].joint.as_str();
    for i in [first, second] {
        if axis(i).z.abs() > WHEEL_AXIS_TOLERANCE {
            return Err(err(format!(
                "the axis of `{}` is not horizontal in the root frame (z component {:e})",
                name(i),
                axis(i).z
            )));
        }
    }
    let d = centre(first) - centre(second);
    let a = axis(first);
    let dn = d.norm();
    if a.cross(&axis(second)).norm() > WHEEL_AXIS_TOLERANCE
        || dn.is_nan()
        || dn <= 1e-9
        || d.cross(&a).norm() > WHEEL_AXIS_TOLERANCE * dn
    {
        return Err(err(format!(
            "the axes of `{}` and `{}` are not collinear (a differential drive needs one common wheel axis)",
            name(first),
            name(second)
        )));
    }
    let (right, left) = if centre(first).y < centre(second).y {
        (first, second)
    } else if given {
        return Err(err(format!(
            "`{}` was given as the right wheel but is at y = {} in the root frame, left of `{}` at y = {} \
             (right = negative y)",
            name(first),
            centre(first).y,
            name(second),
            centre(second).y
        )));
    } else {
        (second, first)
    };
    let radius = match options.wheel_radius {
        Some(r) => r,
        None => centre(right).z,
    };
    if !(radius.is_finite() && radius > 0.0) {
        return Err(match options.wheel_radius {
            Some(r) => UrdfError::BadOption {
                file: file.to_string(),
                option: "wheel radius",
                value: r,
                allowed: "a finite radius > 0 (m)",
            },
            None => err(format!(
                "the centre of `{}` is at height {radius} above the root frame, so it is no wheel radius: \
                 give the radius with --wheel-radius R (command line) or model.wheel_radius (scenario)",
                name(right)
            )),
        });
    }
    Ok(WheelGeometry::new(
        [right, left],
        [centre(right), centre(left)],
        [axis(right), axis(left)],
        radius,
    ))
}
