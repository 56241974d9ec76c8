//! What the page draws: the robot as rigid bodies carrying shapes, and each run as the
//! world pose of every body at every frame (computed here, so the page only places
//! shapes), with the end-effector trace, the reference robot (the ghost), the payloads
//! and each run's status.

use base64::Engine as _;
use passim::model::spatial::{Mat3, Vec3};
use passim::nalgebra::{Rotation3, UnitQuaternion};
use serde_json::{json, Value};

use crate::frames::Plan;
use crate::{paper, tree, Model, Run, Track, ViewError};

/// The form of a shape, in its own frame (cylinders along their `z` axis, as in URDF).
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// A box of these edge lengths (m), centred.
    Box([f64; 3]),
    /// A cylinder, centred.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length along `z` (m).
        length: f64,
    },
    /// A sphere of this radius (m), centred.
    Sphere(f64),
    /// Mesh `index` of [`Robot::meshes`], scaled per axis.
    Mesh {
        /// Index into [`Robot::meshes`].
        index: usize,
        /// Scale per axis.
        scale: [f64; 3],
    },
    /// A joint axis: a thin line of this length (m) along `z`, centred.
    Axis(f64),
}

/// A shape fixed to a body.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// Its form.
    pub geometry: Geometry,
    /// Its origin in the body's frame.
    pub position: Vec3,
    /// Its axes in the body's frame.
    pub rotation: Mat3,
    /// RGBA, 0–1; `None`: the run's colour.
    pub color: Option<[f64; 4]>,
}

/// A rigid body of the drawing and its shapes.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Its name (the URDF link of the body's frame).
    pub name: String,
    /// Its shapes.
    pub shapes: Vec<Shape>,
}

/// The world pose of a body: position and rotation.
pub type Pose = (Vec3, Mat3);

/// A payload: a small sphere on `body` at `point` (body frame) from `start` on.
#[derive(Clone, Debug, PartialEq)]
pub struct PayloadMark {
    /// Index into [`Robot::bodies`].
    pub body: usize,
    /// Where on the body (m, body frame).
    pub point: Vec3,
    /// When it is attached (s).
    pub start: f64,
    /// The sphere's radius (m).
    pub radius: f64,
}

/// How the bodies' poses follow from a configuration.
enum Kinematics {
    Paper(paper::PaperRobot),
    Tree(Box<tree::TreeRobot>),
}

/// The robot to draw.
pub struct Robot {
    /// Its bodies, the base first.
    pub bodies: Vec<Body>,
    /// The mesh files the shapes use.
    pub meshes: Vec<Vec<u8>>,
    /// Their formats.
    pub mesh_formats: Vec<crate::meshes::MeshFormat>,
    /// The payloads.
    pub payloads: Vec<PayloadMark>,
    /// Height of the ground (m).
    pub ground: f64,
    /// The joints' CSV columns (after `x`, `y`, `theta`).
    joints: Vec<String>,
    kinematics: Kinematics,
    /// One line on what was drawn how (meshes found, stand-ins).
    note: String,
}

impl Robot {
    /// The robot of `model`; `mesh_paths` are searched for `package://` meshes.
    pub fn new(model: &Model<'_>, mesh_paths: &[std::path::PathBuf]) -> Result<Self, ViewError> {
        Ok(match model {
            Model::Paper(sc) => {
                let robot = paper::PaperRobot::new(sc);
                Self {
                    bodies: robot.bodies(),
                    meshes: Vec::new(),
                    mesh_formats: Vec::new(),
                    payloads: Vec::new(),
                    ground: robot.ground(),
                    joints: paper::JOINTS.map(String::from).to_vec(),
                    note: format!("model {}", sc.model.name.name()),
                    kinematics: Kinematics::Paper(robot),
                }
            }
            Model::Urdf { scenario: sc, urdf } => {
                let drawn = tree::TreeRobot::new(sc, urdf, mesh_paths)?;
                Self {
                    bodies: drawn.bodies.clone(),
                    meshes: drawn.meshes.clone(),
                    mesh_formats: drawn.mesh_formats.clone(),
                    payloads: drawn.payloads.clone(),
                    ground: 0.0,
                    joints: sc.robot.coordinates().to_vec(),
                    note: drawn.note.clone(),
                    kinematics: Kinematics::Tree(Box::new(drawn)),
                }
            }
        })
    }

    /// The CSV columns read: `x`, `y`, `theta`, the joints, the joints' references.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = ["x", "y", "theta"].map(String::from).to_vec();
        c.extend(self.joints.iter().cloned());
        c.extend(self.joints.iter().map(|j| format!("{j}_d")));
        c
    }

    /// The configuration `[x, y, θ, joints…]` of a row, and of the reference at `t`.
    fn configurations(&self, row: &[f64], t: f64, base_ref: &dyn Fn(f64) -> (f64, f64, f64)) -> [Vec<f64>; 2] {
        let n = self.joints.len();
        let actual = row[..3 + n].to_vec();
        let (x, y, th) = base_ref(t);
        let mut reference = vec![x, y, th];
        reference.extend_from_slice(&row[3 + n..3 + 2 * n]);
        [actual, reference]
    }

    /// The bodies' world poses at configuration `q`.
    pub fn poses(&self, q: &[f64]) -> Vec<Pose> {
        match &self.kinematics {
            Kinematics::Paper(r) => r.poses(q),
            Kinematics::Tree(r) => r.poses(q),
        }
    }

    /// The end effector's position given the bodies' poses.
    pub fn end_effector(&self, poses: &[Pose]) -> Vec3 {
        match &self.kinematics {
            Kinematics::Paper(r) => r.end_effector(poses),
            Kinematics::Tree(r) => r.end_effector(poses),
        }
    }

    /// One line on how the robot is drawn.
    pub fn summary(&self) -> &str {
        &self.note
    }
}

/// The page's data: the robot, the clock, and every run's frames.
pub struct Replay {
    /// The JSON the page reads.
    pub data: Value,
    /// The title.
    pub title: String,
}

/// Packs `values` as little-endian `f32`, base64-encoded.
pub fn f32_base64(values: &[f32]) -> String {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// Appends a pose as `x y z qx qy qz qw` (non-finite values become NaN, which the page hides).
fn push_pose(out: &mut Vec<f32>, (p, r): &Pose) {
    let q = if r.iter().all(|v| v.is_finite()) {
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r))
    } else {
        UnitQuaternion::identity()
    };
    let q = q.into_inner();
    out.extend([p.x, p.y, p.z, q.i, q.j, q.k, q.w].map(|v| v as f32));
}

fn color_hex(controller: &str) -> String {
    let [r, g, b] = crate::controller_rgb(controller);
    format!("#{r:02x}{g:02x}{b:02x}")
}

impl Replay {
    /// The data of the page for `runs` of `model` with their `tracks`, at the frames of
    /// `plan`; the title names `origin`.
    pub fn new(model: &Model<'_>, robot: &Robot, runs: &[Run], tracks: &[Track], plan: &Plan, origin: &str) -> Self {
        let base_ref = base_reference(model);
        let mut reference = Vec::new();
        let mut runs_json = Vec::new();
        for (k, (run, track)) in runs.iter().zip(tracks).enumerate() {
            let rows = plan.rows(track);
            let mut poses = Vec::with_capacity(rows.len() * robot.bodies.len() * 7);
            let mut ee = Vec::with_capacity(rows.len() * 3);
            for (f, &r) in rows.iter().enumerate() {
                let [q, q_ref] = robot.configurations(&track.rows[r], plan.times[f], &base_ref);
                let world = robot.poses(&q);
                world.iter().for_each(|p| push_pose(&mut poses, p));
                let tip = robot.end_effector(&world);
                ee.extend([tip.x, tip.y, tip.z].map(|v| v as f32));
                // The reference is the same for every run: taken from the first.
                if k == 0 {
                    robot.poses(&q_ref).iter().for_each(|p| push_pose(&mut reference, p));
                }
            }
            runs_json.push(json!({
                "name": run.name,
                "controller": run.controller,
                "color": color_hex(&run.controller),
                "status": run.status,
                "diverged": run.diverged.as_ref().map(|(t, reason)| json!({"t": t, "reason": reason})),
                "payload": run.payload,
                "frames": plan.frames_within(track),
                "poses": f32_base64(&poses),
                "ee": f32_base64(&ee),
            }));
        }
        let bodies: Vec<Value> = robot.bodies.iter().map(body_json).collect();
        let times: Vec<f32> = plan.times.iter().map(|&t| t as f32).collect();
        let payloads: Vec<Value> = robot
            .payloads
            .iter()
            .map(|p| json!({"body": p.body, "point": [p.point.x, p.point.y, p.point.z], "start": p.start, "radius": p.radius}))
            .collect();
        let meshes: Vec<String> = robot
            .meshes
            .iter()
            .map(|m| base64::engine::general_purpose::STANDARD.encode(m))
            .collect();
        let title = format!("passim view: {} ({origin})", model.name());
        Self {
            data: json!({
                "title": title,
                "ground": robot.ground,
                "interval": plan.interval,
                "times": f32_base64(&times),
                "frames": plan.times.len(),
                "bodies": bodies,
                "meshes": meshes,
                "mesh_formats": robot.mesh_formats.iter().map(|f| f.name()).collect::<Vec<_>>(),
                "payloads": payloads,
                "reference": f32_base64(&reference),
                "runs": runs_json,
            }),
            title,
        }
    }
}

/// The base's reference pose `(x_d, y_d, θ_d)` at `t`.
fn base_reference(model: &Model<'_>) -> Box<dyn Fn(f64) -> (f64, f64, f64)> {
    match model {
        Model::Paper(sc) => {
            let (r, x0, y0) = (sc.reference.clone(), sc.initial.q[0], sc.initial.q[1]);
            Box::new(move |t| r.base_pose(t, x0, y0))
        }
        Model::Urdf { scenario: sc, .. } => {
            let r = passim::Reference {
                base: sc.reference.base,
                theta_1: passim::sim::Signal::default(),
                theta_2: passim::sim::Signal::default(),
            };
            let [x0, y0, _] = sc.file.initial.base;
            Box::new(move |t| r.base_pose(t, x0, y0))
        }
    }
}

fn body_json(b: &Body) -> Value {
    let shapes: Vec<Value> = b
        .shapes
        .iter()
        .map(|s| {
            let mut pose = Vec::new();
            push_pose(&mut pose, &(s.position, s.rotation));
            let mut v = match &s.geometry {
                Geometry::Box(size) => json!({"type": "box", "size": size}),
                Geometry::Cylinder { radius, length } => {
                    json!({"type": "cylinder", "radius": radius, "length": length})
                }
                Geometry::Sphere(radius) => json!({"type": "sphere", "radius": radius}),
                Geometry::Mesh { index, scale } => json!({"type": "mesh", "mesh": index, "scale": scale}),
                Geometry::Axis(length) => json!({"type": "axis", "length": length}),
            };
            v["pose"] = json!(pose);
            if let Some(c) = s.color {
                v["color"] = json!(c);
            }
            v
        })
        .collect();
    json!({"name": b.name, "shapes": shapes})
}
