//! `cosim._cosim`: the native half of the Python package (`import cosim`). It owns the
//! conversions between Python and the library: scenario runs and studies (run with the GIL
//! released), Python control laws as registry entries ([`law`]), the controller's analytic model
//! and the ideal impedance for laws written in NumPy ([`model`]), and the library's typed
//! errors as Python exceptions (this file). The Python API around it is `python/cosim/`.

#![deny(unsafe_code)]

use pyo3::prelude::*;

mod arrays;
mod errors;
mod law;
mod model;
mod run;
mod studies;

pub(crate) use errors::Failure;

/// Converts a JSON document to Python objects (through the standard `json` module, so floats
/// round-trip exactly: serde_json writes the shortest representation, Python reads it back).
pub(crate) fn json_to_py(py: Python<'_>, text: &str) -> PyResult<Py<PyAny>> {
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// Converts a Python object (dicts, lists, numbers, strings) to a JSON value.
pub(crate) fn py_to_json(obj: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    let py = obj.py();
    let text: String = py
        .import("json")?
        .call_method1("dumps", (obj,))?
        .extract()?;
    serde_json::from_str(&text)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("not a JSON document: {e}")))
}

#[pymodule]
fn _cosim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::add(m)?;
    m.add("MUJOCO_VERSION", cosim::mj::version_string())?;
    m.add_class::<arrays::Sensed>()?;
    m.add_class::<model::ControllerModel>()?;
    m.add_class::<model::IdealImpedance>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(model::controller_model, m)?)?;
    m.add_function(wrap_pyfunction!(law::register, m)?)?;
    m.add_function(wrap_pyfunction!(law::controllers, m)?)?;
    m.add_function(wrap_pyfunction!(studies::compare, m)?)?;
    m.add_function(wrap_pyfunction!(studies::margin, m)?)?;
    m.add_function(wrap_pyfunction!(studies::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(studies::verify, m)?)?;
    m.add_function(wrap_pyfunction!(studies::inspect, m)?)?;
    m.add_function(wrap_pyfunction!(studies::benchmark, m)?)?;
    Ok(())
}
