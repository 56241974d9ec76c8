//! Stick figures: the robot's bodies as polylines in world coordinates, for drawing.
//!
//! A model that can be drawn implements [`Skeleton`]: given its configuration (the
//! coordinates named by [`Skeleton::configuration_names`], which are also the run CSV's
//! column names), it returns a [`StickFigure`] — polylines tagged with the kind of body
//! they outline, the joint positions and the end effectors — in metres, with `z` up.
//! Nothing here is model-specific except the implementations, so a model given as a tree
//! of bodies (one polyline per body, from its joint to its children's joints) fits the
//! same interface. `docs/animation.md` states the conventions of both current models.

use crate::model::{MobileManipulator, ModelKind, Vector5};
use crate::ModelError;

/// Points of a wheel's outline circle (the first point is repeated at the end).
const WHEEL_POINTS: usize = 24;

/// What a polyline of a [`StickFigure`] outlines.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum BodyKind {
    /// The mobile base's outline (its shape is a drawing convention, not part of the model).
    Chassis,
    /// A wheel (its outline circle, in the wheel's plane).
    Wheel,
    /// An arm link, from its joint to the next joint or to the tip.
    Link,
}

/// One polyline of a stick figure: points in world coordinates (m, `z` up). A closed
/// outline repeats its first point at the end.
#[derive(Clone, Debug, PartialEq)]
pub struct Polyline {
    /// What it outlines.
    pub kind: BodyKind,
    /// The points, in order.
    pub points: Vec<[f64; 3]>,
}

/// A robot at one configuration, as polylines and points in world coordinates (m, `z` up).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StickFigure {
    /// The bodies' outlines.
    pub lines: Vec<Polyline>,
    /// The arm's joints, from the base outwards.
    pub joints: Vec<[f64; 3]>,
    /// The end effectors (the arm's tip).
    pub tips: Vec<[f64; 3]>,
}

impl StickFigure {
    /// Every point of the figure: polylines, joints and tips.
    pub fn points(&self) -> impl Iterator<Item = &[f64; 3]> {
        self.lines
            .iter()
            .flat_map(|l| l.points.iter())
            .chain(self.joints.iter())
            .chain(self.tips.iter())
    }
}

/// A robot model that can draw itself as a stick figure.
pub trait Skeleton {
    /// Names of the configuration coordinates, in the order [`Skeleton::stick_figure`]
    /// takes them; they are the columns of a run's CSV that hold them.
    fn configuration_names(&self) -> Vec<String>;

    /// Height (m) of the ground the robot stands on, in the figure's world coordinates.
    fn ground_height(&self) -> f64;

    /// The figure at configuration `q` (one value per [`Skeleton::configuration_names`]).
    /// Non-finite coordinates give non-finite points, which a drawing skips.
    fn stick_figure(&self, q: &[f64]) -> Result<StickFigure, ModelError>;
}

impl MobileManipulator {
    /// The arm's points at `q = [x, y, θ, θ1, θ2]`: joint 1 on the base, joint 2, and the
    /// tip of link 2.
    ///
    /// - `rigid` (`docs/model.md` §3): joint 1 at `(x, y, 0)`, joint 2 at `(x, y, l1)`, tip
    ///   at joint 2 `+ l2 (cos θ2 cos ψ, cos θ2 sin ψ, sin θ2)`, `ψ = θ + θ1`.
    /// - `paper` (eq. 4 as written, `docs/model.md` §2 and §6 items 2–3): joint 2 at
    ///   `(x, y, 2 l1)`, tip at joint 2 `+ l2 (−sin θ2 cos ψ, −sin θ2 sin ψ, −cos θ2)`; the
    ///   model's kinetic energy uses this point's horizontal components.
    pub fn arm_points(&self, q: &Vector5) -> [[f64; 3]; 3] {
        let g = &self.geometry;
        let (x, y) = (q[0], q[1]);
        let (sp, cp) = (q[2] + q[3]).sin_cos();
        let (s2, c2) = q[4].sin_cos();
        let (height, reach) = match self.kind {
            ModelKind::Rigid => (g.l1, [c2 * cp, c2 * sp, s2]),
            ModelKind::Paper => (2.0 * g.l1, [-s2 * cp, -s2 * sp, -c2]),
        };
        let joint2 = [x, y, height];
        let tip = [
            joint2[0] + g.l2 * reach[0],
            joint2[1] + g.l2 * reach[1],
            joint2[2] + g.l2 * reach[2],
        ];
        [[x, y, 0.0], joint2, tip]
    }

    /// The robot at `q = [x, y, θ, θ1, θ2]` as a stick figure.
    ///
    /// The axle midpoint `(x, y)` is at `z = 0`. The wheels are circles of radius `r` in
    /// the vertical plane of the heading, centred `D` to either side of the axle midpoint,
    /// so the ground is at `z = −r`. The chassis, which the model gives no shape, is drawn
    /// as the triangle of the two wheel centres and a nose `D` ahead of the axle midpoint:
    /// it points along the heading. Then link 1 and link 2 of [`Self::arm_points`].
    pub fn stick_figure(&self, q: &Vector5) -> StickFigure {
        let g = &self.geometry;
        let (x, y) = (q[0], q[1]);
        let (s, c) = q[2].sin_cos();
        // Heading h = (cos θ, sin θ); left normal n = (−sin θ, cos θ).
        let right = [x + g.d * s, y - g.d * c, 0.0];
        let left = [x - g.d * s, y + g.d * c, 0.0];
        let nose = [x + g.d * c, y + g.d * s, 0.0];
        let wheel = |centre: [f64; 3]| Polyline {
            kind: BodyKind::Wheel,
            points: (0..=WHEEL_POINTS)
                .map(|k| {
                    let phi = 2.0 * std::f64::consts::PI * (k % WHEEL_POINTS) as f64 / WHEEL_POINTS as f64;
                    let (sf, cf) = phi.sin_cos();
                    [centre[0] + g.r * cf * c, centre[1] + g.r * cf * s, centre[2] + g.r * sf]
                })
                .collect(),
        };
        let [joint1, joint2, tip] = self.arm_points(q);
        StickFigure {
            lines: vec![
                Polyline {
                    kind: BodyKind::Chassis,
                    points: vec![right, nose, left, right],
                },
                wheel(right),
                wheel(left),
                Polyline {
                    kind: BodyKind::Link,
                    points: vec![joint1, joint2],
                },
                Polyline {
                    kind: BodyKind::Link,
                    points: vec![joint2, tip],
                },
            ],
            joints: vec![joint1, joint2],
            tips: vec![tip],
        }
    }
}

impl Skeleton for MobileManipulator {
    fn configuration_names(&self) -> Vec<String> {
        ["x", "y", "theta", "theta_1", "theta_2"].map(String::from).to_vec()
    }

    fn ground_height(&self) -> f64 {
        -self.geometry.r
    }

    fn stick_figure(&self, q: &[f64]) -> Result<StickFigure, ModelError> {
        let q: [f64; 5] = q.try_into().map_err(|_| ModelError::ConfigurationLength {
            expected: 5,
            got: q.len(),
        })?;
        Ok(MobileManipulator::stick_figure(self, &Vector5::from(q)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Parameters;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    const TOL: f64 = 1e-12;

    fn robot(kind: ModelKind) -> MobileManipulator {
        MobileManipulator::new(kind, Parameters::default().geometry())
    }

    fn assert_point(a: [f64; 3], b: [f64; 3]) {
        for k in 0..3 {
            assert_abs_diff_eq!(a[k], b[k], epsilon = TOL);
        }
    }

    #[test]
    fn rigid_arm_matches_hand_computed_positions() {
        // r = 0.1, D = 0.25, l1 = l2 = 0.5. θ = π/2, θ1 = π/2 → ψ = π, pointing to −x;
        // θ2 = π/6 → reach l2 cos 30° = 0.4330 horizontally, rise l2 sin 30° = 0.25.
        let q = Vector5::new(
            1.0,
            2.0,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::FRAC_PI_6,
        );
        let [j1, j2, tip] = robot(ModelKind::Rigid).arm_points(&q);
        assert_point(j1, [1.0, 2.0, 0.0]);
        assert_point(j2, [1.0, 2.0, 0.5]);
        assert_point(tip, [1.0 - 0.5 * 3f64.sqrt() / 2.0, 2.0, 0.75]);
        // θ2 = π/2: straight up.
        let up = Vector5::new(0.0, 0.0, 0.3, -1.1, std::f64::consts::FRAC_PI_2);
        assert_point(robot(ModelKind::Rigid).arm_points(&up)[2], [0.0, 0.0, 1.0]);
    }

    #[test]
    fn paper_arm_follows_eq_4() {
        // Eq. (4): x2 = x − l2 sin θ2 cos ψ, y2 = y − l2 sin θ2 sin ψ, z2 = 2 l1 − l2 cos θ2.
        // θ = 0, θ1 = π/3 → ψ = π/3 (cos ½, sin √3/2); θ2 = π/2 → horizontal, height 2 l1.
        let q = Vector5::new(-1.0, 0.5, 0.0, std::f64::consts::FRAC_PI_3, std::f64::consts::FRAC_PI_2);
        let [j1, j2, tip] = robot(ModelKind::Paper).arm_points(&q);
        assert_point(j1, [-1.0, 0.5, 0.0]);
        assert_point(j2, [-1.0, 0.5, 1.0]);
        assert_point(tip, [-1.0 - 0.25, 0.5 - 0.25 * 3f64.sqrt(), 1.0]);
        // θ2 = 0 hangs straight down from joint 2.
        let down = Vector5::new(0.0, 0.0, 2.0, 1.0, 0.0);
        assert_point(robot(ModelKind::Paper).arm_points(&down)[2], [0.0, 0.0, 0.5]);
    }

    #[test]
    fn base_outline_matches_hand_computed_positions() {
        // Heading θ = π/2 (along +y): the right wheel is at +x, the left at −x, the nose at +y.
        let q = Vector5::new(3.0, -1.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0);
        let fig = robot(ModelKind::Rigid).stick_figure(&q);
        let chassis = &fig.lines[0];
        assert_eq!(chassis.kind, BodyKind::Chassis);
        assert_eq!(chassis.points.len(), 4);
        assert_point(chassis.points[0], [3.25, -1.0, 0.0]);
        assert_point(chassis.points[1], [3.0, -0.75, 0.0]);
        assert_point(chassis.points[2], [2.75, -1.0, 0.0]);
        assert_point(chassis.points[3], chassis.points[0]);
        // Wheels: radius r about their centres, in the vertical plane of the heading,
        // touching the ground at z = −r.
        for (line, centre) in fig.lines[1..3].iter().zip([[3.25, -1.0, 0.0], [2.75, -1.0, 0.0]]) {
            assert_eq!(line.kind, BodyKind::Wheel);
            assert_point(line.points[0], line.points[WHEEL_POINTS]);
            for p in &line.points {
                assert_abs_diff_eq!(p[0], centre[0], epsilon = TOL);
                let d = ((p[1] - centre[1]).powi(2) + (p[2] - centre[2]).powi(2)).sqrt();
                assert_abs_diff_eq!(d, 0.1, epsilon = TOL);
            }
            let lowest = line.points.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
            assert_abs_diff_eq!(lowest, robot(ModelKind::Rigid).ground_height(), epsilon = TOL);
        }
        assert_eq!(fig.lines.iter().filter(|l| l.kind == BodyKind::Link).count(), 2);
        assert_eq!(fig.joints.len(), 2);
        assert_eq!(fig.tips, vec![robot(ModelKind::Rigid).arm_points(&q)[2]]);
    }

    #[test]
    fn trait_checks_the_configuration_length() {
        let r = robot(ModelKind::Paper);
        assert_eq!(r.configuration_names().len(), 5);
        let q = [0.1, 0.2, 0.3, 0.4, 0.5];
        let via_trait = Skeleton::stick_figure(&r, &q).unwrap();
        assert_eq!(via_trait, r.stick_figure(&Vector5::from(q)));
        assert_eq!(
            Skeleton::stick_figure(&r, &q[..4]),
            Err(ModelError::ConfigurationLength { expected: 5, got: 4 })
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        /// Moving the base by (dx, dy) and turning it by δ moves every point of the figure
        /// rigidly: p' = R_z(δ) (p − (x, y, 0)) + (x', y', 0).
        #[test]
        fn base_pose_moves_the_figure_rigidly(
            pose in prop::array::uniform3(-5.0f64..5.0),
            moved in prop::array::uniform3(-5.0f64..5.0),
            arm in prop::array::uniform2(-4.0f64..4.0),
            rigid in any::<bool>(),
        ) {
            let r = robot(if rigid { ModelKind::Rigid } else { ModelKind::Paper });
            let a = r.stick_figure(&Vector5::new(pose[0], pose[1], pose[2], arm[0], arm[1]));
            let b = r.stick_figure(&Vector5::new(moved[0], moved[1], pose[2] + moved[2], arm[0], arm[1]));
            let (s, c) = moved[2].sin_cos();
            let pa: Vec<_> = a.points().collect();
            let pb: Vec<_> = b.points().collect();
            prop_assert_eq!(pa.len(), pb.len());
            for (p, q) in pa.iter().zip(&pb) {
                let (dx, dy) = (p[0] - pose[0], p[1] - pose[1]);
                let expected = [moved[0] + c * dx - s * dy, moved[1] + s * dx + c * dy, p[2]];
                for k in 0..3 {
                    prop_assert!((q[k] - expected[k]).abs() < 1e-9, "{q:?} vs {expected:?}");
                }
            }
        }

        /// The links keep their lengths: link 2 is l2 long, link 1 l1 (rigid) or 2 l1 (paper).
        #[test]
        fn links_keep_their_lengths(
            pose in prop::array::uniform3(-5.0f64..5.0),
            arm in prop::array::uniform2(-4.0f64..4.0),
            rigid in any::<bool>(),
        ) {
            let kind = if rigid { ModelKind::Rigid } else { ModelKind::Paper };
            let r = robot(kind);
            let [j1, j2, tip] = r.arm_points(&Vector5::new(pose[0], pose[1], pose[2], arm[0], arm[1]));
            let dist = |a: [f64; 3], b: [f64; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            let l1 = if rigid { 0.5 } else { 1.0 };
            prop_assert!((dist(j1, j2) - l1).abs() < 1e-12);
            prop_assert!((dist(j2, tip) - 0.5).abs() < 1e-12);
        }
    }
}
