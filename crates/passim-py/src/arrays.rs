//! NumPy arrays in and out: arguments checked for their length and for finite entries,
//! with the argument's name in the message.

use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A 1-D argument (anything NumPy turns into floats).
pub type Arg<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;

/// The entries of `values`, refused unless there are `len` of them, all finite.
pub fn vector(name: &str, values: &[f64], len: usize) -> PyResult<Vec<f64>> {
    if values.len() != len {
        return Err(PyValueError::new_err(format!(
            "`{name}` has {} entries; expected {len}",
            values.len()
        )));
    }
    finite(name, values)?;
    Ok(values.to_vec())
}

/// The entries of the array argument `arg`, as [`vector`].
pub fn arg(name: &str, arg: &Arg<'_>, len: usize) -> PyResult<Vec<f64>> {
    let view = arg.as_array();
    let values: Vec<f64> = view.iter().copied().collect();
    vector(name, &values, len)
}

/// Refuses a non-finite entry of `values`.
pub fn finite(name: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(PyValueError::new_err(format!(
            "`{name}[{i}]` = {} is not allowed: expected a finite number",
            values[i]
        ))),
        None => Ok(()),
    }
}

/// Refuses a non-finite scalar.
pub fn scalar(name: &str, value: f64) -> PyResult<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(PyValueError::new_err(format!(
            "`{name}` = {value} is not allowed: expected a finite number"
        )))
    }
}

/// The time `t` and sample interval `dt` of a controller step: both finite, `dt >= 0`.
pub fn sample_times(t: f64, dt: f64) -> PyResult<(f64, f64)> {
    let t = scalar("t", t)?;
    let dt = scalar("dt", dt)?;
    if dt < 0.0 {
        return Err(PyValueError::new_err(format!(
            "`dt` = {dt} is not allowed: expected a finite number >= 0"
        )));
    }
    Ok((t, dt))
}

/// The internal state of a controller as a dict: `integral` for PID, `alpha_hat` (the
/// first `n_alpha` entries of `z`) and `tau_hat` (the rest) for the adaptive law, empty
/// for the laws without state.
pub fn state_dict<'py>(py: Python<'py>, kind: StateKind, z: &[f64], n_alpha: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match kind {
        StateKind::Integral => d.set_item("integral", out1(py, z.to_vec()))?,
        StateKind::Adaptive => {
            d.set_item("alpha_hat", out1(py, z[..n_alpha].to_vec()))?;
            d.set_item("tau_hat", out1(py, z[n_alpha..].to_vec()))?;
        }
        StateKind::None => {}
    }
    Ok(d)
}

/// Which internal state a control law has (see [`state_dict`]).
pub enum StateKind {
    /// PID: the integral of the tracking error.
    Integral,
    /// Adaptive passivity-based: `α̂` then `τ̂_p`.
    Adaptive,
    /// No internal state.
    None,
}

/// A 1-D NumPy array of `values`.
pub fn out1<'py>(py: Python<'py>, values: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, values)
}

/// A `rows × cols` NumPy array whose entry `(i, j)` is `at(i, j)`.
pub fn out2<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    at: impl Fn(usize, usize) -> f64,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows, cols), |(i, j)| at(i, j)).into_pyarray(py)
}
