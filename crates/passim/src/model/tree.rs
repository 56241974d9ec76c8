//! The kinematic tree of a mobile manipulator: a planar root (`x`, `y`, `θ`) and the
//! movable joints of the URDF, each joint carrying one rigid body (its child link merged
//! with every link attached to it by fixed joints).

use super::spatial::{Force, Inertia, Mat3, Motion, Transform, Vec3};

/// The type of a one-degree-of-freedom joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis (URDF `revolute` or `continuous`), radians.
    Revolute,
    /// Translation along the axis (URDF `prismatic`), metres.
    Prismatic,
}

/// One joint of the tree and the rigid body it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// The joint's name (`x`, `y`, `θ` for the planar root).
    pub joint: String,
    /// The child link's name (the body frame is this link's frame).
    pub link: String,
    /// Index of the parent body, `None` for the world.
    pub parent: Option<usize>,
    /// From the parent body's frame to the joint frame at zero joint coordinate.
    pub x_tree: Transform,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis in the body frame.
    pub axis: Vec3,
    /// Inertia of the body (its links merged) in its frame.
    pub inertia: Inertia,
}

impl Body {
    /// The joint's motion subspace `S_i` in the body frame.
    #[inline]
    pub fn motion_subspace(&self) -> Motion {
        match self.kind {
            JointKind::Revolute => Motion::new(self.axis, Vec3::zeros()),
            JointKind::Prismatic => Motion::new(Vec3::zeros(), self.axis),
        }
    }

    /// A revolute joint about its frame's `z` axis (`S_i = e_z`): every joint of the shipped
    /// robots, whose products with `S_i` are written out without the zeros.
    #[inline]
    pub(crate) fn about_z(&self) -> bool {
        self.kind == JointKind::Revolute && self.axis == Vec3::z()
    }

    /// `X⁻¹ S_i`: the joint's axis in the coordinates of the frame `x` maps to this body's
    /// (for `S_i = e_z`, `E`'s third row and `r ×` it, without the products by zeros).
    #[inline]
    pub fn subspace_from(&self, x: &Transform) -> Motion {
        if self.about_z() {
            let ang = Vec3::new(x.e[(2, 0)], x.e[(2, 1)], x.e[(2, 2)]);
            Motion {
                ang,
                lin: x.r.cross(&ang),
            }
        } else {
            x.inv_apply_motion(&self.motion_subspace())
        }
    }

    /// `m + S_i q̇` (body frame).
    #[inline]
    pub fn add_subspace(&self, m: &Motion, qd: f64) -> Motion {
        if self.about_z() {
            let mut out = *m;
            out.ang.z += qd;
            out
        } else {
            *m + self.motion_subspace().scale(qd)
        }
    }

    /// `m × (S_i q̇)`, the motion cross product (body frame).
    #[inline]
    pub fn cross_subspace(&self, m: &Motion, qd: f64) -> Motion {
        if self.about_z() {
            // a × (q e_z) = (a_y q, −a_x q, 0) for both parts.
            Motion {
                ang: Vec3::new(m.ang.y * qd, -(m.ang.x * qd), 0.0),
                lin: Vec3::new(m.lin.y * qd, -(m.lin.x * qd), 0.0),
            }
        } else {
            m.cross_motion(&self.motion_subspace().scale(qd))
        }
    }

    /// `S_iᵀ f`, the joint's share of the body force `f` (body frame).
    #[inline]
    pub fn subspace_dot(&self, f: &Force) -> f64 {
        if self.about_z() {
            // The other five products are with exact zeros.
            f.ang.z
        } else {
            self.motion_subspace().dot(f)
        }
    }

    /// The transform from the parent body's frame to this body's at joint coordinate `q`.
    ///
    /// `X_J(q) X_tree`, with the joint transform's known zeros left out of the product for
    /// a revolute joint about its frame's `z` axis (every joint of the shipped robots) and
    /// for a prismatic joint: the same entries as the general product, term for term.
    #[inline(always)]
    pub fn transform(&self, q: f64) -> Transform {
        match self.kind {
            JointKind::Revolute if self.axis == Vec3::z() => {
                // Rodrigues' rotation about z (`Transform::rotation`) has E = [c s 0; −s c 0;
                // 0 0 c + (1 − c)] and r = 0; E X_tree.e then has two terms per entry in
                // rows 0 and 1 and one in row 2, and r is X_tree.r.
                let (s, c) = crate::sin_cos(q);
                let x = &self.x_tree.e;
                let c22 = c + (1.0 - c);
                let e = Mat3::new(
                    c * x[(0, 0)] + s * x[(1, 0)],
                    c * x[(0, 1)] + s * x[(1, 1)],
                    c * x[(0, 2)] + s * x[(1, 2)],
                    -s * x[(0, 0)] + c * x[(1, 0)],
                    -s * x[(0, 1)] + c * x[(1, 1)],
                    -s * x[(0, 2)] + c * x[(1, 2)],
                    c22 * x[(2, 0)],
                    c22 * x[(2, 1)],
                    c22 * x[(2, 2)],
                );
                Transform { e, r: self.x_tree.r }
            }
            JointKind::Revolute => Transform::rotation(&self.axis, q).compose(&self.x_tree),
            // E = 1 X_tree.e = X_tree.e.
            JointKind::Prismatic => Transform {
                e: self.x_tree.e,
                r: self.x_tree.r + self.x_tree.e.tr_mul(&(self.axis * q)),
            },
        }
    }

    /// [`Self::transform`] as the general product `X_J(q) X_tree` (for tests).
    #[cfg(test)]
    fn transform_product(&self, q: f64) -> Transform {
        let joint = match self.kind {
            JointKind::Revolute => Transform::rotation(&self.axis, q),
            JointKind::Prismatic => Transform::translation(&(self.axis * q)),
        };
        joint.compose(&self.x_tree)
    }
}

/// Index of the root body (after the `x` and `y` carriages).
pub const ROOT_BODY: usize = 2;

/// A tree of one-degree-of-freedom joints, parents before children. Bodies 0, 1 and 2 are
/// the planar root: massless carriages along the world `x` and `y` axes, then the root
/// rigid group turning about the vertical by `θ`. Coordinate `i` of `q` belongs to body
/// `i`. Gravity acts along the world's `−z`.
#[derive(Clone, Debug, PartialEq)]
pub struct Multibody {
    /// The bodies, parents first.
    pub bodies: Vec<Body>,
    /// Gravitational acceleration (m/s², positive).
    pub gravity: f64,
}

impl Multibody {
    /// A tree with only the planar root, whose rigid group has inertia `root` and frame
    /// `root_link`.
    pub fn planar_root(root_link: &str, root: Inertia, gravity: f64) -> Self {
        let carriage = |joint: &str, axis: Vec3, parent| Body {
            joint: joint.to_string(),
            link: String::new(),
            parent,
            x_tree: Transform::identity(),
            kind: JointKind::Prismatic,
            axis,
            inertia: Inertia::zero(),
        };
        let bodies = vec![
            carriage("x", Vec3::x(), None),
            carriage("y", Vec3::y(), Some(0)),
            Body {
                joint: "θ".to_string(),
                link: root_link.to_string(),
                parent: Some(1),
                x_tree: Transform::identity(),
                kind: JointKind::Revolute,
                axis: Vec3::z(),
                inertia: root,
            },
        ];
        Self { bodies, gravity }
    }

    /// Number of coordinates (bodies).
    pub fn dof(&self) -> usize {
        self.bodies.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `a` and `b` equal entry by entry, bit for bit, or both zero (of either sign).
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a == 0.0 && b == 0.0)
    }

    #[test]
    fn the_written_out_joint_transforms_are_the_general_product_bit_for_bit() {
        // Fixed parts with exact zeros (axis-aligned URDF origins) and general ones.
        let fixed = [
            Transform::identity(),
            Transform::rotation(&Vec3::x(), std::f64::consts::FRAC_PI_2)
                .compose(&Transform::translation(&Vec3::new(0.1, 0.0, -0.2))),
            Transform::rotation(&Vec3::new(0.0, 0.6, 0.8), 0.7)
                .compose(&Transform::translation(&Vec3::new(0.3, -0.2, 1.1))),
            Transform::rotation(&Vec3::new(0.48, -0.6, 0.64), -2.9)
                .compose(&Transform::translation(&Vec3::new(-0.05, 0.4, 0.0))),
        ];
        let axes = [Vec3::z(), Vec3::x(), Vec3::new(0.0, 0.6, 0.8)];
        for x_tree in fixed {
            for axis in axes {
                for kind in [JointKind::Revolute, JointKind::Prismatic] {
                    let body = Body {
                        joint: "j".to_string(),
                        link: "l".to_string(),
                        parent: None,
                        x_tree,
                        kind,
                        axis,
                        inertia: Inertia::zero(),
                    };
                    for k in -40..=40 {
                        let q = 0.173 * f64::from(k) + 1e-3 * f64::from(k * k % 7);
                        let (a, b) = (body.transform(q), body.transform_product(q));
                        for i in 0..9 {
                            assert!(
                                same(a.e[i], b.e[i]),
                                "{kind:?} {axis:?} q = {q}: E[{i}] {} vs {}",
                                a.e[i],
                                b.e[i]
                            );
                        }
                        for i in 0..3 {
                            assert!(
                                same(a.r[i], b.r[i]),
                                "{kind:?} {axis:?} q = {q}: r[{i}] {} vs {}",
                                a.r[i],
                                b.r[i]
                            );
                        }
                        let f = Force {
                            ang: Vec3::new(0.3 * q, -1.1, 2.0 - q),
                            lin: Vec3::new(q, 0.5, -0.25),
                        };
                        assert!(same(body.subspace_dot(&f), body.motion_subspace().dot(&f)));
                        let (u, w) = (body.subspace_from(&a), a.inv_apply_motion(&body.motion_subspace()));
                        for i in 0..3 {
                            assert!(same(u.ang[i], w.ang[i]) && same(u.lin[i], w.lin[i]), "X⁻¹ S at {q}");
                        }
                        let m = Motion::new(Vec3::new(-0.7, 0.2 * q, 1.3), Vec3::new(0.4, -q, 0.9));
                        let (qd, sm) = (0.37 - 0.1 * q, body.motion_subspace());
                        let (a, b) = (body.add_subspace(&m, qd), m + sm.scale(qd));
                        let (c, d) = (body.cross_subspace(&m, qd), m.cross_motion(&sm.scale(qd)));
                        for i in 0..3 {
                            assert!(same(a.ang[i], b.ang[i]) && same(a.lin[i], b.lin[i]), "m + S q̇ at {q}");
                            assert!(same(c.ang[i], d.ang[i]) && same(c.lin[i], d.lin[i]), "m × S q̇ at {q}");
                        }
                    }
                }
            }
        }
    }
}
