//! Runs the runs of a study, in parallel, and keeps their records and metrics, for either
//! robot kind: the paper's models ([`Scenario`], [`RunResult`]) and URDF robots
//! ([`UrdfScenario`], [`RunResult<DynRecord>`]). [`Study`] is what the study's outputs
//! (`summary.json`, `report.md`, the stdout table, the files of its directory) need of
//! either, so that one code path writes them.

use std::path::Path;

use crate::{Context, Result};
use passim::sim::{DynStepPoint, SaturationObserver, StepPoint};
use passim::study::{
    AdaptedDrift, DriftObserver, DynMetricsObserver, FigureSpec, LimitViolation, ReportSection, Settling,
    SettlingObserver, SimulationSection, WindowStats,
};
use passim::{
    Controller, DynObserver, DynRecord, LaneWidth, MetricsObserver, Observer, Outcome, Record, Scenario, UrdfScenario,
    Window,
};
use rayon::prelude::*;
use serde_json::{json, Value};

use crate::figure_study::FigureStudy;
use crate::task_plots::TaskRun;
use crate::{usage, SCENARIO_COPY};

/// Everything one run produced, on any robot: its records are the paper loop's
/// [`Record`]s or the general loop's [`DynRecord`]s.
#[derive(Clone, Debug)]
pub struct RunResult<Rec = Record> {
    /// The run's name.
    pub name: String,
    /// The controller's short name.
    pub controller: &'static str,
    /// Whether the external torques applied.
    pub disturbance: bool,
    /// Whether the parameters varied (`[perturbation]`).
    pub perturbation: bool,
    /// Whether the payloads were attached (URDF robots).
    pub payload: bool,
    /// How it ended.
    pub outcome: Outcome,
    /// Every output record, in time order (up to a fault).
    pub records: Vec<Rec>,
    /// Error statistics per metric window.
    pub windows: Vec<WindowStats>,
    /// `∫‖τ‖² dt` over the run.
    pub effort: f64,
    /// Settling of each coordinate into the band of `[report]` (without `[report]`:
    /// none); meaningless when the run diverged.
    pub settling: Option<Vec<Settling>>,
    /// The URDF joint limits the reference or the state crossed (none on the paper's models).
    pub limits: Vec<LimitViolation>,
}

/// The lane width of the batched kernel: `PASSIM_SIMD` (`scalar`, `2`, `4`, `8`) if set,
/// else the widest this CPU runs.
pub fn lane_width() -> Result<LaneWidth> {
    LaneWidth::from_env().map_err(|e| usage(e.to_string()))
}

/// One run's observers: its records, its window metrics and (with `[report]`) its settling.
struct Collect {
    records: Vec<Record>,
    metrics: MetricsObserver,
    settling: Option<SettlingObserver>,
}

impl Collect {
    fn new(scenario: &Scenario) -> Self {
        let expected = (scenario.simulation.horizon / scenario.simulation.output_interval) as usize + 1;
        Self {
            records: Vec::with_capacity(expected),
            metrics: MetricsObserver::new(&scenario.metrics.windows),
            settling: scenario
                .report
                .as_ref()
                .and_then(ReportSection::settling)
                .map(|(tol, dwell)| SettlingObserver::new(tol, dwell)),
        }
    }
}

impl Observer for Collect {
    fn observe(&mut self, r: &Record) {
        self.records.push(*r);
    }

    fn observe_step(&mut self, p: &StepPoint) {
        self.metrics.observe_step(p);
        if let Some(s) = self.settling.as_mut() {
            Observer::observe_step(s, p);
        }
    }
}

/// The runs of `scenario` that are simulated together, in groups of at most
/// `width.effective().lanes()`: runs the batched kernel covers ([`passim::sim::batchable`]) are
/// grouped by controller kind in the scenario's order (the scenario fixes the model and
/// the time grid); every other run is a group of its own (the scalar loop).
fn batches(scenario: &Scenario, width: LaneWidth, runs: &[usize]) -> Vec<Vec<usize>> {
    let lanes = width.effective().lanes();
    let mut groups: Vec<(Option<&'static str>, Vec<usize>)> = Vec::new();
    for &i in runs {
        let kind = (lanes > 1 && passim::sim::batchable(scenario, i)).then(|| scenario.runs[i].controller.name());
        let open = kind.and_then(|k| groups.iter_mut().find(|(g, m)| *g == Some(k) && m.len() < lanes));
        match open {
            Some((_, members)) => members.push(i),
            None => groups.push((kind, vec![i])),
        }
    }
    groups.into_iter().map(|(_, members)| members).collect()
}

/// The kernel for a group of `n` runs: the narrowest of `width`'s that has `n` lanes
/// (unused lanes cost as much as used ones), and the scalar loop for one run.
fn width_for(width: LaneWidth, n: usize) -> LaneWidth {
    let width = width.effective();
    if n <= 1 {
        return LaneWidth::Scalar;
    }
    [LaneWidth::Two, LaneWidth::Four, LaneWidth::Eight]
        .into_iter()
        .find(|w| w.lanes() >= n && w.lanes() <= width.lanes())
        .unwrap_or(width)
}

/// Simulates runs `members` of `scenario` together (see [`passim::sim::simulate_runs`]: each
/// result is the scalar loop's, bit for bit); results in the order of `members`.
fn run_group(scenario: &Scenario, width: LaneWidth, members: &[usize]) -> Vec<RunResult> {
    let runs: Vec<(&Scenario, usize)> = members.iter().map(|&i| (scenario, i)).collect();
    let mut observers: Vec<Collect> = members.iter().map(|_| Collect::new(scenario)).collect();
    let outcomes = passim::sim::simulate_runs(width_for(width, members.len()), &runs, &mut observers);
    members
        .iter()
        .zip(outcomes)
        .zip(observers)
        .map(|((&i, outcome), obs)| {
            let spec = &scenario.runs[i];
            RunResult {
                name: spec.name.clone(),
                controller: spec.controller.name(),
                disturbance: spec.disturbance,
                perturbation: spec.perturbation,
                payload: spec.payload,
                outcome,
                records: obs.records,
                windows: obs.metrics.stats(),
                effort: obs.metrics.effort(),
                settling: obs.settling.map(|s| s.settling()),
                limits: Vec::new(),
            }
        })
        .collect()
}

/// Simulates one run of `scenario` on the scalar loop.
#[cfg(test)]
pub fn run_one(scenario: &Scenario, index: usize) -> RunResult {
    run_group(scenario, LaneWidth::Scalar, &[index]).remove(0)
}

/// Simulates every run of `scenario`, the groups of `batches` (runs of one controller kind, up to the lane count) in parallel; `on_done` is
/// called for each run as soon as its group is done. Results in the scenario's order, and
/// identical to a serial scalar run whatever the threads and `width` (each run is
/// independent and deterministic, and a batched run is the scalar loop's bit for bit).
pub fn run_all(scenario: &Scenario, width: LaneWidth, on_done: &(dyn Fn(&RunResult) + Sync)) -> Vec<RunResult> {
    let every: Vec<usize> = (0..scenario.runs.len()).collect();
    run_some(scenario, width, &every, on_done)
}

/// [`run_all`] for the runs `runs` only (indices, each once); results in the order of `runs`.
pub fn run_some(
    scenario: &Scenario,
    width: LaneWidth,
    runs: &[usize],
    on_done: &(dyn Fn(&RunResult) + Sync),
) -> Vec<RunResult> {
    let mut done: Vec<(usize, RunResult)> = batches(scenario, width, runs)
        .par_iter()
        .flat_map_iter(|members| {
            let results = run_group(scenario, width, members);
            for r in &results {
                on_done(r);
            }
            members.iter().copied().zip(results).collect::<Vec<_>>()
        })
        .collect();
    done.sort_by_key(|(i, _)| runs.iter().position(|r| r == i));
    done.into_iter().map(|(_, r)| r).collect()
}

/// One URDF run's observers: its records, window metrics, joint limits and settling.
struct DynCollect {
    records: Vec<DynRecord>,
    metrics: DynMetricsObserver,
    joint_limits: passim::study::JointLimitObserver,
    settling: Option<SettlingObserver>,
}

impl DynObserver for DynCollect {
    fn observe(&mut self, r: &DynRecord) {
        self.records.push(r.clone());
    }
    fn observe_step(&mut self, p: &DynStepPoint<'_>) {
        self.metrics.observe_step(p);
        self.joint_limits.observe_point(p);
        if let Some(s) = self.settling.as_mut() {
            DynObserver::observe_step(s, p);
        }
    }
}

/// Simulates run `index` of the URDF scenario `sc`.
pub fn run_urdf(sc: &UrdfScenario, index: usize) -> Result<RunResult<DynRecord>> {
    let spec = &sc.file.runs[index];
    let sim = &sc.file.simulation;
    let mut obs = DynCollect {
        records: Vec::with_capacity((sim.horizon / sim.output_interval) as usize + 1),
        metrics: DynMetricsObserver::new(&sc.file.metrics.windows, sc.robot.n()),
        joint_limits: passim::study::JointLimitObserver::new(sc.robot.coordinates(), sc.robot.limits()),
        settling: sc
            .file
            .report
            .as_ref()
            .and_then(|r| r.settling())
            .map(|(tol, dwell)| SettlingObserver::with_coordinates(tol, dwell, sc.robot.n())),
    };
    let outcome = sc
        .simulate(index, &mut obs)
        .with_context(|| format!("run {}", spec.name))?;
    Ok(RunResult {
        name: spec.name.clone(),
        controller: sc.controllers[index].name(),
        disturbance: spec.disturbance,
        perturbation: spec.perturbation,
        payload: spec.payload,
        outcome,
        settling: obs.settling.map(|s| s.settling()),
        records: obs.records,
        windows: obs.metrics.stats(),
        effort: obs.metrics.effort(),
        limits: obs.joint_limits.violations(),
    })
}

/// The units a study's report and stdout table write.
pub struct Units {
    /// Of the tracking errors.
    pub error: &'static str,
    /// Of the torques.
    pub torque: &'static str,
    /// Of the effort `∫‖τ‖² dt`.
    pub effort: &'static str,
}

/// What a study writes into its output directory besides its runs' outputs: copies of its
/// inputs (the scenario, a URDF robot's [`URDF_COPY`]) and keys added to `summary.json`
/// (a URDF robot's `urdf_hash`).
pub struct Inputs {
    /// File name and bytes.
    pub files: Vec<(&'static str, Vec<u8>)>,
    /// Key and value.
    pub keys: Vec<(&'static str, Value)>,
}

/// A study of either robot kind, as its outputs see it: what `passim run` writes is written
/// by one code path from this (`crate::run_study`, [`crate::output::summary_json`],
/// [`crate::report`]); each section of those applies where the study has the data.
pub trait Study: FigureStudy {
    /// The scenario's name.
    fn name(&self) -> &str;
    /// The scenario's description.
    fn description(&self) -> &str;
    /// The number of runs.
    fn run_count(&self) -> usize;
    /// What the robot is called and its name: `("model", "paper")`, `("robot", URDF path)`.
    fn model(&self) -> (&'static str, &str);
    /// Integration and output.
    fn simulation(&self) -> &SimulationSection;
    /// The metric windows.
    fn windows(&self) -> &[Window];
    /// The coordinates' keys in `summary.json` (and, without a trailing `_joint`, the stdout
    /// table's columns).
    fn keys(&self) -> Vec<String>;
    /// The coordinates as `report.md` writes them.
    fn symbols(&self) -> Vec<String>;
    /// The units of `report.md`.
    fn units(&self) -> Units;
    /// The `units` of `summary.json`.
    fn summary_units(&self) -> Value;
    /// The copies of the study's inputs (`source`: the scenario's text, `dir`: its directory).
    fn inputs(&self, source: &str, dir: &Path) -> Result<Inputs>;
    /// Simulates every run (in the current thread pool), `on_done` called for each as soon
    /// as it is done; results in the scenario's order.
    fn simulate(
        &self,
        width: LaneWidth,
        runs: &[usize],
        on_done: &(dyn Fn(&Self::Run) + Sync),
    ) -> Result<Vec<Self::Run>>;
    /// Each run's name and controller type (`type = …`), in the scenario's order.
    fn run_types(&self) -> Vec<(&str, &'static str)>;
    /// A run's CSV text.
    fn csv_bytes(&self, r: &Self::Run) -> Result<Vec<u8>>;
    /// The warnings a run gives once done (the joint limits it crossed), one line each.
    fn run_warnings(&self, r: &Self::Run) -> Vec<String>;
    /// A run's flags, by key: the disturbance, the parameter change (perturbation or
    /// payload), the actuators, friction and sensors.
    fn flags(&self, r: &Self::Run) -> [(&'static str, bool); 5];
    /// The runs with a task-space controller.
    fn task_runs(&self, runs: &[Self::Run]) -> Vec<TaskRun>;
    /// The task's frame (`[task]`).
    fn task_frame(&self) -> Option<&str>;
    /// The figures to draw.
    fn figures(&self) -> Vec<FigureSpec>;
    /// Each coordinate's effort limit, where the robot declares them (0: none).
    fn effort_limits(&self) -> Option<Vec<f64>>;
    /// The actuators' saturation limits, where a run uses them.
    fn actuator_limit(&self) -> Option<Vec<f64>>;
    /// The saturation of run `r`'s applied torques (runs with limited actuators).
    fn saturation(&self, r: &Self::Run) -> Option<SaturationObserver>;
    /// The drift of `r`'s estimates over the last window and its largest tracking error
    /// after the first one (adaptive runs).
    fn drift(&self, r: &Self::Run) -> Option<(DriftObserver, DriftObserver)>;
    /// The indices of `α` run `r` adapts (`None`: all of them).
    fn adapted(&self, r: &Self::Run) -> Option<Vec<usize>>;
    /// Whether some run models the robot as it really is (actuators, friction, sensors,
    /// robust adaptation).
    fn realistic(&self) -> bool;
    /// `[report]`: the claims the report checks.
    fn report(&self) -> Option<&ReportSection>;
    /// The settling band and dwell (s), where the scenario sets one.
    fn settling_band(&self) -> Option<(f64, f64)> {
        self.report().and_then(ReportSection::settling)
    }
    /// When the external torques switch on (s).
    fn disturbance_start(&self) -> f64;
    /// What changes the plant's parameters in this robot's runs with `varied()`, as the
    /// report names it.
    fn change_name(&self) -> &'static str;
    /// A paragraph the paper's claims end with on this robot, if any (the PID run without
    /// disturbance, the late window, its span in s).
    fn fairness_note(&self, pid_nominal: &Self::Run, late_window: &str, span: (f64, f64)) -> Option<String>;
    /// Whether the robot has joint limits, and if so whether they are enforced as stops.
    fn joint_limits(&self) -> Option<bool>;
    /// Lines of the report's setup paragraph beyond the simulation's (the robot, payloads).
    fn setup_notes(&self) -> Vec<String>;
}

/// Whether `c` adapts with a robust modification.
fn robust(spec: &passim::AnyController) -> bool {
    matches!(spec, passim::AnyController::Apbc(c) if c.robust.is_some())
}

impl Study for Scenario {
    fn name(&self) -> &str {
        &self.name
    }
    fn description(&self) -> &str {
        &self.description
    }
    fn run_count(&self) -> usize {
        self.runs.len()
    }
    fn model(&self) -> (&'static str, &str) {
        ("model", self.model.name.name())
    }
    fn simulation(&self) -> &SimulationSection {
        &self.simulation
    }
    fn windows(&self) -> &[Window] {
        &self.metrics.windows
    }
    fn keys(&self) -> Vec<String> {
        ["theta_r", "theta_l", "theta_1", "theta_2"].map(String::from).to_vec()
    }
    /// The wheels as R and L (a lower-case l next to θ reads as a 1).
    fn symbols(&self) -> Vec<String> {
        ["θ_R", "θ_L", "θ1", "θ2"].map(String::from).to_vec()
    }
    fn units(&self) -> Units {
        Units {
            error: "rad",
            torque: "N·m",
            effort: "N²m²s",
        }
    }
    fn summary_units(&self) -> Value {
        json!({"error": "rad", "effort": "N^2 m^2 s"})
    }
    /// The scenario as given, so that the directory describes itself.
    fn inputs(&self, source: &str, _: &Path) -> Result<Inputs> {
        Ok(Inputs {
            files: vec![(SCENARIO_COPY, source.as_bytes().to_vec())],
            keys: Vec::new(),
        })
    }
    /// Runs sharing a controller kind are simulated together in SIMD lanes where the
    /// batched kernel covers them (each run's result is the scalar loop's, bit for bit).
    fn simulate(
        &self,
        width: LaneWidth,
        runs: &[usize],
        on_done: &(dyn Fn(&RunResult) + Sync),
    ) -> Result<Vec<RunResult>> {
        Ok(run_some(self, width, runs, on_done))
    }
    fn run_types(&self) -> Vec<(&str, &'static str)> {
        self.runs
            .iter()
            .map(|r| (r.name.as_str(), r.controller.name()))
            .collect()
    }
    fn csv_bytes(&self, r: &RunResult) -> Result<Vec<u8>> {
        crate::output::csv_bytes(r)
    }
    fn run_warnings(&self, _: &RunResult) -> Vec<String> {
        Vec::new()
    }
    fn flags(&self, r: &RunResult) -> [(&'static str, bool); 5] {
        let spec = self.run_index(&r.name).map(|i| &self.runs[i]);
        // The parameter change the study makes: its payloads, else the perturbation.
        let change = if self.payloads.is_empty() {
            ("perturbation", r.perturbation)
        } else {
            ("payload", r.payload)
        };
        [
            ("disturbance", r.disturbance),
            change,
            ("actuators", spec.is_some_and(|s| s.actuators)),
            ("friction", spec.is_some_and(|s| s.friction)),
            ("sensors", spec.is_some_and(|s| s.sensors)),
        ]
    }
    fn task_runs(&self, runs: &[RunResult]) -> Vec<TaskRun> {
        crate::task_plots::task_runs(
            runs.iter()
                .map(|r| (r.name.as_str(), r.records.iter().map(|x| (x.t, x.diagnostics.task)))),
        )
    }
    fn task_frame(&self) -> Option<&str> {
        self.task.as_ref().map(|t| t.frame.as_str())
    }
    fn figures(&self) -> Vec<FigureSpec> {
        self.figures_to_draw()
    }
    fn effort_limits(&self) -> Option<Vec<f64>> {
        None
    }
    fn actuator_limit(&self) -> Option<Vec<f64>> {
        let run = self.runs.iter().find(|r| r.actuators)?;
        self.plant(run).actuators.map(|a| a.limit)
    }
    fn saturation(&self, r: &RunResult) -> Option<SaturationObserver> {
        r.records.first()?.tau_cmd?;
        let i = self.run_index(&r.name)?;
        let mut sat = SaturationObserver::new(&self.plant(&self.runs[i]).actuators?.limit);
        for x in &r.records {
            Observer::observe(&mut sat, x);
        }
        Some(sat)
    }
    fn drift(&self, r: &RunResult) -> Option<(DriftObserver, DriftObserver)> {
        r.records.first()?.diagnostics.alpha_hat?;
        let (first, last) = (self.metrics.windows.first()?, self.metrics.windows.last()?);
        let mut drift = DriftObserver::new(last.start);
        let mut burst = DriftObserver::new(first.end);
        for x in &r.records {
            Observer::observe(&mut drift, x);
            Observer::observe(&mut burst, x);
        }
        Some((drift, burst))
    }
    fn adapted(&self, _: &RunResult) -> Option<Vec<usize>> {
        None
    }
    fn realistic(&self) -> bool {
        self.runs
            .iter()
            .any(|r| r.actuators || r.friction || r.sensors || robust(&r.controller))
    }
    fn report(&self) -> Option<&ReportSection> {
        self.report.as_ref()
    }
    fn disturbance_start(&self) -> f64 {
        self.disturbance.start
    }
    fn change_name(&self) -> &'static str {
        if self.payloads.is_empty() {
            "parameter perturbation"
        } else {
            "payload"
        }
    }
    fn fairness_note(&self, pn: &RunResult, late_window: &str, span: (f64, f64)) -> Option<String> {
        crate::report::paper_gravity_note(self, pn, late_window, span)
    }
    fn joint_limits(&self) -> Option<bool> {
        None
    }
    fn setup_notes(&self) -> Vec<String> {
        self.payloads.iter().map(payload_note).collect()
    }
}

/// The copy of the URDF file in the output directory of a URDF study, beside
/// [`SCENARIO_COPY`], which names it.
pub const URDF_COPY: &str = "robot.urdf";

/// The `scenario.toml` of an output directory: the scenario as given (comments and all),
/// with `[model] urdf` naming the copy [`URDF_COPY`] beside it and `urdf_hash` its hash,
/// so that `passim run DIR/scenario.toml` runs the same study from anywhere.
pub fn scenario_copy(source: &str, urdf: &str, hash: &str) -> Result<String> {
    let mut doc: toml_edit::DocumentMut = source.parse().context("scenario copy")?;
    let model = doc["model"]
        .as_table_like_mut()
        .context("scenario copy: [model] is not a table")?;
    if urdf != URDF_COPY {
        let mut name = toml_edit::Value::from(URDF_COPY);
        name.decor_mut().set_suffix(format!(" # copy of {urdf}"));
        model.insert("urdf", toml_edit::Item::Value(name));
    }
    model.insert("urdf_hash", toml_edit::value(hash));
    Ok(doc.to_string())
}

/// Whether coordinate `name` of `sc`'s robot is a prismatic joint (in m and N).
pub fn prismatic(sc: &UrdfScenario, name: &str) -> bool {
    sc.robot
        .multibody
        .bodies
        .iter()
        .any(|b| b.joint == name && b.kind == passim::model::tree::JointKind::Prismatic)
}

/// The figures of a URDF study: its `[[figure]]` entries, or without any the errors and
/// torques of the runs without and with the payload (a group without runs gives none), the
/// base's path and, with APBC runs, their parameter estimates.
fn urdf_figures(sc: &UrdfScenario) -> Vec<FigureSpec> {
    use passim::study::FigureKind;
    if !sc.file.figures.is_empty() {
        return sc.file.figures.clone();
    }
    let name = &sc.file.name;
    let figure = |file: String, kind, title: String, runs: Vec<String>| FigureSpec {
        file,
        kind,
        runs,
        title: format!("{name}: {title}"),
        time: None,
    };
    let runs = |keep: &dyn Fn(usize) -> bool| -> Vec<String> {
        (0..sc.file.runs.len())
            .filter(|&i| keep(i))
            .map(|i| sc.file.runs[i].name.clone())
            .collect()
    };
    let mut out = Vec::new();
    for (label, payload) in [("nominal", false), ("payload", true)] {
        let group = runs(&|i| sc.file.runs[i].payload == payload);
        if group.is_empty() {
            continue;
        }
        let what = match (payload, sc.file.payloads.first()) {
            (false, _) => "no payload".to_string(),
            (true, Some(p)) => format!("{} kg payload on {} from t = {} s", p.mass, p.link, p.start),
            (true, None) => "payload".into(),
        };
        out.push(figure(
            format!("errors-{label}.png"),
            FigureKind::Errors,
            format!("tracking errors e = η − η_d, {what}"),
            group.clone(),
        ));
        out.push(figure(
            format!("torques-{label}.png"),
            FigureKind::Torques,
            format!("torques against the URDF effort limits, {what}"),
            group,
        ));
    }
    out.push(figure(
        "path.png".into(),
        FigureKind::Path,
        "base path (top view)".into(),
        runs(&|_| true),
    ));
    let adaptive = runs(&|i| sc.controllers[i].name() == "apbc");
    if !adaptive.is_empty() {
        out.push(figure(
            "alpha.png".into(),
            FigureKind::Alpha,
            "APBC's parameter estimates α̂ and the true values".into(),
            adaptive,
        ));
    }
    out
}

impl Study for UrdfScenario {
    fn name(&self) -> &str {
        &self.file.name
    }
    fn description(&self) -> &str {
        &self.file.description
    }
    fn run_count(&self) -> usize {
        self.file.runs.len()
    }
    fn model(&self) -> (&'static str, &str) {
        ("robot", &self.file.model.urdf)
    }
    fn simulation(&self) -> &SimulationSection {
        &self.file.simulation
    }
    fn windows(&self) -> &[Window] {
        &self.file.metrics.windows
    }
    fn keys(&self) -> Vec<String> {
        self.robot.coordinates().to_vec()
    }
    fn symbols(&self) -> Vec<String> {
        self.robot.coordinates().to_vec()
    }
    fn units(&self) -> Units {
        Units {
            error: "rad or m",
            torque: "N·m or N",
            effort: "(N·m)²s",
        }
    }
    fn summary_units(&self) -> Value {
        json!({"error": "rad or m (prismatic joints)", "torque": "N m or N", "effort": "(N m)^2 s"})
    }
    /// The scenario naming the copy of the URDF beside it, the copy, and its hash.
    fn inputs(&self, source: &str, dir: &Path) -> Result<Inputs> {
        let path = UrdfScenario::urdf_path(&self.file, dir);
        let urdf = std::fs::read(&path).map_err(|e| {
            usage(format!(
                "{}: `model.urdf`: cannot read {}: {e}",
                self.source,
                path.display()
            ))
        })?;
        let hash = passim::study::urdf_hash(&urdf);
        let copy = scenario_copy(source, &self.file.model.urdf, &hash)?;
        Ok(Inputs {
            files: vec![(SCENARIO_COPY, copy.into_bytes()), (URDF_COPY, urdf)],
            keys: vec![("urdf_hash", json!(hash))],
        })
    }
    /// One run per task (the general loop has no batched kernel: `width` does not apply).
    fn simulate(
        &self,
        _: LaneWidth,
        runs: &[usize],
        on_done: &(dyn Fn(&RunResult<DynRecord>) + Sync),
    ) -> Result<Vec<RunResult<DynRecord>>> {
        runs.par_iter()
            .map(|&i| {
                let r = run_urdf(self, i)?;
                on_done(&r);
                Ok(r)
            })
            .collect()
    }
    fn run_types(&self) -> Vec<(&str, &'static str)> {
        self.file
            .runs
            .iter()
            .map(|r| (r.name.as_str(), r.controller.name()))
            .collect()
    }
    fn csv_bytes(&self, r: &RunResult<DynRecord>) -> Result<Vec<u8>> {
        crate::output::dyn_csv_bytes(self, r)
    }
    /// One line per joint limit the run crossed: `run apbc-payload: arm_1_joint reference
    /// above its upper limit 2.749 rad for 3.20 s (max 2.9 rad)`.
    fn run_warnings(&self, r: &RunResult<DynRecord>) -> Vec<String> {
        r.limits
            .iter()
            .map(|v| format!("run {}: {}", r.name, v.text(prismatic(self, &v.joint))))
            .collect()
    }
    fn flags(&self, r: &RunResult<DynRecord>) -> [(&'static str, bool); 5] {
        let spec = self.run_index(&r.name).map(|i| &self.file.runs[i]);
        [
            ("disturbance", r.disturbance),
            ("payload", r.payload),
            ("actuators", spec.is_some_and(|s| s.actuators)),
            ("friction", spec.is_some_and(|s| s.friction)),
            ("sensors", spec.is_some_and(|s| s.sensors)),
        ]
    }
    /// With the orientation error of the runs with an orientation task.
    fn task_runs(&self, runs: &[RunResult<DynRecord>]) -> Vec<TaskRun> {
        let mut task = crate::task_plots::task_runs(
            runs.iter()
                .map(|r| (r.name.as_str(), r.records.iter().map(|x| (x.t, x.task)))),
        );
        for t in &mut task {
            let Some(r) = runs.iter().find(|r| r.name == t.name) else {
                continue;
            };
            if r.records.first().is_some_and(|x| x.task_orientation.is_some()) {
                t.orientation = Some(
                    r.records
                        .iter()
                        .map(|x| {
                            x.task_orientation
                                .map_or(f64::NAN, |e| passim::study::table::task_orientation_error(&e))
                        })
                        .collect(),
                );
            }
        }
        task
    }
    fn task_frame(&self) -> Option<&str> {
        self.file.task.as_ref().map(|t| t.frame.as_str())
    }
    fn figures(&self) -> Vec<FigureSpec> {
        urdf_figures(self)
    }
    fn effort_limits(&self) -> Option<Vec<f64>> {
        Some(self.robot.limits().iter().map(|l| l.effort).collect())
    }
    fn actuator_limit(&self) -> Option<Vec<f64>> {
        self.actuators.as_ref().map(|a| a.limit.clone())
    }
    fn saturation(&self, r: &RunResult<DynRecord>) -> Option<SaturationObserver> {
        let limit = &self.actuators.as_ref()?.limit;
        r.records.first()?.tau_cmd.as_ref()?;
        let mut sat = SaturationObserver::new(limit);
        for x in &r.records {
            DynObserver::observe(&mut sat, x);
        }
        Some(sat)
    }
    /// ‖α̂‖ over the adapted parameters only: the others never move, and the base's mass
    /// alone would dwarf them.
    fn drift(&self, r: &RunResult<DynRecord>) -> Option<(DriftObserver, DriftObserver)> {
        r.records.first()?.alpha_hat.as_ref()?;
        let windows = &self.file.metrics.windows;
        let (first, last) = (windows.first()?, windows.last()?);
        let adapted = self.adapted(r).unwrap_or_default();
        let observer = |from: f64| AdaptedDrift {
            drift: DriftObserver::new(from),
            adapted: adapted.clone(),
        };
        let (mut drift, mut burst) = (observer(last.start), observer(first.end));
        for x in &r.records {
            DynObserver::observe(&mut drift, x);
            DynObserver::observe(&mut burst, x);
        }
        let (drift, burst) = (drift.drift, burst.drift);
        Some((drift, burst))
    }
    /// Those with gain `Γ_α > 0`; all of them for a controller that adapts none, so that
    /// its norm is still defined.
    fn adapted(&self, r: &RunResult<DynRecord>) -> Option<Vec<usize>> {
        Some(self.adapted_parameters(self.run_index(&r.name).unwrap_or(0)))
    }
    fn realistic(&self) -> bool {
        self.file.runs.iter().any(|r| {
            r.actuators
                || r.friction
                || r.sensors
                || matches!(&r.controller, passim::study::UrdfControllerSpec::Apbc(c) if c.robust.is_some())
        })
    }
    fn report(&self) -> Option<&ReportSection> {
        self.file.report.as_ref()
    }
    fn disturbance_start(&self) -> f64 {
        self.file.disturbance.start
    }
    fn change_name(&self) -> &'static str {
        if self.file.payloads.is_empty() {
            "parameter perturbation"
        } else {
            "payload"
        }
    }
    fn fairness_note(&self, _: &RunResult<DynRecord>, _: &str, _: (f64, f64)) -> Option<String> {
        None
    }
    fn joint_limits(&self) -> Option<bool> {
        Some(self.stops.is_some())
    }
    fn setup_notes(&self) -> Vec<String> {
        let names = self.robot.coordinates();
        let mut notes = vec![format!(
            "Robot `{}`: {} coordinates ({}).",
            self.file.model.urdf,
            names.len(),
            names.join(", ")
        )];
        notes.extend(self.file.payloads.iter().map(payload_note));
        notes
    }
}

/// The report's line of a payload (any robot).
fn payload_note(p: &passim::study::Payload) -> String {
    format!(
        "Payload: {} kg at ({}, {}, {}) m in `{}` from t = {} s, unknown to the controllers.",
        p.mass, p.point[0], p.point[1], p.point[2], p.link, p.start
    )
}
