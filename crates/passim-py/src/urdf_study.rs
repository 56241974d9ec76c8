//! `passim.UrdfScenario`: a scenario whose robot is read from a URDF file
//! (`[model] urdf = "…"`), returned by `passim.load_scenario` for such files. Its runs
//! are simulated by the library's general closed loop with the GIL released; the
//! columns of a run's table are those of `passim run`'s CSV for the same file
//! ([`passim::table::dyn_columns`]), named by joint.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use numpy::PyArray1;
use passim::{DynController, DynRecord, Outcome, RobotModel, SampledController, Status, UrdfRobot, UrdfScenario};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{arg, out1, sample_times, state_dict, Arg, StateKind};
use rayon::prelude::*;

use crate::study::{pool, scenario_error, PyRunResult, Reference};
use crate::view::{Options, Origin};

/// Reads and validates the URDF scenario in `text` (the file at `path`).
pub fn load(py: Python<'_>, path: &Path, text: &str) -> PyResult<PyUrdfScenario> {
    let file = path.display().to_string();
    let dir = path.parent().unwrap_or_else(|| Path::new(".")).to_path_buf();
    let scenario = py
        .detach(|| UrdfScenario::from_toml(text, &file, &dir))
        .map_err(scenario_error)?;
    let urdf = UrdfScenario::urdf_path(&scenario.file, &dir);
    Ok(PyUrdfScenario {
        inner: Arc::new(scenario),
        file,
        urdf,
    })
}

/// The runs of a study on a robot read from a URDF file.
#[pyclass(name = "UrdfScenario", module = "passim", frozen)]
pub struct PyUrdfScenario {
    inner: Arc<UrdfScenario>,
    file: String,
    /// The URDF file (meshes of relative paths are found from its folder).
    urdf: PathBuf,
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
            self.origin(),
        ))
    }

    fn origin(&self) -> Origin {
        Origin::Urdf {
            scenario: Arc::clone(&self.inner),
            file: self.file.clone(),
            urdf: self.urdf.clone(),
        }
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

    /// The controller sampling period (s) of `[simulation] sample_period`; 0 for
    /// continuous-time control.
    #[getter]
    fn sample_period(&self) -> f64 {
        self.inner.file.simulation.sample_period
    }

    /// The reference at time `t` (s): `(eta_d, v_d, a_d)`, the desired coordinates, rates
    /// and accelerations in the order of `coordinates` (the wheels at the constant rates
    /// of the base's path).
    fn reference<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Reference<'py>> {
        let t = crate::arrays::scalar("t", t)?;
        let n = self.inner.robot.n();
        let base = &self.inner.reference.base;
        let rates = self.inner.robot.wheel_rates(base.speed, base.yaw_rate);
        let (mut eta, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.inner.reference.sample_into(t, rates, &mut eta, &mut v, &mut a);
        Ok((
            PyArray1::from_vec(py, eta),
            PyArray1::from_vec(py, v),
            PyArray1::from_vec(py, a),
        ))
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

    /// The controller of the run called `name`, on the scenario's robot with its nominal
    /// (URDF) parameters, at its initial state, for a user's own loop.
    fn controller(&self, name: &str) -> PyResult<PyUrdfController> {
        let index = self.index(name)?;
        let robot = self.inner.robot.clone();
        let inner = SampledController::new(&robot, self.inner.controllers[index].clone(), robot.parameters())
            .map_err(|e| PyValueError::new_err(format!("{}: run `{name}`: {e}", self.file)))?;
        Ok(PyUrdfController {
            inner,
            robot: Box::new(robot),
        })
    }

    /// Simulates the runs `runs` (every run by default; each once, in the given order) on
    /// `threads` worker threads and writes their 3-D replay to `path`: the page of
    /// `passim view` for an output directory of the same runs, the robot drawn from its
    /// URDF (`mesh_paths` hold its `package://` meshes).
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
        let all: Result<Vec<Simulated>, String> =
            py.detach(move || pool.install(|| indices.into_par_iter().map(|i| simulate(&scenario, i)).collect()));
        let results = all
            .map_err(PyValueError::new_err)?
            .into_iter()
            .map(|s| self.result(py, s))
            .collect::<PyResult<Vec<_>>>()?;
        crate::view::write(py, &self.origin(), &results.iter().collect::<Vec<_>>(), &options)
    }

    fn __repr__(&self) -> String {
        format!("UrdfScenario({:?}, runs={:?})", self.inner.file.name, self.runs())
    }
}

/// A run's controller on a URDF robot, as a sampled-data controller for a user's own loop
/// (`UrdfScenario.controller(name)`): `step(t, q, v, eta_d, v_d, a_d, dt)` computes the
/// torque from the state and reference at `t`, advances the internal state over `dt` with
/// its rate at `t` held, and returns the torque, to be held over `dt` by the caller.
/// Arrays have one entry per coordinate (`UrdfScenario.coordinates`).
#[pyclass(name = "UrdfController", module = "passim")]
pub struct PyUrdfController {
    inner: SampledController<UrdfRobot>,
    robot: Box<UrdfRobot>,
}

#[pymethods]
impl PyUrdfController {
    /// The controller's short name: `pid`, `pbc`, `apbc`, `computed-torque`, `apbc-rbf`
    /// or `rbf`.
    #[getter]
    fn name(&self) -> &'static str {
        self.inner.controller().name()
    }

    /// Back to the initial internal state (zero integral, `α̂` = the nominal parameters,
    /// `τ̂_p` = 0).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The internal state: `integral` (PID), `alpha_hat` and `tau_hat` (adaptive
    /// passivity-based), and `weights` (`Ŵ`, flattened) for the neural controllers; empty
    /// for the laws without state.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n_alpha = self.robot.parameter_names().len();
        let kind = match self.inner.controller() {
            DynController::Pid { .. } => StateKind::Integral,
            DynController::Apbc { .. } | DynController::TaskApbc { .. } => StateKind::Adaptive,
            c @ (DynController::ApbcRbf { .. } | DynController::Rbf { .. }) => {
                let d = PyDict::new(py);
                crate::neural::neural_state(&d, c, self.inner.state(), n_alpha, self.robot.n())?;
                return Ok(d);
            }
            _ => StateKind::None,
        };
        state_dict(py, kind, self.inner.state(), n_alpha)
    }

    /// One sample at time `t` (s): `q` = η and `v` its rates (measured), the reference
    /// `eta_d`, `v_d`, `a_d`; the internal state then advances over `dt` (s). A
    /// task-space controller (`task-pbc`, `task-apbc`) also needs the root frame's pose
    /// `base = [x, y, θ]` (world); the other controllers ignore it.
    #[pyo3(signature = (t, q, v, eta_d, v_d, a_d, dt, base=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: Arg<'py>,
        v: Arg<'py>,
        eta_d: Arg<'py>,
        v_d: Arg<'py>,
        a_d: Arg<'py>,
        dt: f64,
        base: Option<Arg<'py>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (t, dt) = sample_times(t, dt)?;
        let n = self.robot.n();
        let (q, v) = (arg("q", &q, n)?, arg("v", &v, n)?);
        let (eta_d, v_d, a_d) = (arg("eta_d", &eta_d, n)?, arg("v_d", &v_d, n)?, arg("a_d", &a_d, n)?);
        let base = match (&base, self.inner.is_task()) {
            (Some(b), _) => crate::task::base_pose(b)?,
            (None, false) => [0.0; 3],
            (None, true) => {
                return Err(PyValueError::new_err(format!(
                    "`{}` needs the base pose: step(..., base=[x, y, theta])",
                    self.inner.controller().name()
                )))
            }
        };
        let tau = self
            .inner
            .step_task(&self.robot, t, base, &q, &v, &eta_d, &v_d, &a_d, dt);
        Ok(out1(py, tau.to_vec()))
    }

    fn __repr__(&self) -> String {
        format!("UrdfController({:?})", self.inner.controller())
    }
}
