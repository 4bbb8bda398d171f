//! `Simulation`: a closed loop held in Rust, run with the GIL released.

use super::config::*;
use super::convert::*;
use super::robot::PyRobot;
use crate::sim::{Simulation, StopReason};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyDictMethods};

/// A closed-loop simulation held in Rust: configuration and complete state. `run` advances it
/// to a time or an event with the GIL released; it can be reconfigured and continued.
#[pyclass(name = "Simulation", module = "faultarm._core")]
pub struct PySimulation {
    sim: Option<Simulation>,
}

impl PySimulation {
    fn sim(&mut self) -> PyResult<&mut Simulation> {
        self.sim
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("the simulation is being run in another thread"))
    }
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (robot, config, x0, z0, residual_robot=None))]
    fn new(
        robot: &PyRobot,
        config: &Bound<'_, PyDict>,
        x0: PyReadonlyArray1<'_, f64>,
        z0: PyReadonlyArray1<'_, f64>,
        residual_robot: Option<&PyRobot>,
    ) -> PyResult<Self> {
        let n = robot.model.n();
        let res_model = residual_robot.map_or_else(|| robot.model.clone(), |r| r.model.clone());
        let cfg = config_from(&robot.model, config, res_model)?;
        let x0 = vec_arg(&x0, "x0", 2 * n)?;
        let nz = cfg.observer.nz();
        let z0 = vec_arg(&z0, "z0", nz)?;
        Ok(PySimulation {
            sim: Some(Simulation::new(robot.model.clone(), cfg, &x0, &z0)?),
        })
    }

    /// Advance to `t_end` (s) or the first event asked for. Returns (record dict, reason).
    #[pyo3(signature = (t_end, stop_on_detection=false, stop_on_isolation=false))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        t_end: f64,
        stop_on_detection: bool,
        stop_on_isolation: bool,
    ) -> PyResult<(Bound<'py, PyDict>, &'static str)> {
        if !t_end.is_finite() {
            return Err(PyValueError::new_err("t_end: must be finite"));
        }
        let mut sim = self.sim.take().ok_or_else(|| {
            PyRuntimeError::new_err("the simulation is being run in another thread")
        })?;
        let n = sim.n();
        let (sim, out) = py.detach(move || {
            let out = sim.run(t_end, stop_on_detection, stop_on_isolation);
            (sim, out)
        });
        self.sim = Some(sim);
        let (rec, reason) = out?;
        let reason = match reason {
            StopReason::EndTime => "end_time",
            StopReason::Detection => "detection",
            StopReason::Isolation => "isolation",
        };
        Ok((record_to_py(py, rec, n)?, reason))
    }

    /// Apply the brake of joint `joint0` (0-based) now.
    fn brake(&mut self, joint0: usize) -> PyResult<()> {
        Ok(self.sim()?.brake(joint0)?)
    }

    /// Declare the sensor of joint `joint0` (0-based) faulty for the residual generators.
    fn exclude_sensor(&mut self, joint0: usize) -> PyResult<()> {
        Ok(self.sim()?.exclude_sensor(joint0)?)
    }

    /// New controller, linear observer (with state `z`) and decision configuration.
    fn reconfigure(
        &mut self,
        controller: &Bound<'_, PyDict>,
        observer: &Bound<'_, PyDict>,
        z: PyReadonlyArray1<'_, f64>,
        decision: &Bound<'_, PyDict>,
    ) -> PyResult<()> {
        let sim = self.sim()?;
        let n = sim.n();
        let c = controller_from(controller, n)?;
        let o = observer_from(observer, n)?;
        let z = vec_arg(&z, "z", o.nz())?;
        let d = decision_from(decision, n)?;
        Ok(sim.reconfigure(c, o, &z, d)?)
    }

    #[getter]
    fn t(&mut self) -> PyResult<f64> {
        Ok(self.sim()?.t)
    }

    #[getter]
    fn x<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.sim()?.x.clone().into_pyarray(py))
    }

    #[getter]
    fn z<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.sim()?.z.as_slice().to_vec().into_pyarray(py))
    }

    #[getter]
    fn brakes(&mut self) -> PyResult<Vec<bool>> {
        Ok(self.sim()?.brakes.clone())
    }

    /// Detection, isolation and every threshold crossing so far (joints 0-based here).
    fn events<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.sim()?;
        let d = PyDict::new(py);
        let dec = &sim.decision;
        match dec.detection {
            Some(det) => d.set_item("detection", (det.t, det.family.name(), det.channel))?,
            None => d.set_item("detection", py.None())?,
        }
        d.set_item(
            "isolation",
            dec.isolation.map(|x| (x.t, x.class.name(), x.joint)),
        )?;
        d.set_item(
            "confirmed",
            dec.confirmed.map(|x| (x.t, x.class.name(), x.joint)),
        )?;
        let crossings: Vec<(f64, &str, usize, bool)> = dec
            .crossings
            .iter()
            .map(|c| (c.t, c.family.name(), c.channel, c.rising))
            .collect();
        d.set_item("crossings", crossings)?;
        Ok(d)
    }
}
