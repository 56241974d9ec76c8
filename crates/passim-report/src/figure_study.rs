//! What a figure of [`crate::plots`] needs of a study, for either robot kind: the paper
//! model's [`Scenario`] with its [`RunResult`]s and a URDF robot's [`UrdfScenario`] with its
//! [`RunResult<DynRecord>`]s. The figures are drawn by one code path from these: one panel per
//! coordinate (or per parameter), named and with units as the robot has them. A
//! [`FigureRun`] is also what the study's other outputs read of a run
//! ([`crate::study::Study`]).

use passim::model::ALPHA_NAMES;
use passim::sim::{BaseReference, DivergenceReason};
use passim::study::{FigureKind, LimitViolation, Settling, WindowStats};
use passim::{DynRecord, Outcome, Record, Scenario, UrdfScenario};

use crate::plots::Event;
use crate::study::RunResult;

/// An output record of either loop: what a time plot reads of it (slices by coordinate,
/// or by parameter for `alpha`).
pub trait Sample {
    /// Time (s).
    fn t(&self) -> f64;
    /// `q = [x, y, θ, η…]`.
    fn q(&self) -> &[f64];
    /// `η`.
    fn eta(&self) -> &[f64];
    /// `η_d`.
    fn eta_d(&self) -> &[f64];
    /// `v`.
    fn v(&self) -> &[f64];
    /// `v_d`.
    fn v_d(&self) -> &[f64];
    /// The applied torque.
    fn tau(&self) -> &[f64];
    /// The external torque.
    fn tau_dist(&self) -> &[f64];
    /// The plant's true `α`.
    fn alpha(&self) -> &[f64];
    /// `α̂` (adaptive controllers).
    fn alpha_hat(&self) -> Option<&[f64]>;
    /// `τ̂_p` (adaptive controllers).
    fn tau_hat(&self) -> Option<&[f64]>;
    /// The Lyapunov function.
    fn lyapunov(&self) -> Option<f64>;
    /// `‖Ŵ‖_F` (neural controllers).
    fn rbf_weight_norm(&self) -> Option<f64>;
}

/// [`Sample`] for a record type, its estimates under `self` or under `self.$d`.
macro_rules! sample {
    ($t:ty $(, $d:ident)?) => {
        impl Sample for $t {
            fn t(&self) -> f64 {
                self.t
            }
            slices!(q, eta, eta_d, v, v_d, tau, tau_dist, alpha);
            fn alpha_hat(&self) -> Option<&[f64]> {
                self$(.$d)?.alpha_hat.as_ref().map(|a| a.as_slice())
            }
            fn tau_hat(&self) -> Option<&[f64]> {
                self$(.$d)?.tau_hat.as_ref().map(|a| a.as_slice())
            }
            fn lyapunov(&self) -> Option<f64> {
                self.lyapunov
            }
            fn rbf_weight_norm(&self) -> Option<f64> {
                self$(.$d)?.rbf_weight_norm
            }
        }
    };
}

/// The slices both records keep under the same names.
macro_rules! slices {
    ($($f:ident),*) => {
        $(fn $f(&self) -> &[f64] {
            self.$f.as_slice()
        })*
    };
}

sample!(Record, diagnostics);
sample!(DynRecord);

/// A run of a study, as a figure draws it and as the study's outputs see it.
pub trait FigureRun: Send + Sync {
    /// Its output records.
    type Rec: Sample;
    /// The run's name.
    fn name(&self) -> &str;
    /// The controller's short name (its colour).
    fn controller(&self) -> &'static str;
    /// Whether the external torques applied.
    fn disturbed(&self) -> bool;
    /// Whether the plant's parameters change (a perturbation, a payload).
    fn varied(&self) -> bool;
    /// Every output record, in time order.
    fn records(&self) -> &[Self::Rec];
    /// How it ended.
    fn outcome(&self) -> &Outcome;
    /// Its metric windows, in the scenario's order.
    fn windows(&self) -> &[WindowStats];
    /// `∫‖τ‖² dt`.
    fn effort(&self) -> f64;
    /// Settling of each coordinate (with a settling band).
    fn settling(&self) -> Option<&[Settling]>;
    /// The joint limits its reference or state crossed (robots with limits).
    fn limits(&self) -> &[LimitViolation];
    /// Window `name`'s statistics.
    fn window(&self, name: &str) -> Option<&WindowStats> {
        self.windows().iter().find(|w| w.window == name)
    }
}

/// A study, as its figures see it: the robot's coordinates and parameters, the horizon,
/// the base reference and the times at which things switch on.
pub trait FigureStudy: Sync {
    /// The study's runs.
    type Run: FigureRun;
    /// The horizon (s).
    fn horizon(&self) -> f64;
    /// The number of coordinates of `η` (the first two are the wheels).
    fn coordinates(&self) -> usize;
    /// The caption and the axis name of coordinate `i`'s panel in a figure of `kind`.
    fn label(&self, kind: FigureKind, i: usize) -> (String, &'static str);
    /// The unit of coordinate `i`'s torque.
    fn torque_unit(&self, i: usize) -> &'static str;
    /// Coordinate `i`'s effort limit, where the robot declares one.
    fn effort_limit(&self, i: usize) -> Option<f64>;
    /// The panels of an `alpha` figure of `runs`: the index into `α`, the caption and the
    /// axis name of each.
    fn parameters(&self, runs: &[&Self::Run]) -> Vec<(usize, String, &'static str)>;
    /// The legend's names of the true `α` of the varied and of the unvaried runs, where
    /// a figure has both.
    fn truth_labels(&self) -> [&'static str; 2];
    /// The switch-on markers of the time panels of `runs` inside the window.
    fn events(&self, runs: &[&Self::Run], window: (f64, f64)) -> Vec<Event>;
    /// When run `r`'s disturbance (perturbation, payload) switches on, and what switches on.
    fn switch_on(&self, r: &Self::Run) -> Option<(f64, &'static str)>;
    /// The base's reference and its initial `(x, y)`.
    fn base(&self) -> (&BaseReference, (f64, f64));
    /// Why a run stopped, in the robot's words.
    fn reason(&self, reason: &DivergenceReason) -> String;
}

/// A run on any robot. It is drawn as varied when its parameters change (a
/// perturbation, a payload).
impl<Rec: Sample + Send + Sync> FigureRun for RunResult<Rec> {
    type Rec = Rec;
    fn name(&self) -> &str {
        &self.name
    }
    fn controller(&self) -> &'static str {
        self.controller
    }
    fn disturbed(&self) -> bool {
        self.disturbance
    }
    fn varied(&self) -> bool {
        self.perturbation || self.payload
    }
    fn records(&self) -> &[Rec] {
        &self.records
    }
    fn outcome(&self) -> &Outcome {
        &self.outcome
    }
    fn windows(&self) -> &[WindowStats] {
        &self.windows
    }
    fn effort(&self) -> f64 {
        self.effort
    }
    fn settling(&self) -> Option<&[Settling]> {
        self.settling.as_deref()
    }
    fn limits(&self) -> &[LimitViolation] {
        &self.limits
    }
}

/// The coordinates of the paper model's `η`: symbol and what it is. The wheels are
/// written R and L (a lower-case l reads as a 1 next to θ1).
const COORDS: [(&str, &str); 4] = [
    ("θ_R", "right wheel"),
    ("θ_L", "left wheel"),
    ("θ1", "joint 1"),
    ("θ2", "joint 2"),
];
const ERRORS: [&str; 4] = ["e_R", "e_L", "e_1", "e_2"];
const TORQUES: [&str; 4] = ["τ_R", "τ_L", "τ1", "τ2"];

impl FigureStudy for Scenario {
    type Run = RunResult;
    fn horizon(&self) -> f64 {
        self.simulation.horizon
    }
    fn coordinates(&self) -> usize {
        COORDS.len()
    }
    fn label(&self, kind: FigureKind, i: usize) -> (String, &'static str) {
        let (sym, what) = COORDS[i];
        match kind {
            // The wheel angles are near-straight ramps (to hundreds of rad): their rates
            // show how they are tracked.
            FigureKind::Tracking if i < 2 => {
                let side = &sym[sym.len() - 1..];
                (format!("ω_{side} = dθ_{side}/dt - {what} rate"), "rate [rad/s]")
            }
            FigureKind::Tracking => (format!("{sym} - {what}"), "angle [rad]"),
            FigureKind::LogErrors => (
                format!("|{}| = |{sym} − {sym},d|  ({what})", ERRORS[i]),
                "|error| [rad] (log)",
            ),
            FigureKind::Errors => (format!("{} = {sym} − {sym},d  ({what})", ERRORS[i]), "error [rad]"),
            FigureKind::DisturbanceEstimate => (format!("{} - {what}: τ̂_p and τ_d", TORQUES[i]), "torque [N·m]"),
            _ => (format!("{} - {what}", TORQUES[i]), "torque [N·m]"),
        }
    }
    fn torque_unit(&self, _: usize) -> &'static str {
        "N·m"
    }
    fn effort_limit(&self, _: usize) -> Option<f64> {
        None
    }
    fn parameters(&self, _: &[&RunResult]) -> Vec<(usize, String, &'static str)> {
        (0..self.model.name.n_alpha())
            .map(|k| {
                // Masses, then inertias.
                let unit = if k < 3 { "mass [kg]" } else { "inertia [kg·m²]" };
                (k, format!("{} - estimate and true value", ALPHA_NAMES[k]), unit)
            })
            .collect()
    }
    fn truth_labels(&self) -> [&'static str; 2] {
        if self.payloads.is_empty() {
            ["true α (perturbed)", "true α (nominal)"]
        } else {
            ["true α (payload)", "true α (no payload)"]
        }
    }
    fn events(&self, runs: &[&RunResult], (t0, t1): (f64, f64)) -> Vec<Event> {
        let mut out: Vec<Event> = Vec::new();
        if runs.iter().any(|r| r.disturbance) {
            out.push(Event {
                t: self.disturbance.start,
                label: "disturbance on",
            });
        }
        if runs.iter().any(|r| r.perturbation) {
            let t = self.perturbation.start;
            if !out.iter().any(|e| (e.t - t).abs() <= 1e-9 * t.abs().max(1.0)) {
                let label = if out.is_empty() {
                    "disturbance on"
                } else {
                    "perturbation on"
                };
                out.push(Event { t, label });
            }
        }
        if let Some(t) = runs
            .iter()
            .any(|r| r.payload)
            .then(|| first_start(&self.payloads))
            .flatten()
        {
            if !out.iter().any(|e| (e.t - t).abs() <= 1e-9 * t.abs().max(1.0)) {
                out.push(Event { t, label: "payload on" });
            }
        }
        out.retain(|e| e.t.is_finite() && e.t >= t0 && e.t <= t1);
        out
    }
    fn switch_on(&self, r: &RunResult) -> Option<(f64, &'static str)> {
        if r.payload && !r.disturbance && !r.perturbation {
            return first_start(&self.payloads).map(|t| (t, "payload on"));
        }
        if r.disturbance {
            Some(self.disturbance.start)
        } else if r.perturbation {
            Some(self.perturbation.start)
        } else {
            None
        }
        .filter(|t| t.is_finite())
        .map(|t| (t, "disturbance on"))
    }
    fn base(&self) -> (&BaseReference, (f64, f64)) {
        (&self.reference.base, (self.initial.q[0], self.initial.q[1]))
    }
    fn reason(&self, reason: &DivergenceReason) -> String {
        reason.to_string()
    }
}

/// When the first of `payloads` is attached.
fn first_start(payloads: &[passim::study::Payload]) -> Option<f64> {
    payloads.iter().map(|p| p.start).reduce(f64::min)
}

/// When the first payload of `sc` is attached.
fn payload_at(sc: &UrdfScenario) -> Option<f64> {
    first_start(&sc.file.payloads)
}

/// Whether coordinate `i` of `sc`'s robot is a prismatic joint (in m and N).
fn prismatic(sc: &UrdfScenario, i: usize) -> bool {
    crate::study::prismatic(sc, &sc.robot.coordinates()[i])
}

impl FigureStudy for UrdfScenario {
    type Run = RunResult<DynRecord>;
    fn horizon(&self) -> f64 {
        self.file.simulation.horizon
    }
    fn coordinates(&self) -> usize {
        self.robot.n()
    }
    /// Panels titled by joint name; prismatic joints in m and N.
    fn label(&self, kind: FigureKind, i: usize) -> (String, &'static str) {
        let name = &self.robot.coordinates()[i];
        let p = prismatic(self, i);
        match kind {
            FigureKind::Tracking if i < 2 => (format!("{name} rate"), "rate [rad/s]"),
            FigureKind::Tracking => (name.clone(), if p { "position [m]" } else { "angle [rad]" }),
            FigureKind::LogErrors => (
                name.clone(),
                if p { "|error| [m] (log)" } else { "|error| [rad] (log)" },
            ),
            FigureKind::Errors => (name.clone(), if p { "error [m]" } else { "error [rad]" }),
            FigureKind::DisturbanceEstimate => (
                format!("{name}: τ̂_p and τ_d"),
                if p { "force [N]" } else { "torque [N·m]" },
            ),
            _ => (name.clone(), if p { "force [N]" } else { "torque [N·m]" }),
        }
    }
    fn torque_unit(&self, i: usize) -> &'static str {
        if prismatic(self, i) {
            "N"
        } else {
            "N·m"
        }
    }
    fn effort_limit(&self, i: usize) -> Option<f64> {
        Some(self.robot.limits()[i].effort).filter(|l| *l > 0.0)
    }
    /// The parameters some run of `runs` adapts (APBC with `Γ_α > 0`), by name.
    fn parameters(&self, runs: &[&RunResult<DynRecord>]) -> Vec<(usize, String, &'static str)> {
        let mut adapted: Vec<usize> = Vec::new();
        for r in runs {
            if let Some(c) = self.run_index(&r.name).map(|i| &self.controllers[i]) {
                adapted.extend(c.adapted_parameters());
            }
        }
        adapted.sort_unstable();
        adapted.dedup();
        let names = self.robot.parameter_names();
        adapted
            .into_iter()
            .map(|k| {
                // Names `link.p` ([`passim::UrdfRobot::parameter_names`]).
                let unit = match names[k].rsplit('.').next() {
                    Some("m") => "mass [kg]",
                    Some(p) if p.starts_with("mc") => "first moment [kg·m]",
                    _ => "inertia [kg·m²]",
                };
                (k, names[k].clone(), unit)
            })
            .collect()
    }
    fn truth_labels(&self) -> [&'static str; 2] {
        ["true α (payload)", "true α (no payload)"]
    }
    /// The payload's and the disturbance's switch-on, one marker where they coincide.
    fn events(&self, runs: &[&RunResult<DynRecord>], (t0, t1): (f64, f64)) -> Vec<Event> {
        let payload = runs.iter().any(|r| r.payload).then(|| payload_at(self)).flatten();
        let disturbance = runs
            .iter()
            .any(|r| r.disturbance)
            .then_some(self.file.disturbance.start);
        let events = match (payload, disturbance) {
            (Some(p), Some(d)) if (p - d).abs() <= 1e-9 * p.abs().max(1.0) => vec![(p, "payload, disturbance on")],
            (p, d) => [(p, "payload on"), (d, "disturbance on")]
                .into_iter()
                .filter_map(|(t, label)| Some((t?, label)))
                .collect(),
        };
        events
            .into_iter()
            .map(|(t, label)| Event { t, label })
            .filter(|e| e.t.is_finite() && e.t >= t0 && e.t <= t1)
            .collect()
    }
    fn switch_on(&self, r: &RunResult<DynRecord>) -> Option<(f64, &'static str)> {
        if r.payload {
            payload_at(self).map(|t| (t, "payload on"))
        } else if r.disturbance {
            Some((self.file.disturbance.start, "disturbance on"))
        } else {
            None
        }
    }
    fn base(&self) -> (&BaseReference, (f64, f64)) {
        let [x0, y0, _] = self.file.initial.base;
        (&self.reference.base, (x0, y0))
    }
    fn reason(&self, reason: &DivergenceReason) -> String {
        reason.describe(self.robot.coordinates())
    }
}
