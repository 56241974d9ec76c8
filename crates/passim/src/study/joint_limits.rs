//! A run against the URDF's joint limits: the time the reference and the simulated state
//! spend outside each joint's position range `[lower, upper]` and above its velocity
//! limit, from the integration steps (as the metrics, `study/metrics.rs`).
//!
//! Time outside is the trapezoidal rule on the indicator of "outside" over every step:
//! a step `[t_k, t_{k+1}]` adds `(t_{k+1} − t_k)·(o_k + o_{k+1}) / 2`, `o = 1` at a step
//! point outside the limit and 0 inside, so a run that leaves its range for good at one
//! step point counts half of that step. Continuous joints (the wheels) have no position
//! limit; a velocity limit of 0 (the URDF gives none) is not checked. The paper's built-in
//! models have no joint limits at all: nothing is checked there.

use serde::Serialize;

use crate::{DynObserver, DynRecord, DynStepPoint, JointLimits};

/// What crossed a limit: the reference or the simulated state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum LimitedQuantity {
    /// The reference `η_d`, `v_d`.
    Reference,
    /// The simulated state `η`, `v`.
    State,
}

/// Which limit was crossed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum LimitKind {
    /// The position went below `lower`.
    Lower,
    /// The position went above `upper`.
    Upper,
    /// `|rate|` went above the velocity limit.
    Velocity,
}

/// One limit a run crossed: which joint, what crossed it, the limit and how far.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LimitViolation {
    /// The joint (coordinate) name.
    pub joint: String,
    /// The reference or the state.
    pub what: LimitedQuantity,
    /// Which limit.
    pub limit: LimitKind,
    /// The limit (rad, m, rad/s or m/s).
    #[serde(rename = "limit_value")]
    pub value: f64,
    /// The extreme value outside it: the least position below `lower`, the largest above
    /// `upper`, the largest `|rate|` above the velocity limit.
    pub extreme: f64,
    /// Time spent outside (s; trapezoidal rule on the step points, see the module docs).
    #[serde(rename = "time_outside")]
    pub time: f64,
}

impl LimitViolation {
    /// The unit of the limit: rad or m for a position, per second for a velocity.
    fn unit(&self, prismatic: bool) -> &'static str {
        match (self.limit, prismatic) {
            (LimitKind::Velocity, false) => "rad/s",
            (LimitKind::Velocity, true) => "m/s",
            (_, false) => "rad",
            (_, true) => "m",
        }
    }

    /// One line: `arm_1_joint reference above its upper limit 2.749 rad for 3.20 s (max 2.9 rad)`;
    /// `prismatic` gives the unit (m rather than rad).
    pub fn text(&self, prismatic: bool) -> String {
        let unit = self.unit(prismatic);
        let what = match self.what {
            LimitedQuantity::Reference => "reference",
            LimitedQuantity::State => "state",
        };
        let (side, extreme) = match self.limit {
            LimitKind::Lower => ("below its lower limit", "min"),
            LimitKind::Upper => ("above its upper limit", "max"),
            LimitKind::Velocity => ("above its velocity limit", "max |rate|"),
        };
        format!(
            "{} {what} {side} {} {unit} for {:.2} s ({extreme} {} {unit})",
            self.joint,
            short(self.value),
            self.time,
            short(self.extreme)
        )
    }
}

/// A number to 4 significant digits without trailing zeros (2.9, 2.749, 0.0123).
fn short(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return v.to_string();
    }
    let decimals = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// One checked quantity of one joint: the limit, and what was seen outside it.
#[derive(Clone, Copy, Debug)]
struct Tracker {
    joint: usize,
    what: LimitedQuantity,
    limit: LimitKind,
    value: f64,
    extreme: f64,
    time: f64,
    outside_before: bool,
}

impl Tracker {
    /// How far outside `x` is (> 0 outside) and the value that counts for the extreme.
    #[inline]
    fn outside(&self, x: f64) -> bool {
        match self.limit {
            LimitKind::Lower => x < self.value,
            LimitKind::Upper => x > self.value,
            LimitKind::Velocity => x.abs() > self.value,
        }
    }

    #[inline]
    fn update(&mut self, x: f64, dt: Option<f64>) {
        let out = self.outside(x);
        if let Some(dt) = dt {
            self.time += 0.5 * dt * (f64::from(u8::from(out)) + f64::from(u8::from(self.outside_before)));
        }
        if out {
            self.extreme = match self.limit {
                LimitKind::Lower => self.extreme.min(x),
                LimitKind::Upper => self.extreme.max(x),
                LimitKind::Velocity => self.extreme.max(x.abs()),
            };
        }
        self.outside_before = out;
    }
}

/// The time a run's reference and state spend outside each joint's limits
/// ([`DynObserver`] over the step points; see the module docs). Made once per run, it
/// allocates nothing while observing.
#[derive(Clone, Debug)]
pub struct JointLimitObserver {
    names: Vec<String>,
    trackers: Vec<Tracker>,
    previous_t: Option<f64>,
}

impl JointLimitObserver {
    /// An observer for the joints `names` with `limits` (one each, in coordinate order):
    /// the finite position limits and the velocity limits > 0, for the reference and the
    /// state.
    pub fn new(names: &[String], limits: &[JointLimits]) -> Self {
        let mut trackers = Vec::new();
        for what in [LimitedQuantity::Reference, LimitedQuantity::State] {
            for (joint, l) in limits.iter().enumerate() {
                let mut add = |limit, value: f64, extreme| {
                    trackers.push(Tracker {
                        joint,
                        what,
                        limit,
                        value,
                        extreme,
                        time: 0.0,
                        outside_before: false,
                    });
                };
                if l.lower.is_finite() {
                    add(LimitKind::Lower, l.lower, f64::INFINITY);
                }
                if l.upper.is_finite() {
                    add(LimitKind::Upper, l.upper, f64::NEG_INFINITY);
                }
                if l.velocity.is_finite() && l.velocity > 0.0 {
                    add(LimitKind::Velocity, l.velocity, 0.0);
                }
            }
        }
        Self {
            names: names.to_vec(),
            trackers,
            previous_t: None,
        }
    }

    /// Observes one step point.
    #[inline]
    pub fn observe_point(&mut self, p: &DynStepPoint<'_>) {
        let dt = self.previous_t.map(|t0| p.t - t0);
        for k in &mut self.trackers {
            let x = match (k.what, k.limit) {
                (LimitedQuantity::Reference, LimitKind::Velocity) => p.v_d[k.joint],
                (LimitedQuantity::Reference, _) => p.eta_d[k.joint],
                (LimitedQuantity::State, LimitKind::Velocity) => p.v[k.joint],
                (LimitedQuantity::State, _) => p.eta[k.joint],
            };
            k.update(x, dt);
        }
        self.previous_t = Some(p.t);
    }

    /// Every limit crossed at some step point, reference first, in coordinate order.
    pub fn violations(&self) -> Vec<LimitViolation> {
        self.trackers
            .iter()
            .filter(|k| k.extreme.is_finite() && (k.limit != LimitKind::Velocity || k.extreme > 0.0))
            .map(|k| LimitViolation {
                joint: self.names.get(k.joint).cloned().unwrap_or_default(),
                what: k.what,
                limit: k.limit,
                value: k.value,
                extreme: k.extreme,
                time: k.time,
            })
            .collect()
    }
}

impl DynObserver for JointLimitObserver {
    fn observe(&mut self, _record: &DynRecord) {}

    #[inline]
    fn observe_step(&mut self, point: &DynStepPoint<'_>) {
        self.observe_point(point);
    }
}
