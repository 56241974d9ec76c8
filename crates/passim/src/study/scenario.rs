//! Scenario files (TOML): one file describes a whole study.
//!
//! Every number of a study lives here: model and parameters, initial state,
//! reference, disturbances, perturbations, horizon, integrator, output rate, metric
//! windows, figures and the list of named runs. Unknown keys are errors. Every table and
//! key, with its type, unit, default and allowed range, is in `docs/scenario.md`;
//! `scenarios/paper.toml` is a complete, commented example. Where a field's name differs
//! from its TOML key (`runs` is the array of tables `[[run]]`), its doc names the key.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use crate::sim::integrate::Dopri5Settings;
use crate::study::realism::{self, ActuatorSection, FrictionSection, SensorSection, Used};
use crate::{
    AnyController, Controller, InitialState, Method, MobileManipulator, ModelKind, ParameterPerturbation, Parameters,
    Plant, Reference, SimulationSettings, TorqueDisturbance, Window,
};

/// Errors of the scenario layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file is not valid TOML or does not match the schema (the parser's message
    /// carries line, column and key).
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A list with the wrong number of entries.
    #[error("{file}: `{key}` has {entries} entries; {needed_by} needs {needed} (one per {per})")]
    Length {
        /// The file.
        file: String,
        /// Dotted key path.
        key: String,
        /// How many entries it has.
        entries: usize,
        /// How many are needed.
        needed: usize,
        /// What needs that many, e.g. "model `rigid`".
        needed_by: String,
        /// What each entry is for, e.g. "parameter: m_p, m_1, m_2, I_p, I_1, I_2, I_2a".
        per: String,
    },
    /// A value outside its allowed range.
    #[error("{file}: `{key}` = {value} is not allowed: expected {allowed}")]
    Invalid {
        /// The file.
        file: String,
        /// Dotted key path.
        key: String,
        /// The value, as text.
        value: String,
        /// The allowed range.
        allowed: String,
    },
}

/// `[model]`: which model and its nominal parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// `paper` or `rigid`.
    pub name: ModelKind,
    /// Nominal parameters (known to the controllers; the plant's before perturbation).
    #[serde(default)]
    pub params: Parameters,
}

/// `[plant]`: how the true plant differs from the nominal model the controllers know.
/// Each entry multiplies the nominal value of that entry of `α` (1 = exact knowledge).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantSection {
    /// Factor on `m_p`.
    pub m_p: f64,
    /// Factor on `m_1`.
    pub m_1: f64,
    /// Factor on `m_2`.
    pub m_2: f64,
    /// Factor on `I_p` (TOML key `I_p`).
    #[serde(rename = "I_p")]
    pub i_p: f64,
    /// Factor on `I_1` (TOML key `I_1`).
    #[serde(rename = "I_1")]
    pub i_1: f64,
    /// Factor on `I_2` (TOML key `I_2`).
    #[serde(rename = "I_2")]
    pub i_2: f64,
    /// Factor on `I_2a` (TOML key `I_2a`).
    #[serde(rename = "I_2a")]
    pub i_2a: f64,
}

impl Default for PlantSection {
    fn default() -> Self {
        Self {
            m_p: 1.0,
            m_1: 1.0,
            m_2: 1.0,
            i_p: 1.0,
            i_1: 1.0,
            i_2: 1.0,
            i_2a: 1.0,
        }
    }
}

impl PlantSection {
    /// The factors in the order of `α`.
    pub fn factors(&self) -> crate::Alpha {
        crate::Alpha::from([self.m_p, self.m_1, self.m_2, self.i_p, self.i_1, self.i_2, self.i_2a])
    }
}

/// `[initial]`: the initial state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSection {
    /// `q(0) = [x, y, θ, θ1, θ2]`.
    pub q: [f64; 5],
    /// `[θr(0), θl(0)]`.
    #[serde(default)]
    pub wheels: [f64; 2],
    /// `v(0) = [ωr, ωl, ω1, ω2]` (by coordinate name: `theta_r`, …).
    #[serde(default, deserialize_with = "crate::study::paper_names::per_coordinate")]
    pub v: [f64; 4],
}

/// Integrator names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum IntegratorName {
    /// `"rk4"`: fixed-step RK4.
    #[default]
    Rk4,
    /// `"dopri5"`: adaptive Dormand–Prince 5(4).
    Dopri5,
}

/// `[simulation]`: horizon, integration and output.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSection {
    /// Final time (s).
    pub horizon: f64,
    /// RK4 step (s).
    pub step: f64,
    /// Time between output rows (s).
    pub output_interval: f64,
    /// `rk4` or `dopri5`.
    #[serde(default)]
    pub integrator: IntegratorName,
    /// Relative tolerance of `dopri5`.
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    /// Absolute tolerance of `dopri5`.
    #[serde(default = "default_atol")]
    pub atol: f64,
    /// Zero-order-hold period of the controllers (s); 0 = continuous time.
    #[serde(default)]
    pub sample_period: f64,
    /// A run counts as diverged when one of its rates `ωr, ωl, ω1, ω2` (rad/s) or
    /// tracking errors `e = η − η_d` (rad) exceeds this magnitude. Quantities that grow
    /// by design are not bounded: wheel angles, base position `x, y` and heading, and
    /// the arm angles themselves (their references may ramp). See [`crate::Bounded`].
    #[serde(default = "default_bound")]
    pub divergence_bound: f64,
}

fn default_rtol() -> f64 {
    1e-9
}
fn default_atol() -> f64 {
    1e-12
}
fn default_bound() -> f64 {
    1e6
}

/// `[metrics]`: the windows of the error statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MetricsSection {
    /// Windows, e.g. `[0,10)`, `[5,10)`, `[15,30]`; each within `[0, horizon]` (a window
    /// past the end of the run would hold no data under its label, and is refused).
    pub windows: Vec<Window>,
}

/// What a figure shows. Every kind takes one or more runs; each run is drawn in its
/// controller's colour, with long dashes when it is disturbed or perturbed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FigureKind {
    /// Wheel rates `ω_R, ω_L` and joint angles `θ1, θ2` against their references (2×2
    /// panels, one line per run). The wheel angles themselves are near-straight ramps, so
    /// their rates are shown instead.
    Tracking,
    /// Tracking errors `e = η − η_d` on a linear scale (2×2 panels, one line per run).
    Errors,
    /// `|e|` on a logarithmic scale, which tells small errors apart (2×2 panels).
    LogErrors,
    /// Control torques `τ` (2×2 panels, one line per run), with `−τ_d` for disturbed runs.
    Torques,
    /// Top view of the base's path against its reference.
    Path,
    /// Parameter estimates `α̂(t)` against the plant's true `α(t)`, one panel per
    /// parameter of the model (runs with `type = "apbc"` only).
    Alpha,
    /// Disturbance estimates `τ̂_p(t)` against the applied disturbance `τ_d(t)` (2×2
    /// panels; runs with `type = "apbc"` only).
    DisturbanceEstimate,
    /// The Lyapunov function `V(t)` on a logarithmic scale (runs with `type = "pbc"` or
    /// `"apbc"` only).
    Lyapunov,
    /// The network's weight norm `‖Ŵ‖_F(t)` on a logarithmic scale (runs with
    /// `type = "apbc-rbf"` or `"rbf"` only).
    RbfWeights,
}

impl FigureKind {
    /// The controller types (`type = …`) whose runs this figure can show; `None` for
    /// every type.
    pub fn controllers(self) -> Option<&'static [&'static str]> {
        match self {
            Self::Alpha | Self::DisturbanceEstimate => Some(&["apbc", "apbc-rbf"]),
            Self::Lyapunov => Some(&["pbc", "apbc"]),
            Self::RbfWeights => Some(&["apbc-rbf", "rbf"]),
            _ => None,
        }
    }
}

/// The extensions a figure file may have: SVG is written as drawn, PNG is the SVG
/// rasterised (anti-aliased).
pub const FIGURE_EXTENSIONS: [&str; 2] = [".png", ".svg"];

/// `[[figure]]`: one figure written by the study (see [`Scenario::figures_to_draw`] for
/// the figures of a scenario without any).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureSpec {
    /// File name inside the output directory, ending in `.png` or `.svg`.
    pub file: String,
    /// What it shows.
    pub kind: FigureKind,
    /// Runs shown, by name.
    pub runs: Vec<String>,
    /// Title.
    pub title: String,
    /// Optional time window `[t0, t1]` shown (s), within `[0, horizon]`; the whole
    /// horizon by default.
    #[serde(default)]
    pub time: Option<[f64; 2]>,
}

/// `[[run]]`: one named run of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Name; also the CSV file's stem.
    pub name: String,
    /// Apply `[disturbance]`.
    #[serde(default)]
    pub disturbance: bool,
    /// Apply `[perturbation]`.
    #[serde(default)]
    pub perturbation: bool,
    /// Attach every `[[payload]]`.
    #[serde(default, skip_serializing_if = "is_false")]
    pub payload: bool,
    /// Apply `[actuators]` (limits on the torque the plant receives).
    #[serde(default, skip_serializing_if = "is_false")]
    pub actuators: bool,
    /// Apply `[friction]` (in the plant, unknown to the controller).
    #[serde(default, skip_serializing_if = "is_false")]
    pub friction: bool,
    /// Apply `[sensors]` (the controller sees the measured state).
    #[serde(default, skip_serializing_if = "is_false")]
    pub sensors: bool,
    /// The controller and its gains (`type = "pid" | "pbc" | "apbc" | "computed-torque"`).
    pub controller: AnyController,
}

/// A whole study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name of the study.
    pub name: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// `[model]`: model and nominal parameters.
    pub model: ModelSection,
    /// True plant against the nominal model (factors on `α`, default 1).
    #[serde(default)]
    pub plant: PlantSection,
    /// Initial state.
    pub initial: InitialSection,
    /// Reference.
    pub reference: Reference,
    /// External torques (applied in runs with `disturbance = true`).
    #[serde(default)]
    pub disturbance: TorqueDisturbance,
    /// Parameter variation (applied in runs with `perturbation = true`).
    #[serde(default)]
    pub perturbation: ParameterPerturbation,
    /// Payloads (TOML `[[payload]]`, attached in runs with `payload = true`): on a link of
    /// [`crate::study::CLOSED_FORM_LINKS`], where the model's `α` expresses them
    /// ([`crate::study::Payload`]).
    #[serde(default, rename = "payload", skip_serializing_if = "Vec::is_empty")]
    pub payloads: Vec<crate::study::Payload>,
    /// Actuator limits (applied in runs with `actuators = true`).
    #[serde(default, skip_serializing_if = "is_default")]
    pub actuators: ActuatorSection,
    /// Friction (applied in runs with `friction = true`).
    #[serde(default, skip_serializing_if = "is_default")]
    pub friction: FrictionSection,
    /// Sensors (applied in runs with `sensors = true`).
    #[serde(default, skip_serializing_if = "is_default")]
    pub sensors: SensorSection,
    /// Integration and output.
    pub simulation: SimulationSection,
    /// Metric windows.
    #[serde(default)]
    pub metrics: MetricsSection,
    /// Figures: the array of tables `[[figure]]` (TOML key `figure`).
    #[serde(default, rename = "figure")]
    pub figures: Vec<FigureSpec>,
    /// Runs: the array of tables `[[run]]` (TOML key `run`).
    #[serde(rename = "run")]
    pub runs: Vec<RunSpec>,
    /// The claims the report checks.
    #[serde(default)]
    pub report: Option<crate::study::ReportSection>,
    /// `[task]`: the frame of the task-space controllers (`task-pbc`, `task-apbc`) and its
    /// reference in the world (`docs/task-space.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<crate::TaskSection>,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

/// A number for messages: plain, or in exponent form when it is very large or small.
pub(crate) fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// Checks `[[figure]]` entries against the scenario's runs (`(name, controller type)`) and
/// horizon: unique plain file names ending in `.png` or `.svg`, runs that exist and whose
/// controller the kind can show, a time range within the horizon. Shared by the paper's
/// and the URDF scenarios, and by a figure drawn on its own (Python's `Scenario.figure`);
/// `bad` makes the error of a key (`figure[i].runs`, …), its value and what is allowed.
///
/// # Errors
/// The first entry that breaks one of these rules, through `bad`.
pub fn check_figures(
    figures: &[FigureSpec],
    runs: &[(&str, &'static str)],
    horizon: f64,
    bad: &dyn Fn(&str, String, &str) -> ScenarioError,
) -> Result<(), ScenarioError> {
    let mut files = BTreeSet::new();
    for (i, f) in figures.iter().enumerate() {
        if !files.insert(f.file.clone()) {
            return Err(bad(
                &format!("figure[{i}].file"),
                format!("{:?}", f.file),
                "a file name used by one figure only",
            ));
        }
        let plain = f
            .file
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.');
        let known = FIGURE_EXTENSIONS
            .iter()
            .any(|e| f.file.len() > e.len() && f.file.to_ascii_lowercase().ends_with(e));
        if !(plain && known) {
            return Err(bad(
                &format!("figure[{i}].file"),
                format!("{:?}", f.file),
                "a plain file name ending in .png or .svg (PDF is not written: convert the .svg)",
            ));
        }
        if f.runs.is_empty() {
            return Err(bad(&format!("figure[{i}].runs"), "[]".into(), "at least one run name"));
        }
        for r in &f.runs {
            if !runs.iter().any(|(n, _)| n == r) {
                return Err(bad(
                    &format!("figure[{i}].runs"),
                    format!("{r:?}"),
                    "names of runs of this scenario",
                ));
            }
            let (Some(allowed), Some(&(_, ty))) = (f.kind.controllers(), runs.iter().find(|(n, _)| n == r)) else {
                continue;
            };
            if !allowed.contains(&ty) {
                return Err(bad(
                    &format!("figure[{i}].runs"),
                    format!("{r:?} (type = {ty:?})"),
                    &format!(
                        "runs whose controller has type = {} (kind = {:?} shows their internal state)",
                        allowed
                            .iter()
                            .map(|a| format!("{a:?}"))
                            .collect::<Vec<_>>()
                            .join(" or "),
                        f.kind.name(),
                    ),
                ));
            }
        }
        if let Some([a, b]) = f.time {
            if !(a.is_finite() && b.is_finite() && a < b) {
                return Err(bad(
                    &format!("figure[{i}].time"),
                    format!("[{a}, {b}]"),
                    "[t0, t1] with t0 < t1",
                ));
            }
            if a < 0.0 || b > horizon {
                return Err(bad(
                    &format!("figure[{i}].time"),
                    format!("[{a}, {b}]"),
                    &format!("[t0, t1] within [0, simulation.horizon = {}] s", num(horizon)),
                ));
            }
        }
    }
    Ok(())
}

impl FigureKind {
    /// Every kind, in the order of the docs.
    pub const ALL: [FigureKind; 9] = [
        FigureKind::Tracking,
        FigureKind::Errors,
        FigureKind::LogErrors,
        FigureKind::Torques,
        FigureKind::Path,
        FigureKind::Alpha,
        FigureKind::DisturbanceEstimate,
        FigureKind::Lyapunov,
        FigureKind::RbfWeights,
    ];

    /// The TOML spelling (`kind = "…"`).
    pub fn name(self) -> &'static str {
        match self {
            FigureKind::Tracking => "tracking",
            FigureKind::Errors => "errors",
            FigureKind::LogErrors => "log-errors",
            FigureKind::Torques => "torques",
            FigureKind::Path => "path",
            FigureKind::Alpha => "alpha",
            FigureKind::DisturbanceEstimate => "disturbance-estimate",
            FigureKind::Lyapunov => "lyapunov",
            FigureKind::RbfWeights => "rbf-weights",
        }
    }

    /// The kind spelt `name` in TOML (`"log-errors"`, …).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// True when `a` is an integer multiple of `b` (to rounding).
pub(crate) fn is_multiple(a: f64, b: f64) -> bool {
    let k = (a / b).round();
    k >= 1.0 && ((a - k * b).abs() <= 1e-9 * a.abs().max(b))
}

/// Most output rows per run: every row of every run is kept in memory until the
/// study is written.
const MAX_OUTPUT_ROWS: f64 = 1e6;

/// One line for a TOML or schema error: position, the dotted key where the parser
/// stopped (when the document is syntactically valid), and the parser's message.
pub(crate) fn parse_message(text: &str, e: &toml::de::Error) -> String {
    let mut message = e
        .message()
        .trim()
        .replace('\n', " ")
        .replace("expected f64", "expected a number")
        .replace("expected u64", "expected a non-negative integer")
        .replace("expected usize", "expected a non-negative integer");
    let Some(span) = e.span() else {
        return message;
    };
    let start = span.start.min(text.len());
    let before = text.get(..start).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    let mut key = spanned_key(text, &span, &message);
    // "missing field `x`" points at the table that lacks it.
    if let Some(field) = message
        .strip_prefix("missing field `")
        .and_then(|m| m.split('`').next())
    {
        key = Some(match key {
            Some(k) if !k.is_empty() => format!("{k}.{field}"),
            _ => field.to_string(),
        });
    }
    let key = key.filter(|k| !k.is_empty());
    if let Some(m) = length_message(&message, key.as_deref()) {
        if let Some(key) = &key {
            return format!("line {line}, column {column}: `{key}` {m}");
        }
        message = m;
    }
    match key {
        // A key missing at the top level: the parser points at the start of the file.
        Some(key) if span.is_empty() && span.start == 0 => format!("`{key}`: {message}"),
        Some(key) => format!("line {line}, column {column}: `{key}`: {message}"),
        None => {
            let src = text.lines().nth(line - 1).unwrap_or("").trim();
            let src: String = src.chars().take(60).collect();
            if src.is_empty() {
                format!("line {line}, column {column}: {message}")
            } else {
                format!("line {line}, column {column}: {message} (at `{src}`)")
            }
        }
    }
}

/// serde's "invalid length 3, expected an array of length 4" as "has 3 entries; expected
/// 4", with what each entry is for when `key` tells.
fn length_message(message: &str, key: Option<&str>) -> Option<String> {
    let rest = message.strip_prefix("invalid length ")?;
    let (entries, rest) = rest.split_once(", expected ")?;
    let entries: usize = entries.parse().ok()?;
    let needed: usize = rest
        .split(|c: char| !c.is_ascii_digit())
        .find(|s| !s.is_empty())?
        .parse()
        .ok()?;
    let per = key.and_then(|k| match k {
        "initial.q" => Some("coordinate: x, y, θ, θ1, θ2"),
        "initial.v" => Some("rate: ωr, ωl, ω1, ω2"),
        "initial.wheels" => Some("wheel: θr, θl"),
        _ if needed == 4 && k.contains(".controller.") => Some("coordinate: θr, θl, θ1, θ2"),
        _ => None,
    });
    Some(match per {
        Some(per) => format!("has {entries} entries; expected {needed} (one per {per})"),
        None => format!("has {entries} entries; expected {needed}"),
    })
}

/// The dotted key path (`run[2].controller.kp`) of the narrowest key or value whose
/// span holds `span`, if `text` is syntactically valid TOML; within it, the one leaf
/// `message` names, when there is exactly one.
fn spanned_key(text: &str, span: &std::ops::Range<usize>, message: &str) -> Option<String> {
    use toml::de::{DeTable, DeValue};
    fn visit(
        v: &DeValue<'_>,
        path: &str,
        span: &std::ops::Range<usize>,
        best: &mut Option<(usize, String)>,
        depth: usize,
    ) {
        if depth > 64 {
            return;
        }
        fn consider(
            s: std::ops::Range<usize>,
            p: &str,
            span: &std::ops::Range<usize>,
            best: &mut Option<(usize, String)>,
        ) {
            if s.start <= span.start && span.end <= s.end && best.as_ref().is_none_or(|(len, _)| s.len() <= *len) {
                *best = Some((s.len(), p.to_string()));
            }
        }
        match v {
            DeValue::Table(t) => {
                for (k, val) in t.iter() {
                    let p = if path.is_empty() {
                        k.get_ref().to_string()
                    } else {
                        format!("{path}.{}", k.get_ref())
                    };
                    consider(k.span(), &p, span, best);
                    consider(val.span(), &p, span, best);
                    visit(val.get_ref(), &p, span, best, depth + 1);
                }
            }
            DeValue::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    let p = format!("{path}[{i}]");
                    consider(e.span(), &p, span, best);
                    visit(e.get_ref(), &p, span, best, depth + 1);
                }
            }
            _ => {}
        }
    }
    /// The unique leaf under `v` that `message` is about (a serde message about an
    /// internally tagged enum, such as a controller, only points at the whole table).
    fn refine(v: &DeValue<'_>, path: &str, message: &str, found: &mut Vec<String>, depth: usize) {
        if depth > 64 {
            return;
        }
        let length = message
            .strip_prefix("invalid length ")
            .and_then(|m| m.split(|c: char| !c.is_ascii_digit()).next())
            .and_then(|n| n.parse::<usize>().ok());
        let unknown = message
            .strip_prefix("unknown field `")
            .or_else(|| message.strip_prefix("unknown variant `"))
            .and_then(|m| m.split('`').next());
        // A table by coordinate that leaves one out (`crate::study::paper_names`).
        let missing = message
            .strip_prefix("missing coordinate `")
            .and_then(|m| m.split('`').next());
        let children: Vec<(String, &DeValue<'_>)> = match v {
            DeValue::Table(t) => t
                .iter()
                .map(|(k, val)| (format!("{path}.{}", k.get_ref()), val.get_ref()))
                .collect(),
            DeValue::Array(a) => a
                .iter()
                .enumerate()
                .map(|(i, e)| (format!("{path}[{i}]"), e.get_ref()))
                .collect(),
            _ => Vec::new(),
        };
        for (p, c) in children {
            let hit = match c {
                DeValue::Array(a) => length == Some(a.len()),
                DeValue::String(s) => {
                    message.starts_with(&format!("invalid type: string {:?}", s.as_ref()))
                        || unknown == Some(s.as_ref())
                }
                DeValue::Integer(i) => message.starts_with(&format!("invalid type: integer `{}`", i.as_str())),
                DeValue::Boolean(b) => message.starts_with(&format!("invalid type: boolean `{b}`")),
                DeValue::Table(t) => missing.is_some_and(|m| {
                    let names = crate::table::COORDINATES;
                    t.get(m).is_none() && t.get("*").is_none() && names.iter().any(|n| t.get(*n).is_some())
                }),
                _ => false,
            } || (unknown.is_some() && p.rsplit('.').next() == unknown);
            if hit {
                found.push(p.clone());
            }
            refine(c, &p, message, found, depth + 1);
        }
    }
    fn lookup<'a, 'i>(v: &'a DeValue<'i>, path: &str) -> Option<&'a DeValue<'i>> {
        let mut cur = v;
        for part in path.split('.') {
            let (name, rest) = part.split_once('[').unwrap_or((part, ""));
            if !name.is_empty() {
                cur = cur.as_table()?.get(name)?.get_ref();
            }
            for idx in rest.split('[').filter(|s| !s.is_empty()) {
                let i: usize = idx.trim_end_matches(']').parse().ok()?;
                cur = cur.as_array()?.get(i)?.get_ref();
            }
        }
        Some(cur)
    }
    let doc = DeValue::Table(DeTable::parse(text).ok()?.into_inner());
    let mut best = None;
    visit(&doc, "", span, &mut best, 0);
    let (_, path) = best?;
    let mut found = Vec::new();
    if let Some(node) = lookup(&doc, &path) {
        refine(node, &path, message, &mut found, 0);
    }
    Some(match found.as_slice() {
        [one] => one.clone(),
        _ => path,
    })
}

impl Scenario {
    /// Parses and validates a scenario; `file` names the source in messages.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, ScenarioError> {
        let mut sc: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: file.to_string(),
            message: parse_message(text, &e),
        })?;
        // `Γ_α` and the `robust` bounds by parameter name need the model's parameters.
        crate::study::paper_names::resolve_parameter_names(&mut sc, text, file)?;
        sc.validate(file)?;
        // The task-space controllers carry the scenario's `[task]` into the general loop.
        let task = sc.task.clone();
        for r in &mut sc.runs {
            match &mut r.controller {
                AnyController::TaskPbc(c) => c.task.clone_from(&task),
                AnyController::TaskApbc(c) => c.task.clone_from(&task),
                _ => {}
            }
        }
        Ok(sc)
    }

    /// Serializes back to TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Checks every value against its allowed range.
    pub fn validate(&self, file: &str) -> Result<(), ScenarioError> {
        let bad = |key: &str, value: String, allowed: &str| ScenarioError::Invalid {
            file: file.to_string(),
            key: key.to_string(),
            value,
            allowed: allowed.to_string(),
        };
        let finite = |key: String, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(bad(&key, num(v), "a finite number"))
            }
        };
        if let Err(crate::ModelError::InvalidParameter { name, value, allowed }) = self.model.params.validate() {
            return Err(bad(&format!("model.params.{name}"), num(value), allowed));
        }
        for (k, f) in self.plant.factors().iter().enumerate() {
            if !(f.is_finite() && *f > 0.0) {
                return Err(bad(
                    &format!("plant.{}", crate::ALPHA_NAMES[k]),
                    num(*f),
                    "a finite factor > 0",
                ));
            }
        }
        for (i, v) in self.initial.q.iter().enumerate() {
            finite(format!("initial.q[{i}]"), *v)?;
        }
        for (i, v) in self.initial.wheels.iter().enumerate() {
            finite(format!("initial.wheels[{i}]"), *v)?;
        }
        for (i, v) in self.initial.v.iter().enumerate() {
            finite(format!("initial.v[{i}]"), *v)?;
        }
        let b = &self.reference.base;
        finite("reference.base.speed".into(), b.speed)?;
        finite("reference.base.yaw_rate".into(), b.yaw_rate)?;
        finite("reference.base.heading0".into(), b.heading0)?;
        for (name, sig) in [
            ("theta_1", &self.reference.theta_1),
            ("theta_2", &self.reference.theta_2),
        ] {
            for (k, v) in sig.numbers() {
                finite(format!("reference.{name}.{k}"), v)?;
            }
        }
        let sim = &self.simulation;
        let pos = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(key, num(v), "a finite number > 0"))
            }
        };
        pos("simulation.horizon", sim.horizon)?;
        pos("simulation.step", sim.step)?;
        pos("simulation.output_interval", sim.output_interval)?;
        pos("simulation.divergence_bound", sim.divergence_bound)?;
        if sim.step > sim.horizon {
            return Err(bad(
                "simulation.step",
                num(sim.step),
                &format!("at most the horizon {}", sim.horizon),
            ));
        }
        if sim.horizon / sim.step > 1e9 {
            return Err(bad(
                "simulation.step",
                num(sim.step),
                &format!("at least horizon / 1e9 = {:e} s", sim.horizon / 1e9),
            ));
        }
        if sim.horizon / sim.output_interval > MAX_OUTPUT_ROWS {
            return Err(bad(
                "simulation.output_interval",
                num(sim.output_interval),
                &format!(
                    "at least horizon / {MAX_OUTPUT_ROWS:e} = {:e} s (at most {MAX_OUTPUT_ROWS:e} output rows per run)",
                    sim.horizon / MAX_OUTPUT_ROWS
                ),
            ));
        }
        if sim.output_interval < sim.step * (1.0 - 1e-9) {
            return Err(bad(
                "simulation.output_interval",
                num(sim.output_interval),
                &format!("at least the step {} s", sim.step),
            ));
        }
        if sim.integrator == IntegratorName::Rk4 && !is_multiple(sim.output_interval, sim.step) {
            return Err(bad(
                "simulation.output_interval",
                num(sim.output_interval),
                &format!("an integer multiple of the step {} s", sim.step),
            ));
        }
        if !(sim.sample_period.is_finite() && sim.sample_period >= 0.0) {
            return Err(bad(
                "simulation.sample_period",
                num(sim.sample_period),
                "0 (continuous) or a multiple of the step",
            ));
        }
        if sim.sample_period > 0.0 {
            if sim.integrator != IntegratorName::Rk4 {
                return Err(bad(
                    "simulation.sample_period",
                    num(sim.sample_period),
                    "0 with integrator = \"dopri5\" (sampled-data control needs rk4)",
                ));
            }
            if !is_multiple(sim.sample_period, sim.step) {
                return Err(bad(
                    "simulation.sample_period",
                    num(sim.sample_period),
                    &format!("an integer multiple of the step {} s", sim.step),
                ));
            }
        }
        if sim.integrator == IntegratorName::Dopri5 {
            pos("simulation.rtol", sim.rtol)?;
            pos("simulation.atol", sim.atol)?;
        }
        let with_payload = self.runs.iter().any(|r| r.payload);
        if with_payload && self.payloads.is_empty() {
            return Err(bad(
                "run.payload",
                "true".into(),
                "false, or at least one [[payload]] to attach",
            ));
        }
        let geometry = self.model.params.geometry();
        for (i, p) in self.payloads.iter().enumerate() {
            crate::study::payload::closed_form_step(file, i, p, self.model.name, &geometry)?;
        }
        let payloads = self
            .payloads
            .iter()
            .enumerate()
            .map(|(i, p)| (format!("payload[{i}]"), p.start, Vec::new()));
        for (sec, start, chans) in [
            (
                "disturbance".to_string(),
                self.disturbance.start,
                self.disturbance.channels().to_vec(),
            ),
            (
                "perturbation".to_string(),
                self.perturbation.start,
                self.perturbation.channels().to_vec(),
            ),
        ]
        .into_iter()
        .chain(payloads)
        {
            let sec = sec.as_str();
            if !(start.is_finite() && start >= 0.0) {
                return Err(bad(&format!("{sec}.start"), num(start), "a finite number >= 0"));
            }
            // An input that switches on at or after the horizon never acts: the runs
            // that apply it would be labelled with an input they never saw.
            let applied = self.runs.iter().any(|r| match sec {
                "disturbance" => r.disturbance,
                "perturbation" => r.perturbation,
                _ => r.payload,
            });
            if applied && start >= sim.horizon {
                return Err(bad(
                    &format!("{sec}.start"),
                    num(start),
                    &format!(
                        "a time before simulation.horizon = {} s (runs with {} = true apply it from then on)",
                        num(sim.horizon),
                        sec.split('[').next().unwrap_or(sec)
                    ),
                ));
            }
            if sim.integrator == IntegratorName::Rk4 && start > 0.0 && !is_multiple(start, sim.step) {
                return Err(bad(
                    &format!("{sec}.start"),
                    num(start),
                    &format!(
                        "a multiple of the step {} s, so that a step ends where the input switches on",
                        sim.step
                    ),
                ));
            }
            for (name, hs) in chans {
                for (i, h) in hs.iter().enumerate() {
                    finite(format!("{sec}.{name}[{i}].amplitude"), h.amplitude)?;
                    finite(format!("{sec}.{name}[{i}].frequency"), h.frequency)?;
                    finite(format!("{sec}.{name}[{i}].phase"), h.phase)?;
                }
            }
        }
        if !(self.disturbance.scale.is_finite() && self.disturbance.scale >= 0.0) {
            return Err(bad(
                "disturbance.scale",
                num(self.disturbance.scale),
                "a finite number >= 0",
            ));
        }
        // The bounded quantities (rates and tracking errors, see `Bounded`) must start
        // inside the divergence bound, or every run "diverges" in its first step. The
        // wheel references start at 0, the arm references at their value at t = 0.
        let bound = sim.divergence_bound;
        let within = |key: String, v: f64, what: &str, offset: f64| {
            if (v - offset).abs() <= bound {
                Ok(())
            } else {
                Err(bad(
                    &key,
                    num(v),
                    &format!("|{what}| <= simulation.divergence_bound = {bound:e}"),
                ))
            }
        };
        for (i, v) in self.initial.wheels.iter().enumerate() {
            let what = format!("initial.wheels[{i}] − its reference 0 at t = 0");
            within(format!("initial.wheels[{i}]"), *v, &what, 0.0)?;
        }
        for (i, (name, sig)) in [
            (3, ("theta_1", &self.reference.theta_1)),
            (4, ("theta_2", &self.reference.theta_2)),
        ] {
            let what = format!("initial.q[{i}] − reference.{name} at t = 0");
            within(format!("initial.q[{i}]"), self.initial.q[i], &what, sig.value(0.0))?;
        }
        for (i, v) in self.initial.v.iter().enumerate() {
            within(format!("initial.v[{i}]"), *v, &format!("initial.v[{i}]"), 0.0)?;
        }
        // Both the model the controllers know and the true plant need a positive
        // definite, well-conditioned reduced inertia matrix at the initial state.
        let robot = self.robot();
        let q0 = crate::Vector5::from(self.initial.q);
        let v0 = crate::Vector4::from(self.initial.v);
        let nominal = self.model.params.alpha();
        for (key, alpha) in [
            ("model.params", nominal),
            ("plant", nominal.component_mul(&self.plant.factors())),
        ] {
            let (d, _) = robot.mass_and_bias(&crate::ArmTrig::of(&q0), &v0, &alpha);
            if let Err(e) = crate::solve_spd(&d, &crate::Vector4::zeros()) {
                let rcond = match e {
                    crate::ModelError::SingularInertia { rcond } => rcond,
                    _ => f64::NAN,
                };
                return Err(bad(
                    key,
                    format!("D(initial.q) with reciprocal condition {rcond:e}"),
                    &format!(
                        "parameters for which the reduced inertia matrix D at initial.q is positive definite, \
                         reciprocal condition >= {:e}",
                        crate::MIN_PIVOT_RATIO
                    ),
                ));
            }
        }
        let mut names = BTreeSet::new();
        for (i, w) in self.metrics.windows.iter().enumerate() {
            finite(format!("metrics.windows[{i}].start"), w.start)?;
            finite(format!("metrics.windows[{i}].end"), w.end)?;
            if w.end <= w.start {
                return Err(bad(
                    &format!("metrics.windows[{i}].end"),
                    num(w.end),
                    &format!("greater than its start {}", w.start),
                ));
            }
            // A window reaching past the run would be labelled with times it holds no
            // data for.
            if !(0.0..sim.horizon).contains(&w.start) {
                return Err(bad(
                    &format!("metrics.windows[{i}].start"),
                    num(w.start),
                    &format!(">= 0 and before simulation.horizon = {} s", num(sim.horizon)),
                ));
            }
            if w.end > sim.horizon {
                return Err(bad(
                    &format!("metrics.windows[{i}].end"),
                    num(w.end),
                    &format!("at most simulation.horizon = {} s", num(sim.horizon)),
                ));
            }
            if w.name.is_empty() || !names.insert(w.name.clone()) {
                return Err(bad(
                    &format!("metrics.windows[{i}].name"),
                    format!("{:?}", w.name),
                    "a non-empty name used once",
                ));
            }
        }
        let harmonics = self.reference.theta_1.harmonics.len()
            + self.reference.theta_2.harmonics.len()
            + self.disturbance.channels().iter().map(|c| c.1.len()).sum::<usize>()
            + self.perturbation.channels().iter().map(|c| c.1.len()).sum::<usize>();
        if harmonics > crate::MAX_HARMONICS {
            return Err(bad(
                "reference, disturbance, perturbation",
                format!("{harmonics} harmonics"),
                &format!("at most {} harmonics in all", crate::MAX_HARMONICS),
            ));
        }
        if self.runs.is_empty() {
            return Err(bad("run", "[]".into(), "at least one [[run]]"));
        }
        let n_alpha = self.model.name.n_alpha();
        let mut run_names = BTreeSet::new();
        for (i, r) in self.runs.iter().enumerate() {
            let ok_name = !r.name.is_empty()
                && r.name.len() <= 64
                && r.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
                && !r.name.starts_with('.');
            if !ok_name {
                return Err(bad(
                    &format!("run[{i}].name"),
                    format!("{:?}", r.name),
                    "1–64 characters from A–Z a–z 0–9 - _ . (not starting with .)",
                ));
            }
            if !run_names.insert(r.name.clone()) {
                return Err(bad(
                    &format!("run[{i}].name"),
                    format!("{:?}", r.name),
                    "a name used by one run only",
                ));
            }
            if r.name == "summary" || r.name == "report" {
                return Err(bad(
                    &format!("run[{i}].name"),
                    format!("{:?}", r.name),
                    "a name other than summary and report",
                ));
            }
            match r.controller.validate(n_alpha) {
                Ok(()) => {}
                Err(crate::GainError::OutOfRange { key, value, allowed }) => {
                    return Err(bad(&format!("run[{i}].controller.{key}"), num(value), allowed));
                }
                Err(crate::GainError::Length { key, entries, needed }) => {
                    return Err(ScenarioError::Length {
                        file: file.to_string(),
                        key: format!("run[{i}].controller.{key}"),
                        entries,
                        needed,
                        needed_by: format!("model `{}`", self.model.name.name()),
                        per: format!(
                            "parameter: {}",
                            crate::ALPHA_NAMES[..needed.min(crate::N_ALPHA)].join(", ")
                        ),
                    });
                }
            }
        }
        // Robust adaptation and the realism sections.
        for (i, r) in self.runs.iter().enumerate() {
            if let Some(net) = r.controller.network() {
                let names: Vec<String> = crate::table::COORDINATES.map(String::from).to_vec();
                if let Err(e) = net.validate(&names, sim.divergence_bound) {
                    let (key, value, allowed) = e.parts();
                    return Err(bad(&format!("run[{i}].controller.network.{key}"), value, &allowed));
                }
            }
            let robust = match &r.controller {
                AnyController::Apbc(c) => &c.robust,
                AnyController::ApbcRbf(c) => &c.robust,
                AnyController::TaskApbc(c) => &c.robust,
                _ => continue,
            };
            let Some(robust) = robust else { continue };
            let alpha0 = self.model.params.alpha();
            let key = |k: &str| format!("run[{i}].controller.robust.{k}");
            match robust.validate(&alpha0.as_slice()[..n_alpha], sim.divergence_bound) {
                Ok(()) => {}
                Err(crate::RobustError::OutOfRange { key: k, value, allowed }) => {
                    return Err(bad(&key(&k), num(value), &allowed));
                }
                Err(crate::RobustError::Length {
                    key: k,
                    entries,
                    needed,
                }) => {
                    return Err(ScenarioError::Length {
                        file: file.to_string(),
                        key: key(&k),
                        entries,
                        needed,
                        needed_by: format!("model `{}`", self.model.name.name()),
                        per: format!(
                            "parameter: {}",
                            crate::ALPHA_NAMES[..needed.min(crate::N_ALPHA)].join(", ")
                        ),
                    });
                }
            }
        }
        self.realism(
            file,
            Used {
                actuators: self.runs.iter().any(|r| r.actuators),
                friction: self.runs.iter().any(|r| r.friction),
                sensors: self.runs.iter().any(|r| r.sensors),
            },
        )?;
        if let Some(rep) = &self.report {
            let runs: Vec<String> = self.runs.iter().map(|r| r.name.clone()).collect();
            let windows: Vec<String> = self.metrics.windows.iter().map(|w| w.name.clone()).collect();
            rep.validate(&runs, &windows, &bad)?;
        }
        let runs: Vec<(&str, &'static str)> = self
            .runs
            .iter()
            .map(|r| (r.name.as_str(), r.controller.name()))
            .collect();
        check_figures(&self.figures, &runs, sim.horizon, &bad)?;
        self.validate_task(file)
    }

    /// `[task]` and the task-space controllers: a `[task]` for every `task-pbc` or
    /// `task-apbc` run, its frame and reach ([`crate::TaskSection::check_on`]) and, with
    /// `damping = 0`, a regular initial configuration ([`crate::TaskSection::check_singular`]).
    fn validate_task(&self, file: &str) -> Result<(), ScenarioError> {
        let robot = self.robot();
        let (q, v) = (self.initial.q, [0.0; 4]);
        if let Some(task) = &self.task {
            task.check_on(&robot, &q, &v, self.simulation.horizon, file)?;
            if task.orientation.is_some() {
                return Err(ScenarioError::Invalid {
                    file: file.to_string(),
                    key: "task.orientation".into(),
                    value: "given".into(),
                    allowed: "none: orientation tasks are built for URDF robots only (the paper's models track \
                              the frame's position)"
                        .into(),
                });
            }
        }
        for (i, r) in self.runs.iter().enumerate() {
            let damping = match &r.controller {
                AnyController::TaskPbc(c) => c.damping,
                AnyController::TaskApbc(c) => c.damping,
                _ => continue,
            };
            let key = format!("run[{i}].controller");
            let Some(task) = &self.task else {
                return Err(ScenarioError::Invalid {
                    file: file.to_string(),
                    key: "task".into(),
                    value: "missing".into(),
                    allowed: format!(
                        "a [task] section (the frame and its reference) for {key}.type = \"{}\"",
                        r.controller.name()
                    ),
                });
            };
            task.check_singular(&robot, &q, &v, damping, file, &key)?;
        }
        Ok(())
    }

    /// The figures a study draws: the `[[figure]]` list, or, when the scenario has none,
    /// defaults over all its runs: `tracking.png`, `errors.png`, `log-errors.png`,
    /// `torques.png` and `path.png`, plus `lyapunov.png` when a run is `pbc` or `apbc`,
    /// and `alpha.png` and `disturbance-estimate.png` when a run is `apbc` (those over
    /// the runs they can show).
    pub fn figures_to_draw(&self) -> Vec<FigureSpec> {
        if !self.figures.is_empty() {
            return self.figures.clone();
        }
        let all: Vec<String> = self.runs.iter().map(|r| r.name.clone()).collect();
        let mut out = Vec::new();
        let mut push = |file: &str, kind: FigureKind, title: &str, runs: Vec<String>| {
            if !runs.is_empty() {
                out.push(FigureSpec {
                    file: file.into(),
                    kind,
                    runs,
                    title: format!("{}: {title}", self.name),
                    time: None,
                });
            }
        };
        push("tracking.png", FigureKind::Tracking, "tracking", all.clone());
        push("errors.png", FigureKind::Errors, "tracking errors", all.clone());
        push(
            "log-errors.png",
            FigureKind::LogErrors,
            "tracking errors |e| (log scale)",
            all.clone(),
        );
        push("torques.png", FigureKind::Torques, "control torques", all.clone());
        push("path.png", FigureKind::Path, "base path (top view)", all);
        let of = |kind: FigureKind| -> Vec<String> {
            let allowed = kind.controllers().unwrap_or(&[]);
            self.runs
                .iter()
                .filter(|r| allowed.contains(&r.controller.name()))
                .map(|r| r.name.clone())
                .collect()
        };
        push(
            "lyapunov.png",
            FigureKind::Lyapunov,
            "Lyapunov function V(t)",
            of(FigureKind::Lyapunov),
        );
        push(
            "alpha.png",
            FigureKind::Alpha,
            "parameter estimates α̂ against the true α",
            of(FigureKind::Alpha),
        );
        push(
            "disturbance-estimate.png",
            FigureKind::DisturbanceEstimate,
            "disturbance estimates τ̂_p against the disturbance τ_d",
            of(FigureKind::DisturbanceEstimate),
        );
        push(
            "rbf-weights.png",
            FigureKind::RbfWeights,
            "network weights ‖Ŵ‖_F",
            of(FigureKind::RbfWeights),
        );
        out
    }

    /// The robot model with the scenario's geometry.
    pub fn robot(&self) -> MobileManipulator {
        MobileManipulator::new(self.model.name, self.model.params.geometry())
    }

    /// The realism sections resolved by coordinate for the runs `used` switches on (`file`
    /// names the scenario in messages).
    fn realism(&self, file: &str, used: Used) -> Result<realism::Resolved, ScenarioError> {
        let names = crate::study::table::COORDINATES.map(String::from);
        let coordinates = realism::Coordinates {
            file,
            names: &names,
            robot: realism::Robot::Model(self.model.name.name()),
        };
        let sim = &self.simulation;
        realism::resolve(
            &self.actuators,
            &self.friction,
            &self.sensors,
            used,
            &coordinates,
            (sim.sample_period, sim.horizon),
        )
    }

    /// The plant of run `run` (without the realism sections where they do not validate:
    /// every loaded scenario's do).
    pub fn plant(&self, run: &RunSpec) -> Plant {
        let used = Used {
            actuators: run.actuators,
            friction: run.friction,
            sensors: run.sensors,
        };
        let realism = self.realism("", used).unwrap_or_default();
        Plant {
            robot: self.robot(),
            alpha: self.model.params.alpha().component_mul(&self.plant.factors()),
            disturbance: run.disturbance.then(|| self.disturbance.clone()),
            perturbation: run.perturbation.then(|| self.perturbation.clone()),
            steps: if run.payload { self.payload_steps() } else { Vec::new() },
            actuators: realism.actuators,
            friction: realism.friction,
            sensors: realism.sensors,
        }
    }

    /// The payloads as steps of `α` (those that do not validate left out: every loaded
    /// scenario's do).
    pub fn payload_steps(&self) -> Vec<crate::ParameterStep> {
        let geometry = self.model.params.geometry();
        self.payloads
            .iter()
            .enumerate()
            .filter_map(|(i, p)| {
                let delta = crate::study::payload::closed_form_step("", i, p, self.model.name, &geometry).ok()?;
                Some(crate::ParameterStep {
                    start: p.start,
                    delta: delta.as_slice().to_vec(),
                })
            })
            .collect()
    }

    /// The initial state.
    pub fn initial_state(&self) -> InitialState {
        InitialState {
            q: self.initial.q,
            wheels: self.initial.wheels,
            v: self.initial.v,
        }
    }

    /// Integration settings.
    pub fn settings(&self) -> SimulationSettings {
        let s = &self.simulation;
        SimulationSettings {
            horizon: s.horizon,
            step: s.step,
            method: match s.integrator {
                IntegratorName::Rk4 => Method::Rk4,
                IntegratorName::Dopri5 => Method::Dopri5(Dopri5Settings {
                    rtol: s.rtol,
                    atol: s.atol,
                    ..Dopri5Settings::default()
                }),
            },
            output_interval: s.output_interval,
            sample_period: (s.sample_period > 0.0).then_some(s.sample_period),
            divergence_bound: s.divergence_bound,
        }
    }

    /// Index of the run called `name`.
    pub fn run_index(&self, name: &str) -> Option<usize> {
        self.runs.iter().position(|r| r.name == name)
    }

    /// What is valid but suspect, one line each (`file` names the scenario): a
    /// `[friction]` law some run applies that is too steep for RK4 at `simulation.step`
    /// ([`crate::stiff_friction`]), and a run whose gains are too stiff for the step or the
    /// sample period ([`crate::stiff_gain_warnings`]), each with `D` at the initial state
    /// and the plant's `α`. Nothing with the adaptive integrator (it picks its own step).
    pub fn warnings(&self, file: &str) -> Vec<String> {
        if self.simulation.integrator != IntegratorName::Rk4 || self.runs.is_empty() {
            return Vec::new();
        }
        let i = self.initial_state();
        let eta = [i.wheels[0], i.wheels[1], i.q[3], i.q[4]];
        let names: Vec<String> = ["θr", "θl", "θ1", "θ2"].map(String::from).to_vec();
        let inertia = |plant: &Plant| realism::inertia_at(&plant.robot, &[i.q[0], i.q[1], i.q[2]], &eta, &plant.alpha);
        let mut out = Vec::new();
        if let Some(run) = self.runs.iter().find(|r| r.friction) {
            let plant = self.plant(run);
            if let Some(friction) = &plant.friction {
                out.extend(realism::stiff_friction_warnings(
                    friction,
                    &inertia(&plant),
                    self.simulation.step,
                    &names,
                    file,
                ));
            }
        }
        // The plant without its perturbation at t = 0: the same `D` for every run.
        let d = inertia(&self.plant(&self.runs[0]));
        for run in &self.runs {
            out.extend(crate::stiff_gain_warnings(
                &run.name,
                &crate::DynController::from_paper(&run.controller),
                &d,
                (self.simulation.step, self.simulation.sample_period),
                &names,
                file,
            ));
        }
        out
    }
}

impl Scenario {
    /// Simulates run `index` of a validated scenario (every [`Scenario::from_toml`] is),
    /// sending its records to `observer`.
    ///
    /// # Panics
    /// If `index` is out of range, or if the scenario was changed after validation to
    /// hold more than [`crate::MAX_HARMONICS`] harmonics; [`Self::try_simulate`] returns
    /// that as an error instead.
    pub fn simulate<O: crate::Observer>(&self, index: usize, observer: &mut O) -> crate::Outcome {
        self.try_simulate(index, observer)
            .expect("validated scenarios have at most MAX_HARMONICS harmonics")
    }

    /// [`Self::simulate`] for a scenario that may not have been validated.
    pub fn try_simulate<O: crate::Observer>(
        &self,
        index: usize,
        observer: &mut O,
    ) -> Result<crate::Outcome, crate::TooManyHarmonics> {
        let plant = self.plant(&self.runs[index]);
        self.simulation(index, &plant).run(observer)
    }

    /// The closed loop of run `index` on `plant`, the run's plant from [`Self::plant`]
    /// (built by the caller, so that it outlives the simulation).
    ///
    /// # Panics
    /// If `index` is out of range.
    pub fn simulation<'a>(&'a self, index: usize, plant: &'a Plant) -> crate::Simulation<'a, AnyController> {
        crate::Simulation {
            plant,
            nominal: self.model.params.alpha(),
            reference: &self.reference,
            controller: &self.runs[index].controller,
            initial: self.initial_state(),
            settings: self.settings(),
        }
    }
}
