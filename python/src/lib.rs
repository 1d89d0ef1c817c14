//! The native module of the `physrc` Python package: the physrc command
//! line run in-process, and a component's variable table. The Python layer
//! (`physrc/__init__.py`) only moves numpy arrays to and from the files
//! those commands read and write, so every number is computed by the same
//! code as the CLI's (docs/python.md).

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// Runs `physrc ARGS…` in this process; True on exit status 0, a
/// RuntimeError with physrc's message on failure.
#[pyfunction]
fn command(py: Python<'_>, args: Vec<String>) -> PyResult<bool> {
    py.allow_threads(|| physrc::cli::run_command(&args))
        .map_err(PyRuntimeError::new_err)
}

/// The variable table of component `plugin` as JSON (as `physrc inspect
/// --json` gives it).
#[pyfunction]
fn variables(plugin: &str) -> PyResult<String> {
    let search = physrc::plugin::SearchPath::standard(None);
    let component = physrc::catalog::resolve(&search, plugin)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    serde_json::to_string(&component.desc().variables)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The output folder of a scenario run without `--output`.
#[pyfunction]
fn output_dir(scenario: &str) -> PyResult<String> {
    let scenario = physrc::scenario::Scenario::load(std::path::Path::new(scenario))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(scenario.output_dir().to_string_lossy().into_owned())
}

/// Where this source tree's `cargo build --release` puts the plugins.
#[pyfunction]
fn build_plugin_dir() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../target/release").to_string()
}

#[pymodule]
fn _physrc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(command, m)?)?;
    m.add_function(wrap_pyfunction!(variables, m)?)?;
    m.add_function(wrap_pyfunction!(build_plugin_dir, m)?)?;
    m.add_function(wrap_pyfunction!(output_dir, m)?)?;
    Ok(())
}
