//! Task-space references: the world position of a frame as a function of time, with its
//! first and second derivatives in closed form (`docs/task-space.md`, "Task-space
//! references"). A circle in any plane, a line segment and waypoints with minimum-jerk
//! timing, or harmonics per axis.

use serde::{Deserialize, Serialize};

use crate::model::spatial::Vec3;
use crate::Harmonic;

/// A task reference whose numbers do not describe a trajectory.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TaskReferenceError {
    /// A number that must be positive and finite is not.
    #[error("`{key}` = {value}: must be a positive finite number")]
    NotPositive {
        /// The key (within the reference).
        key: &'static str,
        /// Its value.
        value: f64,
    },
    /// A number is not finite.
    #[error("`{key}` = {value}: must be finite")]
    NotFinite {
        /// The key (within the reference).
        key: &'static str,
        /// Its value.
        value: f64,
    },
    /// The circle's normal is (nearly) zero.
    #[error("`normal` has length {length}; it must be a nonzero direction")]
    ZeroNormal {
        /// Its length.
        length: f64,
    },
    /// Waypoint lists of different lengths, or fewer than two waypoints.
    #[error("`points` has {points} entries and `times` {times}; they need the same number, at least 2")]
    Waypoints {
        /// Entries of `points`.
        points: usize,
        /// Entries of `times`.
        times: usize,
    },
    /// Waypoint times not strictly increasing.
    #[error("`times[{index}]` = {value} is not after the one before it ({previous})")]
    TimesNotIncreasing {
        /// The first offending entry.
        index: usize,
        /// Its value.
        value: f64,
        /// The entry before it.
        previous: f64,
    },
}

/// The reference position, velocity and acceleration at one instant (world frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TaskSample {
    /// `p_d` (m).
    pub position: Vec3,
    /// `ṗ_d` (m/s).
    pub velocity: Vec3,
    /// `p̈_d` (m/s²).
    pub acceleration: Vec3,
}

fn finite(key: &'static str, value: f64) -> Result<(), TaskReferenceError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(TaskReferenceError::NotFinite { key, value })
    }
}

fn positive(key: &'static str, value: f64) -> Result<(), TaskReferenceError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(TaskReferenceError::NotPositive { key, value })
    }
}

fn finite3(key: &'static str, v: &[f64; 3]) -> Result<(), TaskReferenceError> {
    v.iter().try_for_each(|x| finite(key, *x))
}

/// `type = "circle"`: `p_d = c + r (cos φ u + sin φ w)`, `φ = 2π t / T + φ₀`, in the plane
/// through `centre` with normal `normal`. `u` is the unit projection of `start` onto the
/// plane, `w = n × u`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CircleReference {
    /// The centre `c` (m, world).
    pub centre: [f64; 3],
    /// The plane's normal (any length but zero).
    pub normal: [f64; 3],
    /// The direction of the point at `φ = 0`, projected onto the plane (world `z` by
    /// default; must not be parallel to `normal`).
    pub start: [f64; 3],
    /// The radius `r` (m).
    pub radius: f64,
    /// The period `T` (s).
    pub period: f64,
    /// The phase `φ₀` at `t = 0` (rad).
    pub phase: f64,
}

impl Default for CircleReference {
    fn default() -> Self {
        Self {
            centre: [0.0; 3],
            normal: [0.0, 1.0, 0.0],
            start: [0.0, 0.0, 1.0],
            radius: 0.1,
            period: 10.0,
            phase: 0.0,
        }
    }
}

impl CircleReference {
    /// The plane's unit axes `(u, w)`.
    fn axes(&self) -> (Vec3, Vec3) {
        let n = Vec3::from(self.normal).normalize();
        let s = Vec3::from(self.start);
        let u = (s - n * n.dot(&s)).normalize();
        (u, n.cross(&u))
    }

    fn validate(&self) -> Result<(), TaskReferenceError> {
        finite3("centre", &self.centre)?;
        finite3("normal", &self.normal)?;
        finite3("start", &self.start)?;
        positive("radius", self.radius)?;
        positive("period", self.period)?;
        finite("phase", self.phase)?;
        let n = Vec3::from(self.normal);
        if n.norm() < 1e-9 {
            return Err(TaskReferenceError::ZeroNormal { length: n.norm() });
        }
        let s = Vec3::from(self.start);
        let inplane = s - n.normalize() * n.normalize().dot(&s);
        positive(
            "start (its part in the circle's plane)",
            inplane.norm() - 1e-9 * s.norm().max(1.0),
        )?;
        Ok(())
    }

    fn sample(&self, t: f64) -> TaskSample {
        let (u, w) = self.axes();
        let om = std::f64::consts::TAU / self.period;
        let (s, c) = (om * t + self.phase).sin_cos();
        let c0 = Vec3::from(self.centre);
        let r = self.radius;
        TaskSample {
            position: c0 + (u * c + w * s) * r,
            velocity: (u * (-s) + w * c) * (r * om),
            acceleration: (u * c + w * s) * (-r * om * om),
        }
    }
}

/// The minimum-jerk blend `σ(τ) = 10τ³ − 15τ⁴ + 6τ⁵` and its first two derivatives with
/// respect to `τ ∈ [0, 1]` (held at 0 before, 1 after).
fn min_jerk(tau: f64) -> (f64, f64, f64) {
    if tau <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if tau >= 1.0 {
        (1.0, 0.0, 0.0)
    } else {
        let t2 = tau * tau;
        let t3 = t2 * tau;
        (
            t3 * (10.0 - 15.0 * tau + 6.0 * t2),
            30.0 * t2 * (1.0 - 2.0 * tau + t2),
            60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2),
        )
    }
}

/// The minimum-jerk segment from `a` at `t0` to `b` at `t1`.
fn segment(a: Vec3, b: Vec3, t0: f64, t1: f64, t: f64) -> TaskSample {
    let d = t1 - t0;
    let (s, sd, sdd) = min_jerk((t - t0) / d);
    let delta = b - a;
    TaskSample {
        position: a + delta * s,
        velocity: delta * (sd / d),
        acceleration: delta * (sdd / (d * d)),
    }
}

/// `type = "line"`: from `from` to `to`, leaving at `start` and arriving `duration` later
/// with minimum-jerk timing (at rest at both ends; held before and after).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LineReference {
    /// The start point (m, world).
    pub from: [f64; 3],
    /// The end point (m, world).
    pub to: [f64; 3],
    /// When it leaves `from` (s).
    pub start: f64,
    /// How long it takes (s).
    pub duration: f64,
}

impl Default for LineReference {
    fn default() -> Self {
        Self {
            from: [0.0; 3],
            to: [0.0; 3],
            start: 0.0,
            duration: 1.0,
        }
    }
}

/// `type = "waypoints"`: through `points[k]` at `times[k]`, a minimum-jerk segment between
/// consecutive ones (at rest at every waypoint; held before the first and after the last).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WaypointReference {
    /// The waypoints (m, world).
    pub points: Vec<[f64; 3]>,
    /// Their times (s), strictly increasing.
    pub times: Vec<f64>,
}

impl WaypointReference {
    fn validate(&self) -> Result<(), TaskReferenceError> {
        if self.points.len() != self.times.len() || self.points.len() < 2 {
            return Err(TaskReferenceError::Waypoints {
                points: self.points.len(),
                times: self.times.len(),
            });
        }
        for p in &self.points {
            finite3("points", p)?;
        }
        for (k, t) in self.times.iter().enumerate() {
            finite("times", *t)?;
            if k > 0 && *t <= self.times[k - 1] {
                return Err(TaskReferenceError::TimesNotIncreasing {
                    index: k,
                    value: *t,
                    previous: self.times[k - 1],
                });
            }
        }
        Ok(())
    }

    fn sample(&self, t: f64) -> TaskSample {
        let last = self.times.len() - 1;
        let k = self.times[1..last].iter().take_while(|tk| t >= **tk).count();
        let p = |i: usize| Vec3::from(self.points[i]);
        segment(p(k), p(k + 1), self.times[k], self.times[k + 1], t)
    }
}

/// `type = "harmonics"`: `p_d,i = offset_i + Σ harmonics_i` per world axis.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HarmonicReference {
    /// The constant part (m, world).
    pub offset: [f64; 3],
    /// Harmonics of `x` (m).
    pub x: Vec<Harmonic>,
    /// Harmonics of `y` (m).
    pub y: Vec<Harmonic>,
    /// Harmonics of `z` (m).
    pub z: Vec<Harmonic>,
}

impl HarmonicReference {
    fn validate(&self) -> Result<(), TaskReferenceError> {
        finite3("offset", &self.offset)?;
        for h in self.x.iter().chain(&self.y).chain(&self.z) {
            finite("amplitude", h.amplitude)?;
            finite("frequency", h.frequency)?;
            finite("phase", h.phase)?;
        }
        Ok(())
    }

    fn sample(&self, t: f64) -> TaskSample {
        let mut out = TaskSample {
            position: Vec3::from(self.offset),
            ..TaskSample::default()
        };
        for (i, hs) in [&self.x, &self.y, &self.z].into_iter().enumerate() {
            for h in hs {
                let (p, v, a) = h.eval(t);
                out.position[i] += p;
                out.velocity[i] += v;
                out.acceleration[i] += a;
            }
        }
        out
    }
}

/// A frame's reference position in the world, by `type`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
#[non_exhaustive]
pub enum TaskReference {
    /// `type = "circle"`.
    Circle(CircleReference),
    /// `type = "line"`.
    Line(LineReference),
    /// `type = "waypoints"`.
    Waypoints(WaypointReference),
    /// `type = "harmonics"`.
    Harmonics(HarmonicReference),
}

impl Default for TaskReference {
    fn default() -> Self {
        Self::Circle(CircleReference::default())
    }
}

impl TaskReference {
    /// Checks the numbers.
    ///
    /// # Errors
    /// [`TaskReferenceError`] naming the key.
    pub fn validate(&self) -> Result<(), TaskReferenceError> {
        match self {
            Self::Circle(c) => c.validate(),
            Self::Line(l) => {
                finite3("from", &l.from)?;
                finite3("to", &l.to)?;
                finite("start", l.start)?;
                positive("duration", l.duration)
            }
            Self::Waypoints(w) => w.validate(),
            Self::Harmonics(h) => h.validate(),
        }
    }

    /// The reference at `t` (a validated reference).
    pub fn sample(&self, t: f64) -> TaskSample {
        match self {
            Self::Circle(c) => c.sample(t),
            Self::Line(l) => segment(l.from.into(), l.to.into(), l.start, l.start + l.duration, t),
            Self::Waypoints(w) => w.sample(t),
            Self::Harmonics(h) => h.sample(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn references() -> Vec<TaskReference> {
        vec![
            TaskReference::Circle(CircleReference {
                centre: [1.0, 0.5, 0.8],
                normal: [0.3, 1.0, 0.1],
                start: [0.0, 0.0, 1.0],
                radius: 0.15,
                period: 4.0,
                phase: 0.4,
            }),
            TaskReference::Line(LineReference {
                from: [0.0, 1.0, 2.0],
                to: [1.0, -1.0, 0.5],
                start: 0.5,
                duration: 2.0,
            }),
            TaskReference::Waypoints(WaypointReference {
                points: vec![[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 0.5]],
                times: vec![0.2, 1.2, 2.7],
            }),
            TaskReference::Harmonics(HarmonicReference {
                offset: [0.1, 0.2, 0.3],
                x: vec![Harmonic {
                    amplitude: 0.2,
                    frequency: 1.3,
                    phase: 0.1,
                    wave: crate::Wave::Sin,
                }],
                y: vec![],
                z: vec![Harmonic {
                    amplitude: 0.05,
                    frequency: 2.0,
                    phase: 0.0,
                    wave: crate::Wave::Cos,
                }],
            }),
        ]
    }

    #[test]
    fn derivatives_agree_with_differences() {
        let h = 1e-5;
        for r in references() {
            r.validate().unwrap();
            for k in 0..60 {
                let t = -0.3 + 0.0537 * k as f64;
                let (a, b, c) = (r.sample(t - h), r.sample(t), r.sample(t + h));
                let v = (c.position - a.position) / (2.0 * h);
                let acc = (c.velocity - a.velocity) / (2.0 * h);
                assert_abs_diff_eq!(b.velocity, v, epsilon = 1e-7);
                assert_abs_diff_eq!(b.acceleration, acc, epsilon = 1e-6);
            }
        }
    }

    #[test]
    fn circle_stays_on_its_circle_in_its_plane() {
        let TaskReference::Circle(c) = &references()[0] else {
            unreachable!()
        };
        let n = Vec3::from(c.normal).normalize();
        for k in 0..20 {
            let p = c.sample(0.3 * k as f64).position - Vec3::from(c.centre);
            assert_abs_diff_eq!(p.norm(), c.radius, epsilon = 1e-14);
            assert_abs_diff_eq!(p.dot(&n), 0.0, epsilon = 1e-14);
        }
    }

    #[test]
    fn min_jerk_waypoints_are_reached_at_rest() {
        let r = &references()[2];
        let TaskReference::Waypoints(w) = r else { unreachable!() };
        for (p, t) in w.points.iter().zip(&w.times) {
            let s = r.sample(*t);
            assert_abs_diff_eq!(s.position, Vec3::from(*p), epsilon = 1e-14);
            assert_abs_diff_eq!(s.velocity, Vec3::zeros(), epsilon = 1e-14);
            assert_abs_diff_eq!(s.acceleration, Vec3::zeros(), epsilon = 1e-12);
        }
        // Before the first and after the last: held.
        assert_eq!(r.sample(-1.0).position, Vec3::from(w.points[0]));
        assert_eq!(r.sample(9.0).position, Vec3::from(w.points[2]));
    }

    #[test]
    fn bad_numbers_are_errors() {
        let c = |f: fn(&mut CircleReference)| {
            let mut c = CircleReference::default();
            f(&mut c);
            TaskReference::Circle(c).validate()
        };
        assert!(matches!(
            c(|c| c.radius = 0.0),
            Err(TaskReferenceError::NotPositive { key: "radius", .. })
        ));
        assert!(matches!(
            c(|c| c.period = -1.0),
            Err(TaskReferenceError::NotPositive { key: "period", .. })
        ));
        assert!(matches!(
            c(|c| c.normal = [0.0; 3]),
            Err(TaskReferenceError::ZeroNormal { .. })
        ));
        assert!(c(|c| c.start = [0.0, 2.0, 0.0]).is_err());
        assert!(c(|c| c.centre[1] = f64::NAN).is_err());
        let w = TaskReference::Waypoints(WaypointReference {
            points: vec![[0.0; 3]; 2],
            times: vec![1.0, 1.0],
        });
        assert!(matches!(
            w.validate(),
            Err(TaskReferenceError::TimesNotIncreasing { index: 1, .. })
        ));
        let w = TaskReference::Waypoints(WaypointReference {
            points: vec![[0.0; 3]; 1],
            times: vec![1.0],
        });
        assert!(matches!(
            w.validate(),
            Err(TaskReferenceError::Waypoints { points: 1, .. })
        ));
        let l = TaskReference::Line(LineReference {
            duration: 0.0,
            ..LineReference::default()
        });
        assert!(l.validate().is_err());
    }
}
