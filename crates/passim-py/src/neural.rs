//! The neural controllers of the paper's scenarios (`apbc-rbf`, `rbf`) for a user's own
//! loop: `Scenario.controller(name)` returns a [`PyNeuralController`]. Their weights
//! outnumber the fixed-size controllers' states, so they run as the library's
//! [`SampledController`] on the paper's model, as the closed loop runs them.

use numpy::PyArray1;
use passim::{DynController, MobileManipulator, SampledController};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{arg, out1, sample_times, Arg};

/// A neural controller of a paper scenario (`apbc-rbf`: `τ = Y α̂ + Ŵᵀ φ(x) − kd1 s − τ̂_p`;
/// `rbf`: `τ = Ŵᵀ φ(x) − kd1 s`), its network's centres over the run's reference, at its
/// initial state (`α̂` = the nominal parameters, `τ̂_p` = 0, `Ŵ` = 0): `step(t, q, v,
/// eta_d, v_d, a_d, dt)` as the other controllers.
#[pyclass(name = "NeuralController", module = "passim")]
pub struct PyNeuralController {
    pub(crate) inner: SampledController<MobileManipulator>,
    pub(crate) robot: MobileManipulator,
}

/// The named parts of a controller state `z`: `alpha_hat`, `tau_hat` (adaptive) and
/// `weights` (the network's, one row per coordinate's network, flattened) into `d`.
pub(crate) fn neural_state(
    d: &Bound<'_, PyDict>,
    controller: &DynController,
    z: &[f64],
    n_alpha: usize,
    n: usize,
) -> PyResult<()> {
    let py = d.py();
    let weights_from = match controller {
        DynController::ApbcRbf { .. } => {
            d.set_item("alpha_hat", out1(py, z[..n_alpha].to_vec()))?;
            d.set_item("tau_hat", out1(py, z[n_alpha..n_alpha + n].to_vec()))?;
            n_alpha + n
        }
        DynController::Rbf { .. } => 0,
        _ => return Ok(()),
    };
    d.set_item("weights", out1(py, z[weights_from..].to_vec()))?;
    Ok(())
}

#[pymethods]
impl PyNeuralController {
    /// The controller's short name: `apbc-rbf` or `rbf`.
    #[getter]
    fn name(&self) -> &'static str {
        self.inner.controller().name()
    }

    /// Back to the initial internal state.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The internal state: `alpha_hat`, `tau_hat` (for `apbc-rbf`) and `weights` (`Ŵ`,
    /// flattened).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        neural_state(&d, self.inner.controller(), self.inner.state(), passim::N_ALPHA, 4)?;
        Ok(d)
    }

    /// One sample at time `t` (s): `q` = η and `v` its rates (measured), the reference
    /// `eta_d`, `v_d`, `a_d` (4 entries each); the internal state then advances over `dt`
    /// (s) with its rate at `t` held, and back into a projection's set.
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
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (_, dt) = sample_times(t, dt)?;
        let (q, v) = (arg("q", &q, 4)?, arg("v", &v, 4)?);
        let (eta_d, v_d, a_d) = (arg("eta_d", &eta_d, 4)?, arg("v_d", &v_d, 4)?, arg("a_d", &a_d, 4)?);
        let tau = self.inner.step(&self.robot, &q, &v, &eta_d, &v_d, &a_d, dt);
        Ok(out1(py, tau.to_vec()))
    }

    fn __repr__(&self) -> String {
        format!("NeuralController({:?})", self.inner.controller().name())
    }
}
