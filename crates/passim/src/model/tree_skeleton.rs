//! A URDF robot as a stick figure ([`Skeleton`]): the bodies of its kinematic tree placed
//! by forward kinematics, one link line from each body's joint to each child's joint.
//!
//! Conventions (`docs/animation.md`): `z` up, the root frame's origin at `(x, y)` and
//! height 0. The wheels are circles of the wheel radius about their joint origin, in the
//! plane normal to their axis; the chassis, which the URDF gives only as meshes, is the
//! triangle of the two wheel centres and a nose half the track ahead of the root frame, at
//! the wheel centres' height; every other body is a [`BodyKind::Link`] line from its
//! parent's joint (the root frame for bodies on the base) to its own joint. The joints
//! are the joint origins of the bodies that are not wheels, and the tips the joints of the
//! bodies without children.

use super::skeleton::{BodyKind, Polyline, Skeleton, StickFigure};
use super::spatial::{Transform, Vec3};
use super::tree::ROOT_BODY;
use crate::{ModelError, UrdfRobot};

/// Points of a wheel's outline circle (the first point is repeated at the end).
const WHEEL_POINTS: usize = 24;

impl UrdfRobot {
    /// The world transform of every body of the tree at `q = [x, y, θ, η…]`.
    fn world_frames(&self, q: &[f64]) -> Vec<Transform> {
        let qf = self.full_coordinates(q);
        let mut world: Vec<Transform> = Vec::with_capacity(qf.len());
        for (i, body) in self.multibody.bodies.iter().enumerate() {
            let x = body.transform(qf[i]);
            let frame = match body.parent {
                Some(p) => x.compose(&world[p]),
                None => x,
            };
            world.push(frame);
        }
        world
    }
}

impl Skeleton for UrdfRobot {
    fn configuration_names(&self) -> Vec<String> {
        let mut names: Vec<String> = ["x", "y", "theta"].map(String::from).to_vec();
        names.extend(self.coordinates().iter().cloned());
        names
    }

    fn ground_height(&self) -> f64 {
        // The wheel centres' height in the root frame, less the radius.
        0.5 * (self.wheels.centres[0].z + self.wheels.centres[1].z) - self.wheels.radius
    }

    fn stick_figure(&self, q: &[f64]) -> Result<StickFigure, ModelError> {
        if q.len() != self.nq() {
            return Err(ModelError::ConfigurationLength {
                expected: self.nq(),
                got: q.len(),
            });
        }
        let world = self.world_frames(q);
        let bodies = &self.multibody.bodies;
        let origin = |i: usize| -> [f64; 3] {
            let r = world[i].r;
            [r.x, r.y, r.z]
        };
        let mut figure = StickFigure::default();
        let wheels = self.wheels.bodies;
        // The chassis: the wheel centres and a nose ahead of the root frame.
        let (c0, c1) = (origin(wheels[0]), origin(wheels[1]));
        let track = ((c0[0] - c1[0]).powi(2) + (c0[1] - c1[1]).powi(2)).sqrt();
        let root = &world[ROOT_BODY];
        let ahead = root.e.tr_mul(&Vec3::x());
        let o = origin(ROOT_BODY);
        let h = 0.5 * (c0[2] + c1[2]);
        let nose = [o[0] + 0.5 * track * ahead.x, o[1] + 0.5 * track * ahead.y, h];
        figure.lines.push(Polyline {
            kind: BodyKind::Chassis,
            points: vec![c0, c1, nose, c0],
        });
        for (i, body) in bodies.iter().enumerate().skip(ROOT_BODY + 1) {
            let p = origin(i);
            if wheels.contains(&i) {
                // Two unit vectors normal to the axis span the wheel's plane.
                let axis = world[i].e.tr_mul(&body.axis);
                let helper = if axis.z.abs() < 0.9 { Vec3::z() } else { Vec3::x() };
                let u = axis.cross(&helper).normalize();
                let w = axis.cross(&u);
                let r = self.wheels.radius;
                figure.lines.push(Polyline {
                    kind: BodyKind::Wheel,
                    points: (0..=WHEEL_POINTS)
                        .map(|k| {
                            let (s, c) = (std::f64::consts::TAU * k as f64 / WHEEL_POINTS as f64).sin_cos();
                            [
                                p[0] + r * (c * u.x + s * w.x),
                                p[1] + r * (c * u.y + s * w.y),
                                p[2] + r * (c * u.z + s * w.z),
                            ]
                        })
                        .collect(),
                });
                continue;
            }
            let parent = body.parent.unwrap_or(ROOT_BODY);
            figure.lines.push(Polyline {
                kind: BodyKind::Link,
                points: vec![origin(parent), p],
            });
            figure.joints.push(p);
            if !bodies.iter().any(|b| b.parent == Some(i)) {
                figure.tips.push(p);
            }
        }
        Ok(figure)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn tiago() -> UrdfRobot {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/tiago/tiago.urdf");
        let options = crate::UrdfOptions {
            wheels: Some(["wheel_right_joint".into(), "wheel_left_joint".into()]),
            ..crate::UrdfOptions::default()
        };
        crate::urdf::load(std::path::Path::new(path), &options).unwrap()
    }

    #[test]
    fn tiago_stands_on_the_ground_and_moves_rigidly_with_its_base() {
        let r = tiago();
        assert_abs_diff_eq!(r.ground_height(), 0.0, epsilon = 1e-9);
        let names = r.configuration_names();
        assert_eq!(names[..3], ["x", "y", "theta"]);
        assert_eq!(names.len(), r.nq());
        let mut q = vec![0.0; r.nq()];
        let a = r.stick_figure(&q).unwrap();
        // Two wheels, the chassis, a link per other body; a tip at the head and the arm.
        assert_eq!(a.lines.iter().filter(|l| l.kind == BodyKind::Wheel).count(), 2);
        assert_eq!(a.lines.iter().filter(|l| l.kind == BodyKind::Chassis).count(), 1);
        assert_eq!(a.joints.len(), r.n() - 2);
        assert!(a.tips.len() >= 2, "{:?}", a.tips);
        // Base moved by (1, 2) and turned by π/2: every point rotated and shifted.
        q[0] = 1.0;
        q[1] = 2.0;
        q[2] = std::f64::consts::FRAC_PI_2;
        let b = r.stick_figure(&q).unwrap();
        for (p, m) in a.points().zip(b.points()) {
            assert_abs_diff_eq!(m[0], 1.0 - p[1], epsilon = 1e-9);
            assert_abs_diff_eq!(m[1], 2.0 + p[0], epsilon = 1e-9);
            assert_abs_diff_eq!(m[2], p[2], epsilon = 1e-9);
        }
        assert!(r.stick_figure(&q[..3]).is_err());
    }

    #[test]
    fn the_torso_lifts_every_point_above_it() {
        let r = tiago();
        let torso = 3 + r.coordinates().iter().position(|c| c == "torso_lift_joint").unwrap();
        let mut q = vec![0.0; r.nq()];
        let low = r.stick_figure(&q).unwrap();
        q[torso] = 0.1;
        let high = r.stick_figure(&q).unwrap();
        // The arm's tip rises by the lift.
        let tip = |f: &StickFigure| f.tips.iter().map(|p| p[2]).fold(f64::NEG_INFINITY, f64::max);
        assert_abs_diff_eq!(tip(&high) - tip(&low), 0.1, epsilon = 1e-9);
    }
}
