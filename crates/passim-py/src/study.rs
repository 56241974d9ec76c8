//! `passim.load_scenario`, `passim.Scenario`, `passim.Result` and `passim.sweep`: the
//! library's studies, simulated with the GIL released.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use numpy::PyArray1;
use passim::{Controller, Outcome, Record, Scenario, Status, Sweep, SweepPlan, SweepRow};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;

use crate::controller::PyController;
use crate::view::{Options, Origin};
use crate::ScenarioError;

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

pub(crate) fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    if threads == Some(0) {
        return Err(PyValueError::new_err(
            "`threads` = 0 is not allowed: expected a number >= 1",
        ));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| PyValueError::new_err(format!("cannot start worker threads: {e}")))
}

/// Reads and validates the scenario file at `path`; `ScenarioError` names the file, the
/// key and the allowed range. A file with `[model] urdf = "…"` gives a `UrdfScenario`.
#[pyfunction]
pub fn load_scenario(py: Python<'_>, path: PathBuf) -> PyResult<Py<PyAny>> {
    let text = read(&path)?;
    if passim::UrdfScenario::is_urdf_scenario(&text) {
        return Ok(Py::new(py, crate::urdf_study::load(py, &path, &text)?)?.into_any());
    }
    let file = path.display().to_string();
    let scenario = py
        .detach(|| Scenario::from_toml(&text, &file))
        .map_err(scenario_error)?;
    Ok(Py::new(
        py,
        PyScenario {
            inner: Arc::new(scenario),
            file,
        },
    )?
    .into_any())
}

/// A scenario: the robot, reference, disturbance, integration settings and runs of a
/// study (`passim.load_scenario(path)`).
#[pyclass(name = "Scenario", module = "passim", frozen)]
pub struct PyScenario {
    inner: Arc<Scenario>,
    file: String,
}

/// One simulated run: what the library's records hold.
struct Simulated {
    index: usize,
    outcome: Outcome,
    records: Vec<Record>,
}

fn simulate(scenario: &Scenario, index: usize) -> Simulated {
    let expected = (scenario.simulation.horizon / scenario.simulation.output_interval) as usize + 1;
    let mut records = Vec::with_capacity(expected);
    let outcome = scenario.simulate(index, &mut |r: &Record| records.push(*r));
    Simulated {
        index,
        outcome,
        records,
    }
}

impl PyScenario {
    fn index(&self, name: &str) -> PyResult<usize> {
        self.inner.run_index(name).ok_or_else(|| {
            let names: Vec<&str> = self.inner.runs.iter().map(|r| r.name.as_str()).collect();
            PyValueError::new_err(format!("{}: no run `{name}` (runs: {})", self.file, names.join(", ")))
        })
    }

    fn result(&self, py: Python<'_>, s: Simulated) -> PyResult<PyRunResult> {
        let columns = passim::table::columns(s.records.first());
        let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(s.records.len()); columns.len()];
        for r in &s.records {
            let mut k = 0;
            let _ = passim::table::try_values::<()>(r, |v| {
                cols[k].push(v);
                k += 1;
                Ok(())
            });
        }
        let data = PyDict::new(py);
        for (name, values) in columns.iter().zip(cols) {
            data.set_item(name, PyArray1::from_vec(py, values))?;
        }
        let spec = &self.inner.runs[s.index];
        let (status, diverged_at, reason) = match s.outcome.status {
            Status::Completed => ("completed", None, None),
            Status::Diverged { t, reason } => ("diverged", Some(t), Some(reason.to_string())),
        };
        Ok(PyRunResult {
            name: spec.name.clone(),
            controller: spec.controller.name().to_string(),
            status: status.to_string(),
            diverged_at,
            reason,
            steps: s.outcome.steps,
            data: data.unbind(),
            origin: self.origin(),
        })
    }

    fn origin(&self) -> Origin {
        Origin::Paper {
            scenario: Arc::clone(&self.inner),
            file: self.file.clone(),
        }
    }
}

#[pymethods]
impl PyScenario {
    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The names of the runs, in the file's order.
    #[getter]
    fn runs(&self) -> Vec<String> {
        self.inner.runs.iter().map(|r| r.name.clone()).collect()
    }

    /// The scenario's model with its nominal parameters.
    #[getter]
    fn robot(&self) -> crate::robot::PyRobot {
        crate::robot::PyRobot {
            model: crate::robot::Model::Builtin {
                kind: self.inner.model.name,
                params: self.inner.model.params,
            },
        }
    }

    /// The controller sampling period (s) of `[simulation] sample_period`; 0 for
    /// continuous-time control.
    #[getter]
    fn sample_period(&self) -> f64 {
        self.inner.simulation.sample_period
    }

    /// Simulates the run called `name` (the GIL is released meanwhile).
    fn simulate(&self, py: Python<'_>, name: &str) -> PyResult<PyRunResult> {
        let index = self.index(name)?;
        let scenario = Arc::clone(&self.inner);
        let s = py.detach(move || simulate(&scenario, index));
        self.result(py, s)
    }

    /// Simulates every run, on `threads` worker threads (default: all cores); results in
    /// the scenario's order, identical whatever the number of threads.
    #[pyo3(signature = (threads=None))]
    fn simulate_all(&self, py: Python<'_>, threads: Option<usize>) -> PyResult<Vec<PyRunResult>> {
        let pool = pool(threads)?;
        let scenario = Arc::clone(&self.inner);
        let all: Vec<Simulated> = py.detach(move || {
            pool.install(|| {
                (0..scenario.runs.len())
                    .into_par_iter()
                    .map(|i| simulate(&scenario, i))
                    .collect()
            })
        });
        all.into_iter().map(|s| self.result(py, s)).collect()
    }

    /// The reference at time `t` (s): `(eta_d, v_d, a_d)`, the desired reduced
    /// coordinates, rates and accelerations.
    fn reference<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Reference<'py>> {
        let t = crate::arrays::scalar("t", t)?;
        let geometry = self.inner.model.params.geometry();
        let r = self
            .inner
            .reference
            .sample(t, self.inner.reference.wheel_rates(&geometry));
        let out = |v: passim::Vector4| PyArray1::from_vec(py, v.as_slice().to_vec());
        Ok((out(r.eta), out(r.v), out(r.a)))
    }

    /// The controller of the run called `name`, on the scenario's model with its nominal
    /// parameters, at its initial state.
    fn controller(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        let spec = &self.inner.runs[self.index(name)?];
        // A controller that runs on the general loop (the neural and task-space ones): the
        // library's sampled controller on the paper's model, a network over the run's
        // reference.
        let geometry = self.inner.model.params.geometry();
        if let Some(law) = passim::Controller::general(
            &spec.controller,
            &self.inner.reference,
            &geometry,
            self.inner.simulation.horizon,
        ) {
            return PyController::closed(law, self.inner.robot(), self.inner.model.params.alpha())
                .map_err(|e| PyValueError::new_err(format!("{}: run `{name}`: {e}", self.file)))?
                .into_py_object(py);
        }
        PyController::new(
            spec.controller.clone(),
            self.inner.robot(),
            self.inner.model.params.alpha(),
        )
        .into_py_object(py)
    }

    /// Simulates the runs `runs` (every run by default; each once, in the given order) on
    /// `threads` worker threads and writes their 3-D replay to `path`: the page of
    /// `passim view` for an output directory of the same runs.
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
        let indices = crate::view::selected(runs, &self.runs(), |n| self.index(n))?;
        let pool = pool(threads)?;
        let scenario = Arc::clone(&self.inner);
        let all: Vec<Simulated> =
            py.detach(move || pool.install(|| indices.into_par_iter().map(|i| simulate(&scenario, i)).collect()));
        let results = all
            .into_iter()
            .map(|s| self.result(py, s))
            .collect::<PyResult<Vec<_>>>()?;
        crate::view::write(py, &self.origin(), &results.iter().collect::<Vec<_>>(), &options)
    }

    fn __repr__(&self) -> String {
        format!("Scenario({:?}, runs={:?})", self.inner.name, self.runs())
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

impl PyRunResult {
    /// A result from its parts.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        name: String,
        controller: String,
        status: String,
        diverged_at: Option<f64>,
        reason: Option<String>,
        steps: usize,
        data: Py<PyDict>,
        origin: Origin,
    ) -> Self {
        Self {
            name,
            controller,
            status,
            diverged_at,
            reason,
            steps,
            data,
            origin,
        }
    }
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
/// models or a URDF robot, as for `passim sweep`.
#[pyfunction]
#[pyo3(signature = (path, threads=None, shard=None, pandas=false))]
pub fn sweep<'py>(
    py: Python<'py>,
    path: PathBuf,
    threads: Option<usize>,
    shard: Option<(u64, u64)>,
    pandas: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some((k, n)) = shard {
        if n == 0 || k == 0 || k > n {
            return Err(PyValueError::new_err(format!(
                "`shard` = ({k}, {n}) is not allowed: expected (k, n) with 1 <= k <= n"
            )));
        }
    }
    let pool = pool(threads)?;
    let sweep_name = path.display().to_string();
    let sweep_text = read(&path)?;
    let sweep = Sweep::from_toml(&sweep_text, &sweep_name).map_err(scenario_error)?;
    let base_dir = path.parent().unwrap_or_else(|| Path::new(""));
    let base_path = base_dir.join(&sweep.scenario);
    let base_name = base_path.display().to_string();
    let base_text = std::fs::read_to_string(&base_path).map_err(|e| {
        ScenarioError::new_err(format!(
            "{sweep_name}: `scenario` = {:?}: cannot read {base_name}: {e}",
            sweep.scenario
        ))
    })?;
    let dir = base_path.parent().unwrap_or_else(|| Path::new("."));
    let base = py
        .detach(|| passim::SweepScenario::from_toml(&base_text, &base_name, dir))
        .map_err(scenario_error)?;
    let plan = SweepPlan::new(sweep, &sweep_name, base, &base_name, dir).map_err(scenario_error)?;
    let l = &plan.layout;
    let samples = l.sweep.shard_samples(shard);
    let width = passim::LaneWidth::from_env().map_err(|e| PyValueError::new_err(e.to_string()))?;
    let rows = py
        .detach(|| -> Result<Vec<SweepRow>, passim::SweepError> {
            pool.install(|| {
                let built = samples
                    .par_iter()
                    .map(|&k| plan.scenario(k))
                    .collect::<Result<Vec<_>, _>>()?;
                // As `passim sweep`: the paper's runs in batches of the kernel's lanes (each
                // run's result is the scalar loop's, bit for bit), a URDF robot's one by one,
                // rows in sample then run order.
                let batches = plan
                    .batches(built.len(), width)
                    .par_iter()
                    .map(|batch| plan.simulate_batch(&built, &samples, batch, width))
                    .collect::<Result<Vec<_>, _>>()?;
                let mut rows: Vec<SweepRow> = batches.into_iter().flatten().collect();
                rows.sort_by_key(|r| (r.sample, r.run));
                Ok(rows)
            })
        })
        .map_err(scenario_error)?;
    let table = samples_table(py, l, &rows)?;
    if pandas {
        dataframe(py, &table)
    } else {
        Ok(table.into_any())
    }
}

/// The columns of `samples.csv` for the rows of one sweep, whatever its robot.
fn samples_table<'py>(py: Python<'py>, l: &passim::SweepLayout, rows: &[SweepRow]) -> PyResult<Bound<'py, PyDict>> {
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
