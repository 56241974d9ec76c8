//! A URDF robot as rigid bodies for the page: one drawn body per body of the
//! library's kinematic tree ([`passim::model::tree::Multibody`], links joined by fixed joints
//! merged), carrying the `<visual>` boxes, cylinders, spheres and meshes (STL, COLLADA, OBJ) of its links
//! (placed by [`passim::UrdfRobot::link_frame`]); a link with none of these drawable is
//! drawn as the box with its inertia (its *equivalent box*), and every movable joint's
//! axis as a thin line. Poses come from the tree's joint transforms at each
//! configuration.

use std::path::{Path, PathBuf};

use passim::model::spatial::{Mat3, Transform, Vec3};
use passim::model::tree::ROOT_BODY;
use passim::model::urdf::rpy_matrix;
use passim::nalgebra::SymmetricEigen;
use passim::UrdfScenario;

use crate::meshes::{MeshFormat, MeshStore};
use crate::scene::{Body, Geometry, PayloadMark, Pose, Shape};
use crate::ViewError;

/// Links lighter than this (kg) get no stand-in (sensors, antennas: their inertia is
/// not a body's shape).
const STANDIN_MIN_MASS: f64 = 0.01;
/// The stand-in boxes' edges are kept within these lengths (m).
const STANDIN_EDGE: (f64, f64) = (0.01, 1.0);
/// The length of a drawn joint axis (m).
const AXIS_LENGTH: f64 = 0.12;
/// Density of the payload's sphere (kg/m³, steel): its radius shows its mass.
const PAYLOAD_DENSITY: f64 = 7800.0;

/// The drawn URDF robot.
pub struct TreeRobot {
    /// The drawn bodies, in the tree's order from the root's rigid group.
    pub bodies: Vec<Body>,
    /// The mesh files used.
    pub meshes: Vec<Vec<u8>>,
    /// Their formats.
    pub mesh_formats: Vec<MeshFormat>,
    /// The payloads.
    pub payloads: Vec<PayloadMark>,
    /// What was drawn how.
    pub note: String,
    robot: passim::UrdfRobot,
    /// For each tree body from [`ROOT_BODY`] + 1 on, its coordinate's index in `η`.
    eta_index: Vec<usize>,
    /// The end effector: a drawn body and a point in its frame.
    tip: (usize, Vec3),
}

/// A rotation taking `z` to the unit vector `u`.
fn z_to(u: &Vec3) -> Mat3 {
    let z = Vec3::z();
    let axis = z.cross(u);
    let s = axis.norm();
    let c = z.dot(u);
    if s < 1e-12 {
        return if c > 0.0 {
            Mat3::identity()
        } else {
            Mat3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)
        };
    }
    let k = axis / s;
    let kx = passim::model::spatial::skew(&k);
    Mat3::identity() + kx * s + kx * kx * (1.0 - c)
}

/// The box with the inertia of `link` (uniform density), at its centre of mass; `None`
/// for a light link.
fn equivalent_box(link: &urdf_rs::Link) -> Option<(Geometry, Vec3, Mat3)> {
    let m = link.inertial.mass.value;
    if m.is_nan() || m < STANDIN_MIN_MASS {
        return None;
    }
    let i = &link.inertial.inertia;
    let inertia = Mat3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    let eig = SymmetricEigen::new(inertia);
    let p = eig.eigenvalues;
    let edge = |a: f64, b: f64, c: f64| {
        (6.0 * (b + c - a) / m)
            .max(0.0)
            .sqrt()
            .clamp(STANDIN_EDGE.0, STANDIN_EDGE.1)
    };
    let size = [edge(p[0], p[1], p[2]), edge(p[1], p[2], p[0]), edge(p[2], p[0], p[1])];
    let mut axes = eig.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.set_column(2, &(-axes.column(2)));
    }
    let o = &link.inertial.origin;
    let frame = rpy_matrix(o.rpy.0[0], o.rpy.0[1], o.rpy.0[2]);
    Some((Geometry::Box(size), Vec3::from(o.xyz.0), frame * axes))
}

/// A visual's colour, inline or by the robot's named material.
fn color(visual: &urdf_rs::Visual, robot: &urdf_rs::Robot) -> Option<[f64; 4]> {
    let m = visual.material.as_ref()?;
    let c = m.color.as_ref().or_else(|| {
        robot
            .materials
            .iter()
            .find(|n| n.name == m.name)
            .and_then(|n| n.color.as_ref())
    })?;
    Some(c.rgba.0)
}

impl TreeRobot {
    /// The robot of `sc`, whose URDF is `urdf`; meshes are looked up with `mesh_paths`.
    pub fn new(sc: &UrdfScenario, urdf: &Path, mesh_paths: &[PathBuf]) -> Result<Self, ViewError> {
        let description = urdf_rs::read_file(urdf).map_err(|e| ViewError::Urdf {
            path: urdf.to_path_buf(),
            message: e.to_string(),
        })?;
        let robot = sc.robot.clone();
        let mb = &robot.multibody;
        let urdf_dir = urdf.parent().unwrap_or(Path::new("."));
        let mut store = MeshStore::default();
        let mut bodies: Vec<Body> = robot
            .bodies()
            .map(|name| Body {
                name: name.to_string(),
                shapes: Vec::new(),
            })
            .collect();
        let mut standins = 0;
        for link in &description.links {
            let Some((b, rot, pos)) = robot.link_frame(&link.name) else {
                continue;
            };
            let mut drawn = 0;
            for v in &link.visual {
                let geometry = match &v.geometry {
                    urdf_rs::Geometry::Box { size } => Geometry::Box(size.0),
                    urdf_rs::Geometry::Cylinder { radius, length } | urdf_rs::Geometry::Capsule { radius, length } => {
                        Geometry::Cylinder {
                            radius: *radius,
                            length: *length,
                        }
                    }
                    urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere(*radius),
                    urdf_rs::Geometry::Mesh { filename, scale } => match store.get(filename, urdf_dir, mesh_paths) {
                        Some(index) => Geometry::Mesh {
                            index,
                            scale: scale.as_ref().map_or([1.0; 3], |s| s.0),
                        },
                        None => continue,
                    },
                };
                let o = &v.origin;
                bodies[b].shapes.push(Shape {
                    geometry,
                    position: pos + rot * Vec3::from(o.xyz.0),
                    rotation: rot * rpy_matrix(o.rpy.0[0], o.rpy.0[1], o.rpy.0[2]),
                    color: color(v, &description),
                });
                drawn += 1;
            }
            if drawn == 0 {
                if let Some((geometry, at, axes)) = equivalent_box(link) {
                    bodies[b].shapes.push(Shape {
                        geometry,
                        position: pos + rot * at,
                        rotation: rot * axes,
                        // The run's colour.
                        color: None,
                    });
                    standins += 1;
                }
            }
        }
        // The joint axes of the movable joints (the root's x, y, θ excepted).
        for (i, body) in mb.bodies.iter().enumerate().skip(ROOT_BODY + 1) {
            bodies[i - ROOT_BODY].shapes.push(Shape {
                geometry: Geometry::Axis(AXIS_LENGTH),
                position: Vec3::zeros(),
                rotation: z_to(&body.axis),
                color: Some([0.85, 0.1, 0.1, 1.0]),
            });
        }
        let eta_index = mb.bodies[ROOT_BODY + 1..]
            .iter()
            .map(|b| {
                robot
                    .coordinates()
                    .iter()
                    .position(|c| *c == b.joint)
                    .ok_or_else(|| ViewError::Joint { joint: b.joint.clone() })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let payloads = sc
            .file
            .payloads
            .iter()
            .filter_map(|p| {
                let (b, rot, pos) = robot.link_frame(&p.link)?;
                Some(PayloadMark {
                    body: b,
                    point: pos + rot * Vec3::from(p.point),
                    start: p.start,
                    radius: (3.0 * p.mass / (4.0 * std::f64::consts::PI * PAYLOAD_DENSITY)).cbrt(),
                })
            })
            .collect();
        let tip = end_effector(&robot);
        let note = format!(
            "{} of {} mesh references found ({} mesh file(s) embedded), {} link(s) drawn as their inertia's box",
            store.found,
            store.found + store.missing,
            store.bytes.len(),
            standins
        );
        Ok(Self {
            bodies,
            meshes: store.bytes,
            mesh_formats: store.formats,
            payloads,
            note,
            robot,
            eta_index,
            tip,
        })
    }

    /// The drawn bodies' world poses at `q = [x, y, θ, η…]`.
    pub fn poses(&self, q: &[f64]) -> Vec<Pose> {
        let mb = &self.robot.multibody;
        let mut world: Vec<Transform> = Vec::with_capacity(mb.dof());
        for (i, body) in mb.bodies.iter().enumerate() {
            let qi = if i <= ROOT_BODY {
                q[i]
            } else {
                q[3 + self.eta_index[i - ROOT_BODY - 1]]
            };
            let local = body.transform(qi);
            let x = match body.parent {
                Some(p) => local.compose(&world[p]),
                None => local,
            };
            world.push(x);
        }
        // A transform from world to body coordinates: the body's axes are the rows of E.
        world[ROOT_BODY..].iter().map(|x| (x.r, x.e.transpose())).collect()
    }

    /// The end effector's position.
    pub fn end_effector(&self, poses: &[Pose]) -> Vec3 {
        let (b, point) = &self.tip;
        let (p, r) = &poses[*b];
        p + r * point
    }
}

/// The end effector: on the deepest body of the tree (the last of the longest chain from
/// the root, the arm's last link), the frame farthest from the body's origin of the
/// links merged into it (the flange or tool frame).
fn end_effector(robot: &passim::UrdfRobot) -> (usize, Vec3) {
    let mb = &robot.multibody;
    let mut depth = vec![0usize; mb.dof()];
    for (i, b) in mb.bodies.iter().enumerate() {
        depth[i] = b.parent.map_or(0, |p| depth[p] + 1);
    }
    let deepest = (ROOT_BODY..mb.dof())
        .max_by_key(|&i| (depth[i], i))
        .unwrap_or(ROOT_BODY);
    let b = deepest - ROOT_BODY;
    let point = robot
        .links()
        .filter_map(|l| robot.link_frame(l))
        .filter(|(body, ..)| *body == b)
        .map(|(_, _, pos)| *pos)
        .max_by(|a, c| a.norm().total_cmp(&c.norm()))
        .unwrap_or_else(Vec3::zeros);
    (b, point)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn equivalent_box_has_the_links_inertia() {
        // A 2 kg box 0.3 × 0.2 × 0.1 m: I = m/12 (b² + c²) about each axis.
        let (a, b, c, m) = (0.3f64, 0.2f64, 0.1f64, 2.0);
        let urdf = format!(
            r#"<robot name="r"><link name="l"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{m}"/>
            <inertia ixx="{}" ixy="0" ixz="0" iyy="{}" iyz="0" izz="{}"/></inertial></link></robot>"#,
            m / 12.0 * (b * b + c * c),
            m / 12.0 * (a * a + c * c),
            m / 12.0 * (a * a + b * b)
        );
        let mut link = urdf_rs::read_from_string(&urdf).unwrap().links.remove(0);
        let (Geometry::Box(mut size), _, axes) = equivalent_box(&link).unwrap() else {
            panic!("a box")
        };
        size.sort_by(f64::total_cmp);
        for (got, want) in size.iter().zip([c, b, a]) {
            assert_abs_diff_eq!(*got, want, epsilon = 1e-12);
        }
        assert_abs_diff_eq!(axes.determinant(), 1.0, epsilon = 1e-12);
        link.inertial.mass.value = 1e-6;
        assert!(equivalent_box(&link).is_none());
    }

    #[test]
    fn z_to_takes_z_to_the_axis() {
        for u in [Vec3::x(), -Vec3::z(), Vec3::z(), Vec3::new(0.3, -0.4, 0.5).normalize()] {
            let r = z_to(&u);
            let v = r * Vec3::z();
            for k in 0..3 {
                assert_abs_diff_eq!(v[k], u[k], epsilon = 1e-12);
            }
            assert_abs_diff_eq!(r.determinant(), 1.0, epsilon = 1e-12);
        }
    }
}
