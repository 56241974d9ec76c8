//! `passim.load_scenario`, `passim.Scenario`, `passim.Result` and `passim.sweep`: the
//! library's studies, simulated with the GIL released. One `Scenario` class serves every
//! robot: the paper's models (`[model] name = …`) and robots read from a URDF file
//! (`[model] urdf = …`); the columns of a run's table are those of `passim run`'s CSV for
//! the same file ([`passim::study::table`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use numpy::PyArray1;
use passim::study::SweepRow;
use passim::{Controller, Outcome, Record, RobotModel, Scenario, Status, UrdfScenario};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;

use crate::controller::PyController;
use crate::view::{Options, Origin};
use crate::ScenarioError;
use passim_report::figure_study::FigureRun;

/// `(eta_d, v_d, a_d)` as NumPy arrays.
pub(crate) type Reference<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

pub(crate) fn scenario_error(e: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

fn read(path: &Path) -> PyResult<String> {
    std::fs::read_to_string(path).map_err(|e| ScenarioError::new_err(format!("{}: cannot read: {e}", path.display())))
}

/// Refuses `threads = 0`.
fn check_threads(threads: Option<usize>) -> PyResult<()> {
    if threads == Some(0) {
        return Err(PyValueError::new_err(
            "`threads` = 0 is not allowed: expected a number >= 1",
        ));
    }
    Ok(())
}

pub(crate) fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    check_threads(threads)?;
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| PyValueError::new_err(format!("cannot start worker threads: {e}")))
}

/// Reads and validates the scenario file at `path`; `ScenarioError` names the file, the
/// key and the allowed range. Every scenario file gives a `Scenario`, whatever its robot.
#[pyfunction]
pub fn load_scenario(py: Python<'_>, path: PathBuf) -> PyResult<PyScenario> {
    let text = read(&path)?;
    let file = path.display().to_string();
    let origin = if UrdfScenario::is_urdf_scenario(&text) {
        let dir = path.parent().unwrap_or_else(|| Path::new(".")).to_path_buf();
        let scenario = py
            .detach(|| UrdfScenario::from_toml(&text, &file, &dir))
            .map_err(scenario_error)?;
        let urdf = UrdfScenario::urdf_path(&scenario.file, &dir);
        Origin::Urdf {
            scenario: Arc::new(scenario),
            file,
            urdf,
        }
    } else {
        let scenario = py
            .detach(|| Scenario::from_toml(&text, &file))
            .map_err(scenario_error)?;
        Origin::Paper {
            scenario: Arc::new(scenario),
            file,
        }
    };
    let dir = path.parent().unwrap_or_else(|| Path::new(".")).to_path_buf();
    Ok(PyScenario {
        origin,
        source: text,
        dir,
    })
}

/// A scenario: the robot, reference, disturbance, integration settings and runs of a
/// study (`passim.load_scenario(path)`), on one of the paper's models or on a robot read
/// from a URDF file.
#[pyclass(name = "Scenario", module = "passim", frozen)]
pub struct PyScenario {
    /// The scenario with its file (and URDF file).
    origin: Origin,
    /// The file's text, copied into an output directory by `write`.
    source: String,
    /// The file's directory (a URDF path in it is relative to this).
    dir: PathBuf,
}

/// An output library's error as a Python exception: bad input is a `ValueError`, a file
/// that cannot be written an `OSError`.
fn output_error(e: passim_report::OutputError) -> PyErr {
    match e {
        passim_report::OutputError::Input(msg) => PyValueError::new_err(python_words(&msg)),
        e => pyo3::exceptions::PyOSError::new_err(e.to_string()),
    }
}

/// A message of the output library in a Python caller's words: it names the command
/// line's options (`--out DIR`, `pass --force`), where Python passes keyword arguments.
fn python_words(msg: &str) -> String {
    let msg = msg.replace("pass --force", "pass force=True");
    ["out", "threads", "fps"].iter().fold(msg, |m, name| {
        m.replace(&format!("--{name}: "), &format!("`{name}`: "))
            .replace(&format!("--{name} "), &format!("`{name}` = "))
    })
}

/// `Scenario.write` on either robot kind: the study written by the output library, and
/// the dict the method returns.
fn write_study<'py, S: passim_report::Study>(
    py: Python<'py>,
    study: &S,
    source: &str,
    dir: &Path,
    out: &Path,
    options: &passim_report::WriteOptions,
    warnings: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let quiet = |_: passim_report::Progress<'_>| {};
    let written = py
        .detach(|| passim_report::write_study(study, source, dir, out, options, &warnings, &quiet))
        .map_err(output_error)?;
    let status = PyDict::new(py);
    for r in &written.results {
        status.set_item(r.name(), passim_report::output::status_text(study, &r.outcome().status))?;
    }
    let d = PyDict::new(py);
    d.set_item("status", status)?;
    d.set_item("figures", written.figures)?;
    d.set_item("warnings", warnings)?;
    Ok(d)
}

/// One simulated run: its outcome and its output table, tabulated off the GIL.
struct Simulated {
    index: usize,
    outcome: Outcome,
    columns: Vec<String>,
    values: Vec<Vec<f64>>,
}

/// The output table of `records`: `columns` names, one value list per column, the values
/// in the order `row` gives them for each record.
fn tabulate<R>(
    records: &[R],
    columns: Vec<String>,
    row: impl Fn(&R, &mut dyn FnMut(f64) -> Result<(), ()>) -> Result<(), ()>,
) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut values: Vec<Vec<f64>> = vec![Vec::with_capacity(records.len()); columns.len()];
    for r in records {
        let mut k = 0;
        let _ = row(r, &mut |v| {
            if let Some(c) = values.get_mut(k) {
                c.push(v);
            }
            k += 1;
            Ok(())
        });
    }
    (columns, values)
}

/// The study behind a `Scenario`: what its methods ask of either robot kind.
impl Origin {
    fn run_names(&self) -> Vec<String> {
        match self {
            Origin::Paper { scenario, .. } => scenario.runs.iter().map(|r| r.name.clone()).collect(),
            Origin::Urdf { scenario, .. } => scenario.file.runs.iter().map(|r| r.name.clone()).collect(),
        }
    }

    fn index(&self, name: &str) -> PyResult<usize> {
        let index = match self {
            Origin::Paper { scenario, .. } => scenario.run_index(name),
            Origin::Urdf { scenario, .. } => scenario.run_index(name),
        };
        index.ok_or_else(|| {
            PyValueError::new_err(format!(
                "{}: no run `{name}` (runs: {})",
                self.file(),
                self.run_names().join(", ")
            ))
        })
    }

    /// Simulates run `index` and tabulates its records (no Python object is touched).
    fn simulate(&self, index: usize) -> Result<Simulated, String> {
        let (outcome, (columns, values)) = match self {
            Origin::Paper { scenario, .. } => {
                let sim = &scenario.simulation;
                let mut records: Vec<Record> = Vec::with_capacity((sim.horizon / sim.output_interval) as usize + 1);
                let outcome = scenario.simulate(index, &mut |r: &Record| records.push(*r));
                let columns = passim::study::table::columns(records.first());
                (
                    outcome,
                    tabulate(&records, columns, |r, f| passim::study::table::try_values(r, f)),
                )
            }
            Origin::Urdf { scenario, .. } => {
                let sim = &scenario.file.simulation;
                let mut records = Vec::with_capacity((sim.horizon / sim.output_interval) as usize + 1);
                let outcome = scenario
                    .simulate(index, &mut |r: &passim::DynRecord| records.push(r.clone()))
                    .map_err(|e| format!("{}: run {}: {e}", scenario.source, scenario.file.runs[index].name))?;
                let robot = &scenario.robot;
                let columns =
                    passim::study::table::dyn_columns(robot.coordinates(), &robot.parameter_names(), records.first());
                (
                    outcome,
                    tabulate(&records, columns, |r, f| passim::study::table::dyn_try_values(r, f)),
                )
            }
        };
        Ok(Simulated {
            index,
            outcome,
            columns,
            values,
        })
    }

    /// Simulates the runs `indices` on `pool`, results in the order given.
    fn simulate_many(&self, py: Python<'_>, pool: rayon::ThreadPool, indices: Vec<usize>) -> PyResult<Vec<Simulated>> {
        py.detach(|| {
            pool.install(|| {
                indices
                    .into_par_iter()
                    .map(|i| self.simulate(i))
                    .collect::<Result<Vec<_>, String>>()
            })
        })
        .map_err(PyValueError::new_err)
    }

    fn result(&self, py: Python<'_>, s: Simulated) -> PyResult<PyRunResult> {
        let data = PyDict::new(py);
        for (name, values) in s.columns.iter().zip(s.values) {
            data.set_item(name, PyArray1::from_vec(py, values))?;
        }
        let (status, diverged_at, reason) = match s.outcome.status {
            Status::Completed => ("completed", None, None),
            Status::Diverged { t, reason } => {
                let text = match self {
                    Origin::Paper { .. } => reason.to_string(),
                    Origin::Urdf { scenario, .. } => reason.describe(scenario.robot.coordinates()),
                };
                ("diverged", Some(t), Some(text))
            }
        };
        let (name, controller) = match self {
            Origin::Paper { scenario, .. } => {
                let spec = &scenario.runs[s.index];
                (spec.name.clone(), spec.controller.name())
            }
            Origin::Urdf { scenario, .. } => (
                scenario.file.runs[s.index].name.clone(),
                scenario.controllers[s.index].name(),
            ),
        };
        Ok(PyRunResult {
            name,
            controller: controller.to_string(),
            status: status.to_string(),
            diverged_at,
            reason,
            steps: s.outcome.steps,
            data: data.unbind(),
            origin: self.clone(),
        })
    }

    fn results(&self, py: Python<'_>, all: Vec<Simulated>) -> PyResult<Vec<PyRunResult>> {
        all.into_iter().map(|s| self.result(py, s)).collect()
    }
}

#[pymethods]
impl PyScenario {
    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        match &self.origin {
            Origin::Paper { scenario, .. } => &scenario.name,
            Origin::Urdf { scenario, .. } => &scenario.file.name,
        }
    }

    /// The names of the runs, in the file's order.
    #[getter]
    fn runs(&self) -> Vec<String> {
        self.origin.run_names()
    }

    /// The names of the reduced coordinates η, in order, as the columns of a run's table
    /// name them: `theta_r, theta_l, theta_1, theta_2` for the paper's models; the right
    /// and left wheel joints, then every other movable joint, for a URDF robot.
    #[getter]
    fn coordinates(&self) -> Vec<String> {
        match &self.origin {
            Origin::Paper { .. } => passim::study::table::COORDINATES.map(String::from).to_vec(),
            Origin::Urdf { scenario, .. } => scenario.robot.coordinates().to_vec(),
        }
    }

    /// The scenario's robot with its nominal parameters (a URDF robot's from its file).
    #[getter]
    fn robot(&self) -> crate::robot::PyRobot {
        let model = match &self.origin {
            Origin::Paper { scenario, .. } => crate::robot::Model::Builtin {
                kind: scenario.model.name,
                params: scenario.model.params,
            },
            Origin::Urdf { scenario, .. } => crate::robot::Model::Urdf(Box::new(scenario.robot.clone())),
        };
        crate::robot::PyRobot { model }
    }

    /// The controller sampling period (s) of `[simulation] sample_period`; 0 for
    /// continuous-time control.
    #[getter]
    fn sample_period(&self) -> f64 {
        match &self.origin {
            Origin::Paper { scenario, .. } => scenario.simulation.sample_period,
            Origin::Urdf { scenario, .. } => scenario.file.simulation.sample_period,
        }
    }

    /// The reference at time `t` (s): `(eta_d, v_d, a_d)`, the desired coordinates, rates
    /// and accelerations in the order of `coordinates` (the wheels at the constant rates
    /// of the base's path).
    fn reference<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Reference<'py>> {
        let t = crate::arrays::scalar("t", t)?;
        let (eta, v, a) = match &self.origin {
            Origin::Paper { scenario, .. } => {
                let rates = scenario.reference.wheel_rates(&scenario.model.params.geometry());
                let r = scenario.reference.sample(t, rates);
                let list = |v: passim::Vector4| v.as_slice().to_vec();
                (list(r.eta), list(r.v), list(r.a))
            }
            Origin::Urdf { scenario, .. } => {
                let n = scenario.robot.n();
                let base = &scenario.reference.base;
                let rates = scenario.robot.wheel_rates(base.speed, base.yaw_rate);
                let (mut eta, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                scenario.reference.sample_into(t, rates, &mut eta, &mut v, &mut a);
                (eta, v, a)
            }
        };
        Ok((
            PyArray1::from_vec(py, eta),
            PyArray1::from_vec(py, v),
            PyArray1::from_vec(py, a),
        ))
    }

    /// Simulates the run called `name` (the GIL is released meanwhile).
    fn simulate(&self, py: Python<'_>, name: &str) -> PyResult<PyRunResult> {
        let index = self.origin.index(name)?;
        let s = py
            .detach(|| self.origin.simulate(index))
            .map_err(PyValueError::new_err)?;
        self.origin.result(py, s)
    }

    /// Simulates every run, on `threads` worker threads (default: all cores); results in
    /// the scenario's order, identical whatever the number of threads.
    #[pyo3(signature = (threads=None))]
    fn simulate_all(&self, py: Python<'_>, threads: Option<usize>) -> PyResult<Vec<PyRunResult>> {
        let pool = pool(threads)?;
        let all = self.origin.simulate_many(py, pool, (0..self.runs().len()).collect())?;
        self.origin.results(py, all)
    }

    /// The controller of the run called `name`, on the scenario's robot with its nominal
    /// parameters, at its initial state, for a user's own loop: a `passim.Controller`
    /// (`Pid`, … for the keyword laws).
    fn controller(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        let index = self.origin.index(name)?;
        let refused = |e: String| PyValueError::new_err(format!("{}: run `{name}`: {e}", self.origin.file()));
        match &self.origin {
            Origin::Paper { scenario, .. } => {
                let spec = &scenario.runs[index];
                let alpha = scenario.model.params.alpha();
                // A controller that runs on the general loop (the neural and task-space
                // ones): the library's sampled controller on the paper's model.
                let geometry = scenario.model.params.geometry();
                match Controller::general(
                    &spec.controller,
                    &scenario.reference,
                    &geometry,
                    scenario.simulation.horizon,
                ) {
                    Some(law) => PyController::closed(law, scenario.robot(), alpha)
                        .map_err(|e| refused(e.to_string()))?
                        .into_py_object(py),
                    None => PyController::new(spec.controller.clone(), scenario.robot(), alpha).into_py_object(py),
                }
            }
            Origin::Urdf { scenario, .. } => {
                PyController::tree(scenario.controllers[index].clone(), scenario.robot.clone())
                    .map_err(|e| refused(e.to_string()))?
                    .into_py_object(py)
            }
        }
    }

    /// Simulates the runs `runs` (every run by default; each once, in the given order) on
    /// `threads` worker threads and writes their 3-D replay to `path`: the page of
    /// `passim view` for an output directory of the same runs (a URDF robot drawn from its
    /// file, `mesh_paths` holding its `package://` meshes).
    #[pyo3(signature = (path, runs=None, fps=60, mesh_paths=None, force=false, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn view(
        &self,
        py: Python<'_>,
        path: PathBuf,
        runs: Option<Vec<String>>,
        fps: i64,
        mesh_paths: Option<Vec<PathBuf>>,
        force: bool,
        threads: Option<usize>,
    ) -> PyResult<()> {
        let options = Options {
            path,
            fps,
            mesh_paths: mesh_paths.unwrap_or_default(),
            force,
        };
        crate::view::check(&options)?;
        let indices = crate::view::selected(runs, &self.runs(), |n| self.origin.index(n))?;
        let pool = pool(threads)?;
        let all = self.origin.simulate_many(py, pool, indices)?;
        let results = self.origin.results(py, all)?;
        crate::view::write(py, &self.origin, &results.iter().collect::<Vec<_>>(), &options)
    }

    /// Simulates the runs `runs` and draws one figure of them into `path` (ending in .png or
    /// .svg), as a `[[figure]]` entry with this `kind` would be drawn by `passim run`:
    /// `kind` one of `tracking`, `errors`, `log-errors`, `torques`, `path`, `alpha`,
    /// `disturbance-estimate`, `lyapunov`, `rbf-weights`; `time` a window `(t0, t1)` (s).
    /// Bad arguments raise `ValueError` with the scenario file's rules for `[[figure]]`.
    #[pyo3(signature = (path, kind, runs, title=None, time=None, force=false, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn figure(
        &self,
        py: Python<'_>,
        path: PathBuf,
        kind: &str,
        runs: Vec<String>,
        title: Option<String>,
        time: Option<[f64; 2]>,
        force: bool,
        threads: Option<usize>,
    ) -> PyResult<()> {
        let Some(kind) = passim::study::FigureKind::from_name(kind) else {
            let names: Vec<&str> = passim::study::FigureKind::ALL.iter().map(|k| k.name()).collect();
            return Err(PyValueError::new_err(format!(
                "`kind` = {kind:?} is not allowed: expected one of {}",
                names.join(", ")
            )));
        };
        let spec = passim::study::FigureSpec {
            file: String::new(),
            kind,
            runs,
            title: title.unwrap_or_else(|| format!("{}: {}", self.name(), kind.name())),
            time,
        };
        check_threads(threads)?;
        match &self.origin {
            Origin::Paper { scenario, .. } => {
                py.detach(|| passim_report::write_figure(&**scenario, &spec, &path, force, threads))
            }
            Origin::Urdf { scenario, .. } => {
                py.detach(|| passim_report::write_figure(&**scenario, &spec, &path, force, threads))
            }
        }
        .map_err(output_error)
    }

    /// Runs the whole study and writes its output directory `out`, as `passim run` does:
    /// one CSV per run, `summary.json`, `report.md`, the figures (unless `plots=False`),
    /// `scenario.toml` (and a URDF robot's copy) and `manifest.json`, the same bytes as the
    /// command line's but for the run times. `out` must be empty or absent unless
    /// `force=True`. Returns `{"status": {run: status}, "figures": [...], "warnings": [...]}`;
    /// a diverged run is a status, not an exception. Raises `ValueError` for a bad
    /// argument or output directory, `OSError` when a file cannot be written.
    #[pyo3(signature = (out, force=false, threads=None, plots=true))]
    fn write<'py>(
        &self,
        py: Python<'py>,
        out: PathBuf,
        force: bool,
        threads: Option<usize>,
        plots: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        check_threads(threads)?;
        let options = passim_report::WriteOptions { force, threads, plots };
        let (source, dir) = (&self.source, &self.dir);
        match &self.origin {
            Origin::Paper { scenario, file } => {
                write_study(py, &**scenario, source, dir, &out, &options, scenario.warnings(file))
            }
            Origin::Urdf { scenario, .. } => {
                write_study(py, &**scenario, source, dir, &out, &options, scenario.warnings.clone())
            }
        }
    }

    fn __repr__(&self) -> String {
        format!("Scenario({:?}, runs={:?})", self.name(), self.runs())
    }
}

/// The outcome and output table of one run.
#[pyclass(name = "Result", module = "passim", frozen)]
pub struct PyRunResult {
    /// The run's name.
    #[pyo3(get)]
    pub(crate) name: String,
    /// The controller's short name.
    #[pyo3(get)]
    pub(crate) controller: String,
    /// `"completed"` or `"diverged"`.
    #[pyo3(get)]
    pub(crate) status: String,
    /// Time (s) of the divergence, `None` when completed.
    #[pyo3(get)]
    pub(crate) diverged_at: Option<f64>,
    /// What diverged, `None` when completed.
    #[pyo3(get)]
    pub(crate) reason: Option<String>,
    /// Integration steps taken.
    #[pyo3(get)]
    steps: usize,
    /// The output table: column name → 1-D array, the columns of the run's CSV.
    #[pyo3(get)]
    pub(crate) data: Py<PyDict>,
    /// The scenario it was simulated from.
    origin: Origin,
}

#[pymethods]
impl PyRunResult {
    /// The table as a `pandas.DataFrame` (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        dataframe(py, self.data.bind(py))
    }

    /// Writes the run's 3-D replay to `path` (ending in .html): the page of `passim view`
    /// for an output directory of the same run, drawn from the columns of `data`.
    #[pyo3(signature = (path, fps=60, mesh_paths=None, force=false))]
    fn view(
        &self,
        py: Python<'_>,
        path: PathBuf,
        fps: i64,
        mesh_paths: Option<Vec<PathBuf>>,
        force: bool,
    ) -> PyResult<()> {
        let options = Options {
            path,
            fps,
            mesh_paths: mesh_paths.unwrap_or_default(),
            force,
        };
        crate::view::write(py, &self.origin, &[self], &options)
    }

    fn __repr__(&self) -> String {
        match self.diverged_at {
            None => format!("Result({:?}, {})", self.name, self.status),
            Some(t) => format!("Result({:?}, diverged at t = {t} s)", self.name),
        }
    }
}

fn dataframe<'py>(py: Python<'py>, data: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyAny>> {
    py.import("pandas")?.call_method1("DataFrame", (data,))
}

/// Runs the sweep file at `path` (its `scenario` is relative to it) and returns the
/// samples table, one row per (sample, run): the columns of `samples.csv` of
/// `passim sweep`, each a 1-D array (a dict; `pandas=True` gives a DataFrame). `shard =
/// (k, n)` runs samples `k-1, k-1+n, …` only. The base scenario may be one of the paper's
/// models or a URDF robot, as for `passim sweep`. With `out`, also writes the output
/// directory of `passim sweep` there (`samples.csv`, the summaries, the figures unless
/// `plots=False`, the inputs' copies, `sweep.json`; an existing non-empty directory only
/// with `force=True`).
#[pyfunction]
#[pyo3(signature = (path, threads=None, shard=None, pandas=false, out=None, force=false, plots=true))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    path: PathBuf,
    threads: Option<usize>,
    shard: Option<(u64, u64)>,
    pandas: bool,
    out: Option<PathBuf>,
    force: bool,
    plots: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some((k, n)) = shard {
        if n == 0 || k == 0 || k > n {
            return Err(PyValueError::new_err(format!(
                "`shard` = ({k}, {n}) is not allowed: expected (k, n) with 1 <= k <= n"
            )));
        }
    }
    let pool = pool(threads)?;
    let width = passim::LaneWidth::from_env().map_err(|e| PyValueError::new_err(e.to_string()))?;
    // The sweep as `passim sweep` loads, simulates and writes it: the output library's.
    let (loaded, plan) = py
        .detach(|| passim_report::sweep::load(&path))
        .map_err(scenario_error)?;
    let l = &plan.layout;
    let samples = l.sweep.shard_samples(shard);
    let rows = py
        .detach(|| -> Result<Vec<SweepRow>, passim_report::OutputError> {
            let built = passim_report::sweep::build_samples(&pool, &samples, |k| plan.scenario(k))?;
            pool.install(|| passim_report::sweep::simulate(&plan, &built, &samples, width, &|_| {}))
                .map_err(|e| passim_report::OutputError::Failed(e.to_string()))
        })
        .map_err(scenario_error)?;
    if let Some(out) = out {
        py.detach(|| pool.install(|| passim_report::sweep::write_rows(&loaded, &rows, &out, shard, force, !plots)))
            .map_err(output_error)?;
    }
    let table = samples_table(py, l, &rows)?;
    if pandas {
        dataframe(py, &table)
    } else {
        Ok(table.into_any())
    }
}

/// The columns of `samples.csv` for the rows of one sweep, whatever its robot.
fn samples_table<'py>(
    py: Python<'py>,
    l: &passim::study::SweepLayout,
    rows: &[SweepRow],
) -> PyResult<Bound<'py, PyDict>> {
    let table = PyDict::new(py);
    let np = py.import("numpy")?;
    let strings =
        |v: Vec<String>| -> PyResult<Bound<'py, PyAny>> { np.call_method1("asarray", (PyList::new(py, v)?,)) };
    let floats = |v: Vec<f64>| PyArray1::from_vec(py, v).into_any();
    table.set_item(
        "sample",
        PyArray1::from_vec(py, rows.iter().map(|r| r.sample).collect()),
    )?;
    table.set_item(
        "run",
        strings(rows.iter().map(|r| l.run_name(r.run).to_string()).collect())?,
    )?;
    table.set_item(
        "controller",
        strings(rows.iter().map(|r| l.run_controller(r.run).to_string()).collect())?,
    )?;
    for (j, v) in l.sweep.vary.iter().enumerate() {
        table.set_item(&v.key, floats(rows.iter().map(|r| r.values[j]).collect()))?;
    }
    let status = |r: &SweepRow| if r.diverged.is_some() { "diverged" } else { "completed" };
    table.set_item("status", strings(rows.iter().map(|r| status(r).to_string()).collect())?)?;
    table.set_item(
        "diverged_at",
        floats(
            rows.iter()
                .map(|r| r.diverged.as_ref().map_or(f64::NAN, |d| d.0))
                .collect(),
        ),
    )?;
    table.set_item(
        "reason",
        strings(
            rows.iter()
                .map(|r| r.diverged.as_ref().map_or(String::new(), |d| d.1.clone()))
                .collect(),
        )?,
    )?;
    table.set_item(
        "success",
        np.call_method1("asarray", (rows.iter().map(|r| r.success).collect::<Vec<_>>(),))?,
    )?;
    for (j, name) in l.metric_columns().iter().enumerate() {
        table.set_item(name, floats(rows.iter().map(|r| r.metrics[j]).collect()))?;
    }
    table.set_item("effort", floats(rows.iter().map(|r| r.effort).collect()))?;
    Ok(table)
}

/// Draws run `run` of the study in the output directory `dir` (written by `passim run`,
/// `Scenario.write`) as an animated GIF, as `passim animate DIR RUN` does: `out` (default
/// `DIR/RUN.gif`), `fps` 1 to 50, an existing file overwritten only with `force=True`,
/// `scenario` for a directory without `scenario.toml`. Returns `{"path", "frames",
/// "size", "frame_ms", "speed", "bytes"}`; `ValueError` for bad arguments, with the CLI's
/// messages.
#[pyfunction]
#[pyo3(signature = (dir, run, out=None, fps=10, force=false, scenario=None))]
pub fn animate<'py>(
    py: Python<'py>,
    dir: PathBuf,
    run: &str,
    out: Option<PathBuf>,
    fps: i64,
    force: bool,
    scenario: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let fps = u32::try_from(fps).map_err(|_| {
        PyValueError::new_err(format!(
            "`fps` = {fps} is not allowed: expected a whole number from 1 to 50"
        ))
    })?;
    let options = passim_report::animate::AnimateOptions {
        out,
        fps,
        force,
        scenario,
    };
    let a = py
        .detach(|| passim_report::animate::write_animation(&dir, run, &options))
        .map_err(output_error)?;
    let d = PyDict::new(py);
    d.set_item("path", a.path)?;
    d.set_item("frames", a.frames)?;
    d.set_item("size", a.size)?;
    d.set_item("frame_ms", a.frame_ms)?;
    d.set_item("speed", a.speed)?;
    d.set_item("bytes", a.bytes)?;
    Ok(d)
}
