//! Frame kinematics: the pose, the reduced Jacobian and the velocity-product acceleration of
//! a frame attached to the robot, for a URDF robot's links ([`UrdfRobot`]) and for the
//! paper's two closed-form models ([`MobileManipulator`]), behind one trait ([`Frames`]).
//!
//! For a frame with world position `p(q)` and world rotation `R(q)` (its axes as columns),
//! and the nonholonomic reduction `q̇ = S(q) η̇`:
//!
//! - `J = J_frame(q) S(q)` (6 × n), rows `[ṗ; ω]` in world-aligned axes at the frame's
//!   origin, so that `[ṗ; ω] = J η̇`;
//! - the bias `J̇ η̇`, the frame's classical acceleration `[p̈; ω̇]` when `η̈ = 0`, so that
//!   `[p̈; ω̇] = J η̈ + J̇ η̇` in general.
//!
//! Both come from one pass over the kinematic tree in full coordinates (the planar root
//! `x, y, θ` and the joints): the world transform, the spatial velocity `v_i` and the
//! spatial acceleration `a_i` of every body, with `q̇ = S η̇` and `q̈ = Ṡ η̇`
//! (Featherstone 2008, Table 5.1's forward pass without gravity, as in
//! [`super::multibody::rnea`]). The closed-form models are
//! written as such a tree (a chain of five bodies and the two wheels), so that one
//! implementation serves both robot kinds. `docs/task-space.md` states the conventions and
//! the equations.
//!
//! Every evaluation works in a [`FrameWorkspace`] made once per robot and allocates nothing.

use nalgebra::{DMatrix, Vector6};

use super::spatial::{Inertia, Mat3, Motion, Transform, Vec3};
use super::tree::{Body, JointKind, Multibody, ROOT_BODY};
use super::{MobileManipulator, ModelKind};
use crate::model::params::Geometry;
use crate::{ModelError, UrdfRobot};

/// How many frame names an unknown-frame error lists.
const LISTED_FRAMES: usize = 6;

/// The kinematics of one frame at one state `(q, η̇)`.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameKinematics {
    /// The frame's origin in world coordinates (m).
    pub position: Vec3,
    /// The frame's rotation: its axes' world coordinates as columns (`p_world = position +
    /// rotation · p_frame`).
    pub rotation: Mat3,
    /// The reduced Jacobian `J = J_frame S` (6 × n): `[ṗ; ω] = J η̇`, world-aligned axes,
    /// `ṗ` the velocity of the frame's origin (rows 0–2), `ω` its angular velocity (rows 3–5).
    pub jacobian: DMatrix<f64>,
    /// `J̇ η̇ = [p̈; ω̇]` at `η̈ = 0`: the classical acceleration of the frame's origin and
    /// the angular acceleration, world-aligned axes.
    pub bias: Vector6<f64>,
}

/// Where a frame sits on the tree: the body it is fixed to, and its pose in that body's
/// frame (`p_body = origin + rotation · p_frame`).
#[derive(Clone, Debug, PartialEq)]
struct Site {
    name: String,
    body: usize,
    rotation: Mat3,
    origin: Vec3,
}

/// A closed-form model written as a kinematic tree (see [`closed_form_chain`]).
#[derive(Clone, Debug, PartialEq)]
struct Chain {
    kind: ModelKind,
    geometry: Geometry,
    multibody: Multibody,
    sites: Vec<Site>,
    eta_body: Vec<usize>,
    base_columns: [[f64; 3]; 2],
}

/// Buffers for [`Frames::frame`]: make one with [`Frames::frame_workspace`] and reuse it.
#[derive(Clone, Debug)]
pub struct FrameWorkspace {
    qf: Vec<f64>,
    qdf: Vec<f64>,
    qddf: Vec<f64>,
    world: Vec<Transform>,
    vel: Vec<Motion>,
    acc: Vec<Motion>,
    jfull: DMatrix<f64>,
    /// The closed-form model's tree (`None` for a URDF robot).
    chain: Option<Box<Chain>>,
    /// The last [`Frames::frame`].
    pub result: FrameKinematics,
}

impl FrameWorkspace {
    fn new(n: usize, n_full: usize, chain: Option<Box<Chain>>) -> Self {
        Self {
            qf: vec![0.0; n_full],
            qdf: vec![0.0; n_full],
            qddf: vec![0.0; n_full],
            world: vec![Transform::identity(); n_full],
            vel: vec![Motion::ZERO; n_full],
            acc: vec![Motion::ZERO; n_full],
            jfull: DMatrix::zeros(6, n_full),
            chain,
            result: FrameKinematics {
                position: Vec3::zeros(),
                rotation: Mat3::identity(),
                jacobian: DMatrix::zeros(6, n),
                bias: Vector6::zeros(),
            },
        }
    }
}

/// A robot whose frames' kinematics can be evaluated: the poses, reduced Jacobians and
/// biases of named frames at `q = [x, y, θ, η…]` and `η̇`.
pub trait Frames {
    /// The names of the frames [`Self::frame`] knows, in the model's order.
    fn frame_names(&self) -> Vec<String>;

    /// Fresh buffers for [`Self::frame`].
    fn frame_workspace(&self) -> FrameWorkspace;

    /// The kinematics of frame `name` at configuration `q` and rates `v = η̇` (length `n`),
    /// into `ws.result`: `q = [x, y, θ, η…]` (length `n + 3`) for a URDF robot,
    /// `q = [x, y, θ, θ1, θ2]` for the closed-form models (whose `η = [θr, θl, θ1, θ2]`; no
    /// frame of theirs depends on the wheel angles).
    ///
    /// # Errors
    /// [`ModelError::UnknownFrame`] for a name that is no frame of the robot,
    /// [`ModelError::ConfigurationLength`] and [`ModelError::RatesLength`] for vectors of
    /// the wrong length.
    fn frame<'w>(
        &self,
        ws: &'w mut FrameWorkspace,
        q: &[f64],
        v: &[f64],
        name: &str,
    ) -> Result<&'w FrameKinematics, ModelError>;

    /// An upper bound `R` (m) on the distance from the planar root's origin (at height 0)
    /// to frame `name`'s origin over every configuration, so that the frame's height is
    /// always within `[−R, R]`: the sum, along the chain from the root to the frame, of
    /// each joint's offset from its parent's frame, of each prismatic joint's travel (the
    /// larger magnitude of its declared limits; infinite without limits) and of the frame's
    /// offset in its body. Revolute joints count as unlimited.
    ///
    /// # Errors
    /// [`ModelError::UnknownFrame`] for a name that is no frame of the robot.
    fn frame_reach(&self, name: &str) -> Result<f64, ModelError>;
}

/// The bound of [`Frames::frame_reach`] for the point `origin` of body `body` of `mb`;
/// `travel(b)` is the travel of body `b`'s prismatic joint.
fn chain_reach(mb: &Multibody, body: usize, origin: &Vec3, travel: impl Fn(usize) -> f64) -> f64 {
    let mut reach = origin.norm();
    let mut b = body;
    while b > ROOT_BODY {
        let link = &mb.bodies[b];
        reach += link.x_tree.r.norm();
        if link.kind == JointKind::Prismatic {
            reach += travel(b);
        }
        b = link.parent.unwrap_or(ROOT_BODY);
    }
    reach
}

/// The error for an unknown frame: the name and the first few known ones.
fn unknown_frame<'a>(name: &str, known: impl Iterator<Item = &'a str>) -> ModelError {
    let all: Vec<&str> = known.collect();
    let mut listed = all.iter().take(LISTED_FRAMES).copied().collect::<Vec<_>>().join(", ");
    if all.len() > LISTED_FRAMES {
        listed.push_str(&format!(", … ({} in all)", all.len()));
    }
    ModelError::UnknownFrame {
        name: name.to_string(),
        known: listed,
    }
}

fn check_lengths(nq: usize, n: usize, q: &[f64], v: &[f64]) -> Result<(), ModelError> {
    if q.len() != nq {
        return Err(ModelError::ConfigurationLength {
            expected: nq,
            got: q.len(),
        });
    }
    if v.len() != n {
        return Err(ModelError::RatesLength {
            expected: n,
            got: v.len(),
        });
    }
    Ok(())
}

/// The tree, `η`'s bodies (the two wheels first) and the root-frame base velocity per unit
/// wheel rate: what [`evaluate`] needs of a robot.
struct Tree<'a> {
    multibody: &'a Multibody,
    eta_body: &'a [usize],
    base_columns: &'a [[f64; 3]; 2],
}

/// The kinematics of the frame at `origin`, `rotation` on `body` into `ws.result`.
fn evaluate<'w>(
    tree: &Tree,
    ws: &'w mut FrameWorkspace,
    q: &[f64],
    v: &[f64],
    body: usize,
    rotation: &Mat3,
    origin: &Vec3,
) -> &'w FrameKinematics {
    let mb = tree.multibody;
    // Full coordinates, q̇ = S η̇ and q̈ = Ṡ η̇ (only the base rows of S depend on θ).
    ws.qf[..3].copy_from_slice(&q[..3]);
    ws.qdf.fill(0.0);
    ws.qddf.fill(0.0);
    for (k, &i) in tree.eta_body.iter().enumerate() {
        ws.qf[i] = q[3 + k];
        ws.qdf[i] = v[k];
    }
    let (sn, cs) = q[2].sin_cos();
    // s[b][k]: base row b of S for wheel k; ds: ∂S/∂θ.
    let mut s = [[0.0; 2]; 3];
    let mut ds = [[0.0; 2]; 2];
    for (k, &[vx, vy, w]) in tree.base_columns.iter().enumerate() {
        s[0][k] = cs * vx - sn * vy;
        s[1][k] = sn * vx + cs * vy;
        s[2][k] = w;
        ds[0][k] = -sn * vx - cs * vy;
        ds[1][k] = cs * vx - sn * vy;
    }
    for (qd, row) in ws.qdf.iter_mut().zip(&s) {
        *qd = row[0] * v[0] + row[1] * v[1];
    }
    let theta_dot = ws.qdf[2];
    for (qdd, row) in ws.qddf.iter_mut().zip(&ds) {
        *qdd = theta_dot * (row[0] * v[0] + row[1] * v[1]);
    }
    // Forward pass: world transforms, body velocities and accelerations (body coordinates).
    for (i, b) in mb.bodies.iter().enumerate() {
        let x = b.transform(ws.qf[i]);
        let axis = b.motion_subspace();
        let (world, vp, ap) = match b.parent {
            Some(p) => (x.compose(&ws.world[p]), ws.vel[p], ws.acc[p]),
            None => (x, Motion::ZERO, Motion::ZERO),
        };
        let joint_v = axis.scale(ws.qdf[i]);
        let vel = x.apply_motion(&vp) + joint_v;
        ws.acc[i] = x.apply_motion(&ap) + axis.scale(ws.qddf[i]) + vel.cross_motion(&joint_v);
        ws.vel[i] = vel;
        ws.world[i] = world;
    }
    let xb = ws.world[body];
    let r = &mut ws.result;
    r.position = xb.r + xb.e.tr_mul(origin);
    r.rotation = xb.e.tr_mul(rotation);
    // Full Jacobian: each ancestor joint's axis in world coordinates, moved to the origin.
    ws.jfull.fill(0.0);
    let mut j = Some(body);
    while let Some(i) = j {
        let axis = ws.world[i].inv_apply_motion(&mb.bodies[i].motion_subspace());
        let lin = axis.lin + axis.ang.cross(&r.position);
        for c in 0..3 {
            ws.jfull[(c, i)] = lin[c];
            ws.jfull[(3 + c, i)] = axis.ang[c];
        }
        j = mb.bodies[i].parent;
    }
    // J = J_full S.
    for (k, &i) in tree.eta_body.iter().enumerate() {
        for row in 0..6 {
            let mut x = ws.jfull[(row, i)];
            if k < 2 {
                x += ws.jfull[(row, 0)] * s[0][k] + ws.jfull[(row, 1)] * s[1][k] + ws.jfull[(row, 2)] * s[2][k];
            }
            r.jacobian[(row, k)] = x;
        }
    }
    // Classical acceleration of the origin: a_lin + α × c + ω × (v_lin + ω × c).
    let (vb, ab) = (ws.vel[body], ws.acc[body]);
    let vc = vb.lin + vb.ang.cross(origin);
    let acc = ab.lin + ab.ang.cross(origin) + vb.ang.cross(&vc);
    let lin = xb.e.tr_mul(&acc);
    let ang = xb.e.tr_mul(&ab.ang);
    r.bias = Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
    r
}

impl Frames for UrdfRobot {
    /// Every link of the URDF (links merged by fixed joints included).
    fn frame_names(&self) -> Vec<String> {
        self.links().map(String::from).collect()
    }

    fn frame_workspace(&self) -> FrameWorkspace {
        FrameWorkspace::new(self.n(), self.multibody.dof(), None)
    }

    fn frame<'w>(
        &self,
        ws: &'w mut FrameWorkspace,
        q: &[f64],
        v: &[f64],
        name: &str,
    ) -> Result<&'w FrameKinematics, ModelError> {
        check_lengths(self.nq(), self.n(), q, v)?;
        if ws.qf.len() != self.multibody.dof() || ws.result.jacobian.ncols() != self.n() {
            // A workspace made for another robot: made anew (the only allocation).
            *ws = self.frame_workspace();
        }
        let (block, rotation, origin) = self.link_frame(name).ok_or_else(|| unknown_frame(name, self.links()))?;
        let tree = Tree {
            multibody: &self.multibody,
            eta_body: self.eta_bodies(),
            base_columns: &self.wheels.base_columns,
        };
        Ok(evaluate(&tree, ws, q, v, block + ROOT_BODY, rotation, origin))
    }

    fn frame_reach(&self, name: &str) -> Result<f64, ModelError> {
        let (block, _, origin) = self.link_frame(name).ok_or_else(|| unknown_frame(name, self.links()))?;
        Ok(chain_reach(&self.multibody, block + ROOT_BODY, origin, |b| {
            self.eta_bodies()
                .iter()
                .position(|&e| e == b)
                .map_or(f64::INFINITY, |k| {
                    let l = &self.limits()[k];
                    l.lower.abs().max(l.upper.abs())
                })
        }))
    }
}

/// The frame names of the closed-form models, in the order of [`Frames::frame_names`].
pub const CLOSED_FORM_FRAMES: [&str; 4] = ["base", "link1", "link2", "end_effector"];

/// A closed-form model as a kinematic tree with the frames of [`CLOSED_FORM_FRAMES`]:
/// the planar root `base` (the axle midpoint, at height 0, `x` ahead), the wheels at
/// `(0, ∓D, 0)` turning about `+y` (bodies without a frame: the models' `q` has no wheel
/// angles), `link1` turning about
/// the vertical at the base's origin by `θ1`, `link2` at joint 2 (height `l1` in `rigid`,
/// `2 l1` in `paper`) turning by `θ2` about link 1's `−y` (`rigid`: link 2 along its `x`,
/// `θ2` the elevation) or `+y` (`paper`: link 2 along its `−z`, `θ2` from the downward
/// vertical, eq. 4), and `end_effector` at link 2's tip, `l2` along the link, with link 2's
/// axes. These are the points of [`MobileManipulator::arm_points`].
fn closed_form_chain(robot: &MobileManipulator) -> Chain {
    let Geometry { r, d, l1, l2, .. } = robot.geometry;
    let mut mb = Multibody::planar_root("base", Inertia::zero(), 0.0);
    let body = |joint: &str, link: &str, parent: usize, offset: Vec3, axis: Vec3| Body {
        joint: joint.to_string(),
        link: link.to_string(),
        parent: Some(parent),
        x_tree: Transform::translation(&offset),
        kind: JointKind::Revolute,
        axis,
        inertia: Inertia::zero(),
    };
    let (height, axis2, tip) = match robot.kind {
        ModelKind::Rigid => (l1, -Vec3::y(), Vec3::new(l2, 0.0, 0.0)),
        ModelKind::Paper => (2.0 * l1, Vec3::y(), Vec3::new(0.0, 0.0, -l2)),
    };
    mb.bodies
        .push(body("θr", "wheel_right", ROOT_BODY, Vec3::new(0.0, -d, 0.0), Vec3::y()));
    mb.bodies
        .push(body("θl", "wheel_left", ROOT_BODY, Vec3::new(0.0, d, 0.0), Vec3::y()));
    mb.bodies.push(body("θ1", "link1", ROOT_BODY, Vec3::zeros(), Vec3::z()));
    mb.bodies
        .push(body("θ2", "link2", ROOT_BODY + 3, Vec3::new(0.0, 0.0, height), axis2));
    let site = |name: &str, body: usize, origin: Vec3| Site {
        name: name.to_string(),
        body,
        rotation: Mat3::identity(),
        origin,
    };
    let sites = vec![
        site(CLOSED_FORM_FRAMES[0], ROOT_BODY, Vec3::zeros()),
        site(CLOSED_FORM_FRAMES[1], ROOT_BODY + 3, Vec3::zeros()),
        site(CLOSED_FORM_FRAMES[2], ROOT_BODY + 4, Vec3::zeros()),
        site(CLOSED_FORM_FRAMES[3], ROOT_BODY + 4, tip),
    ];
    // Paper eq. (8): the base moves r(θ̇r + θ̇l)/2 ahead and turns r(θ̇r − θ̇l)/(2D).
    let w = r / (2.0 * d);
    Chain {
        kind: robot.kind,
        geometry: robot.geometry,
        multibody: mb,
        sites,
        eta_body: (ROOT_BODY + 1..ROOT_BODY + 5).collect(),
        base_columns: [[0.5 * r, 0.0, w], [0.5 * r, 0.0, -w]],
    }
}

impl Frames for MobileManipulator {
    /// [`CLOSED_FORM_FRAMES`].
    fn frame_names(&self) -> Vec<String> {
        CLOSED_FORM_FRAMES.map(String::from).to_vec()
    }

    fn frame_workspace(&self) -> FrameWorkspace {
        let chain = closed_form_chain(self);
        let nf = chain.multibody.dof();
        FrameWorkspace::new(4, nf, Some(Box::new(chain)))
    }

    /// The workspace holds the model's tree; it is rebuilt (the only allocation) if the
    /// model or its geometry differs from the one the workspace was made for.
    fn frame<'w>(
        &self,
        ws: &'w mut FrameWorkspace,
        q: &[f64],
        v: &[f64],
        name: &str,
    ) -> Result<&'w FrameKinematics, ModelError> {
        check_lengths(5, 4, q, v)?;
        let Some(k) = CLOSED_FORM_FRAMES.iter().position(|f| *f == name) else {
            return Err(unknown_frame(name, CLOSED_FORM_FRAMES.into_iter()));
        };
        let chain = match ws.chain.take() {
            Some(c) if c.kind == self.kind && c.geometry == self.geometry => c,
            _ => Box::new(closed_form_chain(self)),
        };
        if ws.qf.len() != chain.multibody.dof() {
            *ws = FrameWorkspace::new(4, chain.multibody.dof(), None);
        }
        let site = &chain.sites[k];
        let tree = Tree {
            multibody: &chain.multibody,
            eta_body: &chain.eta_body,
            base_columns: &chain.base_columns,
        };
        let (body, rotation, origin) = (site.body, site.rotation, site.origin);
        // The tree's q: the wheel angles (which no frame depends on) are zero.
        let qt = [q[0], q[1], q[2], 0.0, 0.0, q[3], q[4]];
        evaluate(&tree, ws, &qt, v, body, &rotation, &origin);
        // Keep the tree for the next call.
        ws.chain = Some(chain);
        Ok(&ws.result)
    }

    fn frame_reach(&self, name: &str) -> Result<f64, ModelError> {
        let Some(k) = CLOSED_FORM_FRAMES.iter().position(|f| *f == name) else {
            return Err(unknown_frame(name, CLOSED_FORM_FRAMES.into_iter()));
        };
        let chain = closed_form_chain(self);
        let site = &chain.sites[k];
        // No prismatic joint: the chain's offsets only.
        Ok(chain_reach(&chain.multibody, site.body, &site.origin, |_| {
            f64::INFINITY
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Parameters, UrdfOptions, Vector5};
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;
    use std::sync::LazyLock;

    fn load(file: &str) -> UrdfRobot {
        let path = format!("{}/../../robots/{file}", env!("CARGO_MANIFEST_DIR"));
        let options = UrdfOptions {
            wheels: Some(["wheel_right_joint".into(), "wheel_left_joint".into()]),
            ..UrdfOptions::default()
        };
        crate::urdf::load(std::path::Path::new(&path), &options).unwrap()
    }

    static TIAGO: LazyLock<UrdfRobot> = LazyLock::new(|| load("tiago/tiago.urdf"));
    static PAPER_RIGID: LazyLock<UrdfRobot> = LazyLock::new(|| load("paper-rigid.urdf"));

    fn model(kind: ModelKind) -> MobileManipulator {
        MobileManipulator::new(kind, Parameters::default().geometry())
    }

    /// `q(t)` along `q̇ = S(q) η̇` with constant `η̇ = v`, exactly: the root-frame base
    /// velocity `V` and the yaw rate `w` are constant, so the base turns at `w` and moves
    /// along the arc `∫ R_z(θ0 + w s) V ds`.
    fn flow(columns: &[[f64; 3]; 2], q: &[f64], v: &[f64], t: f64) -> Vec<f64> {
        let vx = columns[0][0] * v[0] + columns[1][0] * v[1];
        let vy = columns[0][1] * v[0] + columns[1][1] * v[1];
        let w = columns[0][2] * v[0] + columns[1][2] * v[1];
        let a = w * t;
        // sin(a)/w and (1 − cos a)/w, by their series for small a.
        let (si, co) = if a.abs() < 1e-4 {
            (t * (1.0 - a * a / 6.0), t * a * (0.5 - a * a / 24.0))
        } else {
            (a.sin() / w, (1.0 - a.cos()) / w)
        };
        let (dx, dy) = (si * vx - co * vy, co * vx + si * vy);
        let (s0, c0) = q[2].sin_cos();
        let mut out = q.to_vec();
        out[0] += c0 * dx - s0 * dy;
        out[1] += s0 * dx + c0 * dy;
        out[2] += a;
        // The closed-form models' q has no wheel angles: skip those rates.
        let skip = v.len() + 3 - q.len();
        for (o, x) in out[3..].iter_mut().zip(&v[skip..]) {
            *o += x * t;
        }
        out
    }

    /// Checks `J η̇` against the derivative of `p` and `R` along `q̇ = S η̇`, and `J̇ η̇`
    /// against the second difference of `p` and the difference of `ω` along the flow.
    fn check_derivatives(robot: &impl Frames, columns: &[[f64; 3]; 2], q: &[f64], v: &[f64], name: &str) {
        let h = 1e-3;
        let mut ws = robot.frame_workspace();
        let at = |ws: &mut FrameWorkspace, t: f64| robot.frame(ws, &flow(columns, q, v, t), v, name).unwrap().clone();
        let (m, z, p) = (at(&mut ws, -h), at(&mut ws, 0.0), at(&mut ws, h));
        let twist = &z.jacobian * nalgebra::DVector::from_column_slice(v);
        // ṗ: central difference (error h² p''' / 6).
        let pdot = (p.position - m.position) / (2.0 * h);
        // ω× = Ṙ Rᵀ.
        let wx = (p.rotation - m.rotation) / (2.0 * h) * z.rotation.transpose();
        let omega = Vec3::new(
            wx[(2, 1)] - wx[(1, 2)],
            wx[(0, 2)] - wx[(2, 0)],
            wx[(1, 0)] - wx[(0, 1)],
        ) * 0.5;
        let scale = 1.0 + twist.amax() + z.bias.amax();
        let tol = 1e-5 * scale * scale;
        for c in 0..3 {
            assert_abs_diff_eq!(twist[c], pdot[c], epsilon = tol);
            assert_abs_diff_eq!(twist[3 + c], omega[c], epsilon = tol);
        }
        // p̈: second difference (error h² p'''' / 12); ω̇: central difference of J η̇.
        let pddot = (p.position - 2.0 * z.position + m.position) / (h * h);
        let wm = &m.jacobian * nalgebra::DVector::from_column_slice(v);
        let wp = &p.jacobian * nalgebra::DVector::from_column_slice(v);
        for c in 0..3 {
            assert_abs_diff_eq!(z.bias[c], pddot[c], epsilon = tol);
            assert_abs_diff_eq!(z.bias[3 + c], (wp[3 + c] - wm[3 + c]) / (2.0 * h), epsilon = tol);
            assert_abs_diff_eq!(z.bias[c], (wp[c] - wm[c]) / (2.0 * h), epsilon = tol);
        }
        // The rotation stays a rotation.
        assert_abs_diff_eq!(z.rotation.transpose() * z.rotation, Mat3::identity(), epsilon = 1e-12);
        assert_abs_diff_eq!(z.rotation.determinant(), 1.0, epsilon = 1e-12);
    }

    fn closed_form_columns(robot: &MobileManipulator) -> [[f64; 3]; 2] {
        robot.frame_workspace().chain.unwrap().base_columns
    }

    #[test]
    fn the_end_effector_is_the_drawing_tip() {
        for kind in [ModelKind::Rigid, ModelKind::Paper] {
            let robot = model(kind);
            let mut ws = robot.frame_workspace();
            let q = [0.3, -1.2, 0.7, 1.1, -0.4];
            let v = [0.2, -0.5, 0.9, 0.3];
            let [j1, j2, tip] = robot.arm_points(&Vector5::from_column_slice(&q));
            for (name, point) in [("link1", j1), ("link2", j2), ("end_effector", tip)] {
                let f = robot.frame(&mut ws, &q, &v, name).unwrap();
                assert_abs_diff_eq!(f.position, Vec3::from(point), epsilon = 1e-12);
            }
            // The base's velocity: ẋ, ẏ, θ̇ of S (paper eq. 8).
            let s = robot.s_matrix(&Vector5::from_column_slice(&q));
            let qdot = s * crate::Vector4::from_column_slice(&v);
            let f = robot.frame(&mut ws, &q, &v, "base").unwrap();
            let twist = &f.jacobian * nalgebra::DVector::from_column_slice(&v);
            assert_abs_diff_eq!(twist[0], qdot[0], epsilon = 1e-12);
            assert_abs_diff_eq!(twist[1], qdot[1], epsilon = 1e-12);
            assert_abs_diff_eq!(twist[2], 0.0, epsilon = 1e-12);
            assert_abs_diff_eq!(twist[5], qdot[2], epsilon = 1e-12);
        }
    }

    #[test]
    fn rigid_closed_form_frames_are_those_of_paper_rigid_urdf() {
        // Same robot; both put the base frame and joint 1 at height 0 (the URDF's wheels sit
        // at height r, the closed form's at 0, but no frame of the closed form is a wheel's).
        let (robot, urdf) = (model(ModelKind::Rigid), &*PAPER_RIGID);
        let (mut ws, mut wu) = (robot.frame_workspace(), urdf.frame_workspace());
        let q = [0.4, 0.1, -2.0, 0.8, 0.6, 1.3, 0.5];
        let v = [0.7, -0.2, 0.4, -0.9];
        // The URDF's η: wheels, then theta1, theta2; its q puts the wheel angles there too.
        assert_eq!(
            urdf.coordinates(),
            ["wheel_right_joint", "wheel_left_joint", "theta1", "theta2"]
        );
        let qm = [q[0], q[1], q[2], q[5], q[6]];
        for name in ["base", "link1", "link2"] {
            let a = urdf.frame(&mut wu, &q, &v, name).unwrap().clone();
            let b = robot.frame(&mut ws, &qm, &v, name).unwrap();
            assert_abs_diff_eq!(a.position, b.position, epsilon = 1e-12);
            assert_abs_diff_eq!(a.rotation, b.rotation, epsilon = 1e-12);
            assert_abs_diff_eq!(a.jacobian, b.jacobian, epsilon = 1e-12);
            assert_abs_diff_eq!(a.bias, b.bias, epsilon = 1e-12);
        }
    }

    #[test]
    fn bad_names_and_lengths_are_errors() {
        let robot = model(ModelKind::Paper);
        let mut ws = robot.frame_workspace();
        let err = robot.frame(&mut ws, &[0.0; 5], &[0.0; 4], "tool").unwrap_err();
        assert_eq!(
            err.to_string(),
            "unknown frame `tool` (frames: base, link1, link2, end_effector)"
        );
        assert_eq!(
            robot.frame(&mut ws, &[0.0; 4], &[0.0; 4], "base").unwrap_err(),
            ModelError::ConfigurationLength { expected: 5, got: 4 }
        );
        assert_eq!(
            robot.frame(&mut ws, &[0.0; 5], &[0.0; 5], "base").unwrap_err(),
            ModelError::RatesLength { expected: 4, got: 5 }
        );
        let tiago = &*TIAGO;
        let mut wt = tiago.frame_workspace();
        let err = tiago
            .frame(&mut wt, &vec![0.0; tiago.nq()], &vec![0.0; tiago.n()], "hand")
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("unknown frame `hand` (frames: base_footprint, "),
            "{err}"
        );
        assert!(err.contains(&format!("({} in all)", tiago.links().count())), "{err}");
    }

    #[test]
    fn a_workspace_of_another_robot_is_made_anew() {
        let (tiago, rigid) = (&*TIAGO, &*PAPER_RIGID);
        let mut ws = model(ModelKind::Rigid).frame_workspace();
        let q = vec![0.1; rigid.nq()];
        let v = vec![0.2; rigid.n()];
        let a = rigid.frame(&mut ws, &q, &v, "link2").unwrap().clone();
        assert_eq!(a, *rigid.frame(&mut rigid.frame_workspace(), &q, &v, "link2").unwrap());
        let f = tiago.frame(&mut ws, &vec![0.0; tiago.nq()], &vec![0.0; tiago.n()], "arm_tool_link");
        assert_eq!(f.unwrap().jacobian.ncols(), tiago.n());
    }

    #[test]
    fn a_workspace_follows_a_change_of_geometry() {
        let mut robot = model(ModelKind::Rigid);
        let mut ws = robot.frame_workspace();
        let (q, v) = ([0.0, 0.0, 0.0, 0.0, 0.0], [0.0; 4]);
        assert_abs_diff_eq!(robot.frame(&mut ws, &q, &v, "end_effector").unwrap().position.x, 0.5);
        robot.geometry.l2 = 0.8;
        robot.kind = ModelKind::Paper;
        let f = robot.frame(&mut ws, &q, &v, "end_effector").unwrap();
        assert_abs_diff_eq!(f.position, Vec3::new(0.0, 0.0, 1.0 - 0.8), epsilon = 1e-15);
    }

    /// The closed-form bounds: `2 l1 + l2` (`paper`) and `l1 + l2` (`rigid`) for the end
    /// effector, reached by `rigid` with link 2 straight up; an unknown frame is an error.
    #[test]
    fn closed_form_reach_is_the_summed_link_lengths() {
        let (paper, rigid) = (model(ModelKind::Paper), model(ModelKind::Rigid));
        let g = paper.geometry;
        assert_abs_diff_eq!(
            paper.frame_reach("end_effector").unwrap(),
            2.0 * g.l1 + g.l2,
            epsilon = 1e-15
        );
        assert_abs_diff_eq!(paper.frame_reach("link2").unwrap(), 2.0 * g.l1, epsilon = 1e-15);
        assert_abs_diff_eq!(rigid.frame_reach("end_effector").unwrap(), g.l1 + g.l2, epsilon = 1e-15);
        assert_abs_diff_eq!(rigid.frame_reach("base").unwrap(), 0.0, epsilon = 1e-15);
        let mut ws = rigid.frame_workspace();
        let up = [0.0, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2];
        let z = rigid.frame(&mut ws, &up, &[0.0; 4], "end_effector").unwrap().position.z;
        assert_abs_diff_eq!(z, g.l1 + g.l2, epsilon = 1e-12);
        assert!(matches!(rigid.frame_reach("tip"), Err(ModelError::UnknownFrame { .. })));
    }

    fn tiago_state() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
        let n = TIAGO.n();
        (
            prop::collection::vec(-3.0f64..3.0, n + 3),
            prop::collection::vec(-1.0f64..1.0, n),
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn closed_form_derivatives_agree_with_differences(
            q in prop::array::uniform5(-3.0f64..3.0),
            v in prop::array::uniform4(-2.0f64..2.0),
            rigid in any::<bool>(),
            frame in 0usize..CLOSED_FORM_FRAMES.len(),
        ) {
            let robot = model(if rigid { ModelKind::Rigid } else { ModelKind::Paper });
            check_derivatives(&robot, &closed_form_columns(&robot), &q, &v, CLOSED_FORM_FRAMES[frame]);
        }

        /// The reach bound holds: within the declared limits of the prismatic joints
        /// (TIAGo's torso), no frame's height exceeds `frame_reach`.
        #[test]
        fn frames_stay_within_their_reach((q, v) in tiago_state(), arm in prop::array::uniform5(-3.0f64..3.0)) {
            let robot = &*TIAGO;
            let mut q = q;
            for (k, &b) in robot.eta_bodies().iter().enumerate() {
                let l = &robot.limits()[k];
                if robot.multibody.bodies[b].kind == JointKind::Prismatic {
                    q[3 + k] = q[3 + k].clamp(l.lower, l.upper);
                }
            }
            let mut ws = robot.frame_workspace();
            for name in robot.frame_names() {
                let z = robot.frame(&mut ws, &q, &v, &name).unwrap().position.z;
                let reach = robot.frame_reach(&name).unwrap();
                prop_assert!(z.abs() <= reach + 1e-12, "{name}: z = {z}, reach {reach}");
            }
            for kind in [ModelKind::Paper, ModelKind::Rigid] {
                let robot = model(kind);
                let mut ws = robot.frame_workspace();
                for name in CLOSED_FORM_FRAMES {
                    let z = robot.frame(&mut ws, &arm, &[0.0; 4], name).unwrap().position.z;
                    let reach = robot.frame_reach(name).unwrap();
                    prop_assert!(z.abs() <= reach + 1e-12, "{kind:?} {name}: z = {z}, reach {reach}");
                }
            }
        }

        #[test]
        fn tiago_derivatives_agree_with_differences((q, v) in tiago_state(), frame in 0usize..1000) {
            let robot = &*TIAGO;
            let names = robot.frame_names();
            let name = if frame % 2 == 0 { "arm_tool_link" } else { &names[frame % names.len()] };
            check_derivatives(robot, &robot.wheels.base_columns, &q, &v, name);
        }
    }
}
