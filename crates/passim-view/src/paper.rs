//! The paper's robot (models `paper` and `rigid`) as rigid bodies for the page: a
//! platform box on the axle, two wheels turning by their angles, and the two links
//! between the points of [`passim::MobileManipulator::arm_points`] (the points the GIF
//! of `passim animate` draws).
//!
//! Sizes the model does not give (it has no chassis shape, no link thickness) are drawing
//! conventions in fractions of its geometry: the platform is `1.6 D` long, `1.6 D` wide
//! and `0.6 r` high, centred on the axle; the wheels are `0.4 r` thick; the links are
//! cylinders of radius `0.12 D`.

use passim::model::spatial::{Mat3, Vec3};
use passim::nalgebra::Vector5;
use passim::{MobileManipulator, Scenario};

use crate::scene::{Body, Geometry, Pose, Shape};

/// The CSV columns of the joints, after `x`, `y`, `theta`.
pub const JOINTS: [&str; 4] = ["theta_r", "theta_l", "theta_1", "theta_2"];

/// The paper's robot with its scenario's geometry.
pub struct PaperRobot {
    robot: MobileManipulator,
}

/// Rotation about the world's (or a frame's) `z` axis.
fn rz(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rotation about `x`.
fn rx(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about `y`.
fn ry(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

fn shape(geometry: Geometry, position: Vec3, color: Option<[f64; 4]>) -> Shape {
    Shape {
        geometry,
        position,
        rotation: Mat3::identity(),
        color,
    }
}

const DARK: [f64; 4] = [0.2, 0.2, 0.22, 1.0];

impl PaperRobot {
    /// The robot of `sc`.
    pub fn new(sc: &Scenario) -> Self {
        Self { robot: sc.robot() }
    }

    /// Height of the ground: the wheels' radius below the axle.
    pub fn ground(&self) -> f64 {
        -self.robot.geometry.r
    }

    /// The bodies: platform, right wheel, left wheel, link 1, link 2. Each link's frame has
    /// its `z` axis along the link, from its joint.
    pub fn bodies(&self) -> Vec<Body> {
        let g = &self.robot.geometry;
        let [_, joint2, tip] = self.robot.arm_points(&Vector5::new(0.0, 0.0, 0.0, 0.0, 0.0));
        let (h1, l2) = (
            joint2[2],
            (0..3).map(|k| (tip[k] - joint2[k]).powi(2)).sum::<f64>().sqrt(),
        );
        let link = |length: f64| {
            vec![
                shape(
                    Geometry::Cylinder {
                        radius: 0.12 * g.d,
                        length,
                    },
                    Vec3::new(0.0, 0.0, length / 2.0),
                    None,
                ),
                shape(Geometry::Sphere(0.18 * g.d), Vec3::zeros(), Some(DARK)),
            ]
        };
        let wheel = vec![
            shape(
                Geometry::Cylinder {
                    radius: g.r,
                    length: 0.4 * g.r,
                },
                Vec3::zeros(),
                Some(DARK),
            ),
            // A spoke, so that the wheel's turning shows.
            shape(
                Geometry::Box([1.8 * g.r, 0.2 * g.r, 0.42 * g.r]),
                Vec3::zeros(),
                Some([0.85, 0.85, 0.85, 1.0]),
            ),
        ];
        vec![
            Body {
                name: "platform".into(),
                shapes: vec![shape(
                    Geometry::Box([1.6 * g.d, 1.6 * g.d, 0.6 * g.r]),
                    Vec3::zeros(),
                    None,
                )],
            },
            Body {
                name: "wheel_r".into(),
                shapes: wheel.clone(),
            },
            Body {
                name: "wheel_l".into(),
                shapes: wheel,
            },
            Body {
                name: "link_1".into(),
                shapes: link(h1),
            },
            Body {
                name: "link_2".into(),
                shapes: link(l2),
            },
        ]
    }

    /// The bodies' world poses at `q = [x, y, θ, θr, θl, θ1, θ2]`.
    pub fn poses(&self, q: &[f64]) -> Vec<Pose> {
        let g = &self.robot.geometry;
        let (x, y, th) = (q[0], q[1], q[2]);
        let base = rz(th);
        // Wheel frames: `z` along the axle to the left, turning about it by the wheel angle
        // (positive rolls forward).
        let wheel = |side: f64, angle: f64| -> Pose {
            let centre = Vec3::new(x, y, 0.0) + base * Vec3::new(0.0, side * g.d, 0.0);
            (centre, base * rx(-std::f64::consts::FRAC_PI_2) * rz(angle))
        };
        let [j1, j2, tip] = self.robot.arm_points(&Vector5::new(x, y, th, q[5], q[6]));
        let psi = th + q[5];
        let u = Vec3::new(tip[0] - j2[0], tip[1] - j2[1], tip[2] - j2[2]);
        // Link 2's `z` axis towards the tip: tilted from the vertical by β in the plane of ψ.
        let beta = (u.x * psi.cos() + u.y * psi.sin()).atan2(u.z);
        vec![
            (Vec3::new(x, y, 0.0), base),
            wheel(-1.0, q[3]),
            wheel(1.0, q[4]),
            (Vec3::from(j1), rz(psi)),
            (Vec3::from(j2), rz(psi) * ry(beta)),
        ]
    }

    /// The tip of link 2.
    pub fn end_effector(&self, poses: &[Pose]) -> Vec3 {
        let g = &self.robot.geometry;
        let [_, joint2, tip] = self.robot.arm_points(&Vector5::new(0.0, 0.0, 0.0, 0.0, 0.0));
        let l2 = (0..3).map(|k| (tip[k] - joint2[k]).powi(2)).sum::<f64>().sqrt();
        debug_assert!((l2 - g.l2).abs() < 1e-9);
        let (p, r) = &poses[4];
        p + r * Vec3::new(0.0, 0.0, l2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn robot(model: &str) -> PaperRobot {
        let text = match model {
            "paper" => include_str!("../../../scenarios/paper.toml"),
            _ => include_str!("../../../scenarios/paper-rigid.toml"),
        };
        let sc = Scenario::from_toml(text, model).unwrap();
        assert_eq!(sc.model.name.name(), model);
        PaperRobot::new(&sc)
    }

    #[test]
    fn links_end_at_the_arm_points_of_the_model() {
        for model in ["paper", "rigid"] {
            let r = robot(model);
            let q = [0.4, -0.3, 0.7, 1.1, -0.6, 0.9, 0.5];
            let poses = r.poses(&q);
            let [j1, j2, tip] = r.robot.arm_points(&Vector5::new(q[0], q[1], q[2], q[5], q[6]));
            let bodies = r.bodies();
            // Link 1's cylinder ends at joint 2, link 2's at the tip.
            let end = |b: usize| {
                let Geometry::Cylinder { length, .. } = bodies[b].shapes[0].geometry else {
                    panic!("a link is a cylinder")
                };
                poses[b].0 + poses[b].1 * Vec3::new(0.0, 0.0, length)
            };
            for (a, b) in [
                (end(3), j2),
                (end(4), tip),
                (poses[3].0, j1),
                (r.end_effector(&poses), tip),
            ] {
                for k in 0..3 {
                    assert_abs_diff_eq!(a[k], b[k], epsilon = 1e-12);
                }
            }
            // Wheels: D to either side of the axle midpoint, axis along the axle.
            let g = r.robot.geometry;
            let left = poses[2].0 - Vec3::new(q[0], q[1], 0.0);
            assert_abs_diff_eq!(left.x, -g.d * q[2].sin(), epsilon = 1e-12);
            assert_abs_diff_eq!(left.y, g.d * q[2].cos(), epsilon = 1e-12);
            let axis = poses[2].1 * Vec3::z();
            assert_abs_diff_eq!(axis.x, -q[2].sin(), epsilon = 1e-12);
            assert_abs_diff_eq!(axis.y, q[2].cos(), epsilon = 1e-12);
        }
    }
}
