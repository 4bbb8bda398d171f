//! The one mapping of core errors to Python exceptions: `RobotFileError` (a `ValueError`) for
//! robot files, `ValueError` for a configuration, `SimulationError` (a `RuntimeError`) for a
//! run that could not go on.

use crate::model::ModelError;
use crate::sim::SimError;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    _core,
    RobotFileError,
    PyValueError,
    "A robot description is invalid; the message names the source, joint and field."
);
create_exception!(
    _core,
    SimulationError,
    PyRuntimeError,
    "The simulation could not go on (for example a singular mass matrix or a non-finite state)."
);

impl From<ModelError> for PyErr {
    fn from(e: ModelError) -> PyErr {
        RobotFileError::new_err(e.to_string())
    }
}

impl From<SimError> for PyErr {
    fn from(e: SimError) -> PyErr {
        match e {
            SimError::Config(s) => PyValueError::new_err(s),
            other => SimulationError::new_err(other.to_string()),
        }
    }
}
