//! The one mapping of core errors to Python exceptions. The exception classes are Python's
//! (`faultarm.errors`, so that they pickle by reference and reach a worker's parent as
//! themselves): `RobotFileError` (a `ValueError`) for robot files, `ArgumentError` (a
//! `ValueError`) for a configuration or an argument, `SimulationError` (a `RuntimeError`) for a run that could not
//! start (its limits) or go on (it diverged), `KeyboardInterrupt` for a run stopped by Ctrl-C
//! (raised by Python's signal handler, passed on as is).

use crate::model::ModelError;
use crate::sim::SimError;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;

pyo3::import_exception!(faultarm.errors, ArgumentError);
pyo3::import_exception!(faultarm.errors, RobotFileError);
pyo3::import_exception!(faultarm.errors, SimulationError);

impl From<ModelError> for PyErr {
    fn from(e: ModelError) -> PyErr {
        RobotFileError::new_err(e.to_string())
    }
}

impl From<SimError> for PyErr {
    fn from(e: SimError) -> PyErr {
        match e {
            SimError::Config(s) => ArgumentError::new_err(s),
            SimError::Interrupted(_) => PyKeyboardInterrupt::new_err(e.to_string()),
            other => SimulationError::new_err(other.to_string()),
        }
    }
}
