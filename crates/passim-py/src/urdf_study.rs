//! `passim.UrdfScenario`: a scenario whose robot is read from a URDF file
//! (`[model] urdf = "…"`), returned by `passim.load_scenario` for such files. Its runs
//! are simulated by the library's general closed loop with the GIL released; the
//! columns of a run's table are those of `passim run`'s CSV for the same file
//! ([`passim::table::dyn_columns`]), named by joint.

use std::path::Path;
use std::sync::Arc;

use numpy::PyArray1;
use passim::{DynRecord, Outcome, Status, UrdfScenario};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::study::{pool, scenario_error, PyRunResult};

/// Reads and validates the URDF scenario in `text` (the file at `path`).
pub fn load(py: Python<'_>, path: &Path, text: &str) -> PyResult<PyUrdfScenario> {
    let file = path.display().to_string();
    let dir = path.parent().unwrap_or_else(|| Path::new(".")).to_path_buf();
    let scenario = py
        .detach(|| UrdfScenario::from_toml(text, &file, &dir))
        .map_err(scenario_error)?;
    Ok(PyUrdfScenario {
        inner: Arc::new(scenario),
        file,
    })
}

/// The runs of a study on a robot read from a URDF file.
#[pyclass(name = "UrdfScenario", module = "passim", frozen)]
pub struct PyUrdfScenario {
    inner: Arc<UrdfScenario>,
    file: String,
}

/// One simulated run.
struct Simulated {
    index: usize,
    outcome: Outcome,
    records: Vec<DynRecord>,
}

fn simulate(scenario: &UrdfScenario, index: usize) -> Result<Simulated, String> {
    let sim = &scenario.file.simulation;
    let mut records = Vec::with_capacity((sim.horizon / sim.output_interval) as usize + 1);
    let mut collect = |r: &DynRecord| records.push(r.clone());
    let outcome = scenario
        .simulate(index, &mut collect)
        .map_err(|e| format!("{}: run {}: {e}", scenario.source, scenario.file.runs[index].name))?;
    Ok(Simulated {
        index,
        outcome,
        records,
    })
}

impl PyUrdfScenario {
    fn index(&self, name: &str) -> PyResult<usize> {
        self.inner.run_index(name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "{}: no run `{name}` (runs: {})",
                self.file,
                self.runs().join(", ")
            ))
        })
    }

    fn result(&self, py: Python<'_>, s: Simulated) -> PyResult<PyRunResult> {
        let columns = passim::table::dyn_columns(
            self.inner.robot.coordinates(),
            &self.inner.robot.parameter_names(),
            s.records.first(),
        );
        let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(s.records.len()); columns.len()];
        for r in &s.records {
            let mut k = 0;
            let _ = passim::table::dyn_try_values::<()>(r, |v| {
                if let Some(c) = cols.get_mut(k) {
                    c.push(v);
                }
                k += 1;
                Ok(())
            });
        }
        let data = PyDict::new(py);
        for (name, values) in columns.iter().zip(cols) {
            data.set_item(name, PyArray1::from_vec(py, values))?;
        }
        let (status, diverged_at, reason) = match s.outcome.status {
            Status::Completed => ("completed", None, None),
            Status::Diverged { t, reason } => ("diverged", Some(t), Some(reason.to_string())),
        };
        Ok(PyRunResult::new(
            self.inner.file.runs[s.index].name.clone(),
            self.inner.controllers[s.index].name().to_string(),
            status.to_string(),
            diverged_at,
            reason,
            s.outcome.steps,
            data.unbind(),
        ))
    }
}

#[pymethods]
impl PyUrdfScenario {
    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.file.name
    }

    /// The names of the runs, in the file's order.
    #[getter]
    fn runs(&self) -> Vec<String> {
        self.inner.file.runs.iter().map(|r| r.name.clone()).collect()
    }

    /// The names of the reduced coordinates η (wheels, then the other joints), in order.
    #[getter]
    fn coordinates(&self) -> Vec<String> {
        self.inner.robot.coordinates().to_vec()
    }

    /// The scenario's robot with its nominal (URDF) parameters.
    #[getter]
    fn robot(&self) -> crate::robot::PyRobot {
        crate::robot::PyRobot {
            model: crate::robot::Model::Urdf(Box::new(self.inner.robot.clone())),
        }
    }

    /// Simulates the run called `name` (the GIL is released meanwhile).
    fn simulate(&self, py: Python<'_>, name: &str) -> PyResult<PyRunResult> {
        let index = self.index(name)?;
        let scenario = Arc::clone(&self.inner);
        let s = py
            .detach(move || simulate(&scenario, index))
            .map_err(PyValueError::new_err)?;
        self.result(py, s)
    }

    /// Simulates every run, on `threads` worker threads (default: all cores); results in
    /// the scenario's order, identical whatever the number of threads.
    #[pyo3(signature = (threads=None))]
    fn simulate_all(&self, py: Python<'_>, threads: Option<usize>) -> PyResult<Vec<PyRunResult>> {
        let pool = pool(threads)?;
        let scenario = Arc::clone(&self.inner);
        let all: Result<Vec<Simulated>, String> = py.detach(move || {
            pool.install(|| {
                (0..scenario.file.runs.len())
                    .into_par_iter()
                    .map(|i| simulate(&scenario, i))
                    .collect()
            })
        });
        all.map_err(PyValueError::new_err)?
            .into_iter()
            .map(|s| self.result(py, s))
            .collect()
    }

    /// Controllers in a user's own loop are not yet available for URDF robots.
    fn controller(&self, name: &str) -> PyResult<Py<PyAny>> {
        self.index(name)?;
        Err(PyValueError::new_err(format!(
            "{}: run `{name}`: controllers with `step` run on the built-in models only; \
             simulate URDF runs with `simulate` (the library's closed loop)",
            self.file
        )))
    }

    fn __repr__(&self) -> String {
        format!("UrdfScenario({:?}, runs={:?})", self.inner.file.name, self.runs())
    }
}
