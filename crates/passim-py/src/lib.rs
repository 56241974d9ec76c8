//! Python bindings of passim (`import passim`): the models, scenarios, controllers and
//! sweeps of the library, with NumPy arrays in and out.
//!
//! A thin layer: every number comes from the library (`passim`), and the columns of a
//! run's table from [`passim::study::table`], the same place the CSV of `passim run` takes them
//! from. The Python API is described in `python/passim/__init__.pyi`.

mod arrays;
mod controller;
mod neural;
mod robot;
mod study;
mod view;

use pyo3::prelude::*;

pyo3::create_exception!(
    passim,
    ScenarioError,
    pyo3::exceptions::PyValueError,
    "A scenario or sweep file that cannot be read or is not valid; the message names the file, the key and the \
     allowed range."
);

/// The native module, re-exported by the `passim` package.
#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<study::PyScenario>()?;
    m.add_class::<study::PyRunResult>()?;
    m.add_class::<controller::PyController>()?;
    // One scenario class and one controller class for every robot; the names of the
    // earlier per-kind classes stay as aliases so that `isinstance` checks written
    // against them keep working.
    m.add("UrdfScenario", m.getattr("Scenario")?)?;
    m.add("UrdfController", m.getattr("Controller")?)?;
    m.add("NeuralController", m.getattr("Controller")?)?;
    m.add("TaskController", m.getattr("Controller")?)?;
    m.add_class::<controller::PyPid>()?;
    m.add_class::<controller::PyPassivityBased>()?;
    m.add_class::<controller::PyAdaptivePassivity>()?;
    m.add_class::<controller::PyComputedTorque>()?;
    m.add_function(wrap_pyfunction!(study::load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(study::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(study::animate, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
