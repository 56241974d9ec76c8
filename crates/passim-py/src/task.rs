//! The task-space controllers of the paper's scenarios (`task-pbc`, `task-apbc`) for a
//! user's own loop: `Scenario.controller(name)` returns a [`PyTaskController`], the
//! library's [`SampledController`] on the paper's model (as the closed loop runs them). A
//! sample needs the time (the task reference's) and the base pose (the frame's position).

use numpy::PyArray1;
use passim::{DynController, MobileManipulator, SampledController};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{arg, out1, sample_times, state_dict, Arg, StateKind};

/// A task-space controller of a paper scenario (`task-pbc`, `task-apbc`), at its initial
/// state (`α̂` = the nominal parameters, `τ̂_p` = 0): `step(t, base, q, v, eta_d, v_d, a_d,
/// dt)`, with the base pose `base = [x, y, θ]` as well as the other controllers' arguments.
#[pyclass(name = "TaskController", module = "passim")]
pub struct PyTaskController {
    pub(crate) inner: SampledController<MobileManipulator>,
    pub(crate) robot: MobileManipulator,
}

/// The base pose `[x, y, θ]` of a sample.
pub(crate) fn base_pose(base: &Arg<'_>) -> PyResult<[f64; 3]> {
    let b = arg("base", base, 3)?;
    Ok([b[0], b[1], b[2]])
}

#[pymethods]
impl PyTaskController {
    /// The controller's short name: `task-pbc` or `task-apbc`.
    #[getter]
    fn name(&self) -> &'static str {
        self.inner.controller().name()
    }

    /// The frame whose position the controller tracks.
    #[getter]
    fn frame(&self) -> String {
        match self.inner.controller() {
            DynController::TaskPbc { task, .. } | DynController::TaskApbc { task, .. } => task.frame.clone(),
            _ => String::new(),
        }
    }

    /// Back to the initial internal state.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The internal state: `alpha_hat` and `tau_hat` (`task-apbc`); empty for `task-pbc`.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let kind = match self.inner.controller() {
            DynController::TaskApbc { .. } => StateKind::Adaptive,
            _ => StateKind::None,
        };
        state_dict(py, kind, self.inner.state(), passim::N_ALPHA)
    }

    /// One sample at time `t` (s): the base pose `base = [x, y, θ]` (m, m, rad; world),
    /// `q` = η and `v` its rates (measured), the joint-space (null-space) reference
    /// `eta_d`, `v_d`, `a_d` (4 entries each); the internal state then advances over `dt`
    /// (s) with its rate at `t` held.
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        base: Arg<'py>,
        q: Arg<'py>,
        v: Arg<'py>,
        eta_d: Arg<'py>,
        v_d: Arg<'py>,
        a_d: Arg<'py>,
        dt: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (t, dt) = sample_times(t, dt)?;
        let base = base_pose(&base)?;
        let (q, v) = (arg("q", &q, 4)?, arg("v", &v, 4)?);
        let (eta_d, v_d, a_d) = (arg("eta_d", &eta_d, 4)?, arg("v_d", &v_d, 4)?, arg("a_d", &a_d, 4)?);
        let tau = self
            .inner
            .step_task(&self.robot, t, base, &q, &v, &eta_d, &v_d, &a_d, dt);
        Ok(out1(py, tau.to_vec()))
    }

    fn __repr__(&self) -> String {
        format!(
            "TaskController({:?}, frame={:?})",
            self.inner.controller().name(),
            self.frame()
        )
    }
}
