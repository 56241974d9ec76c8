//! The internal state of the neural controllers (`apbc-rbf`, `rbf`) as Python sees it
//! (`Controller.state`). Their weights outnumber the fixed-size controllers' states, so
//! on the paper's models they run as the library's `SampledController`, as the closed
//! loop runs them.

use passim::DynController;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::out1;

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
