//! The only module that knows PyO3: one file per Python class or function (`robot`,
//! `simulation`, `batch`), one error mapping (`errors`), the conversions of arguments and
//! results (`convert`, `config`); GIL release.
//!
//! Arrays cross the boundary once per call; every argument is checked for shape and finiteness
//! at the entry, and errors name the argument.

mod batch;
mod config;
mod convert;
mod errors;
mod robot;
mod simulation;

use batch::run_batch;
use errors::{RobotFileError, SimulationError};
use pyo3::prelude::*;
use robot::PyRobot;
use simulation::PySimulation;

/// The core's fault models: (name, class, parameter name or None, SI unit or None), in the
/// core's order.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn fault_kinds() -> Vec<(
    &'static str,
    &'static str,
    Option<&'static str>,
    Option<&'static str>,
)> {
    crate::faults::FAULT_MODELS
        .iter()
        .map(|m| (m.name, m.class, m.parameter, m.unit))
        .collect()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRobot>()?;
    m.add_class::<PySimulation>()?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(fault_kinds, m)?)?;
    // aliases of the classes of `faultarm.errors` (where they are defined, so they pickle)
    m.add("RobotFileError", m.py().get_type::<RobotFileError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
