//! The only file that knows PyO3: conversions, errors, GIL release.
//!
//! Arrays cross the boundary once per call; every argument is checked for shape and finiteness
//! at the entry, and errors name the argument.

use crate::dynamics::{self, Data};
use crate::kinematics;
use crate::model::{self, Model, ModelError};
use crate::plant::Plant;
use nalgebra::DMatrix;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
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

/// A 1-D float argument of length `n`, all finite.
pub(crate) fn vec_arg(a: &PyReadonlyArray1<'_, f64>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = a.as_array().iter().copied().collect();
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "{name}: expected shape ({n},), got ({},)",
            v.len()
        )));
    }
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}: element {k} is not finite ({})",
            v[k]
        )));
    }
    Ok(v)
}

/// A 2-D float argument of shape (rows?, cols), all finite, returned row-major.
pub(crate) fn mat_arg(
    a: &PyReadonlyArray2<'_, f64>,
    name: &str,
    rows: Option<usize>,
    cols: usize,
) -> PyResult<(usize, Vec<f64>)> {
    let arr = a.as_array();
    let (r, c) = arr.dim();
    if c != cols || rows.is_some_and(|rr| rr != r) {
        let want = rows.map_or("steps".to_string(), |rr| rr.to_string());
        return Err(PyValueError::new_err(format!(
            "{name}: expected shape ({want}, {cols}), got ({r}, {c})"
        )));
    }
    let v: Vec<f64> = arr.iter().copied().collect();
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}: element ({}, {}) is not finite ({})",
            k / cols,
            k % cols,
            v[k]
        )));
    }
    Ok((r, v))
}

pub(crate) fn dmatrix_to_py<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

pub(crate) fn rows_to_py<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    v: Vec<f64>,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_vec((rows, cols), v)
        .expect("consistent shape")
        .into_pyarray(py)
}

/// Compiled robot model: geometry, inertias and motors, with the dynamics algorithms.
#[pyclass(name = "Robot", module = "faultarm._core", frozen)]
pub struct PyRobot {
    pub(crate) model: Model,
}

impl PyRobot {
    fn q(&self, a: &PyReadonlyArray1<'_, f64>, name: &str) -> PyResult<Vec<f64>> {
        vec_arg(a, name, self.model.n())
    }
}

#[pymethods]
impl PyRobot {
    /// Parse a TOML robot description; `source` names it in error messages.
    #[staticmethod]
    fn from_toml(text: &str, source: &str) -> PyResult<Self> {
        Ok(PyRobot {
            model: Model::from_toml_str(text, source)?,
        })
    }

    /// Parse the same structure as JSON (how dicts arrive from Python).
    #[staticmethod]
    fn from_json(text: &str, source: &str) -> PyResult<Self> {
        Ok(PyRobot {
            model: Model::from_json_str(text, source)?,
        })
    }

    /// TOML text of an embedded robot, or None.
    #[staticmethod]
    fn embedded(name: &str) -> Option<&'static str> {
        model::embedded(name)
    }

    fn to_toml(&self) -> String {
        self.model.to_toml_string()
    }

    fn to_json(&self) -> String {
        self.model.to_json_string()
    }

    #[getter]
    fn name(&self) -> String {
        self.model.spec.name.clone()
    }

    #[getter]
    fn n(&self) -> usize {
        self.model.n()
    }

    /// Motor and limit parameters as arrays (n,): a dict of name -> array.
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let d = pyo3::types::PyDict::new(py);
        let j = &self.model.joints;
        let col =
            |f: &dyn Fn(&model::Joint) -> f64| Array1::from_iter(j.iter().map(f)).into_pyarray(py);
        d.set_item("lower_limit", col(&|x| x.limits[0]))?;
        d.set_item("upper_limit", col(&|x| x.limits[1]))?;
        d.set_item("rotor_inertia", col(&|x| x.rotor_inertia))?;
        d.set_item("viscous_friction", col(&|x| x.viscous_friction))?;
        d.set_item("gear_ratio", col(&|x| x.gear_ratio))?;
        d.set_item("torque_constant", col(&|x| x.torque_constant))?;
        d.set_item("amplifier_gain", col(&|x| x.amplifier_gain))?;
        d.set_item("voltage_limit", col(&|x| x.voltage_limit))?;
        d.set_item("armature", col(&|x| x.armature()))?;
        d.set_item("damping", col(&|x| x.damping()))?;
        d.set_item("torque_per_volt", col(&|x| x.torque_per_volt()))?;
        let g = self.model.gravity;
        d.set_item(
            "gravity",
            Array1::from_vec(vec![g[0], g[1], g[2]]).into_pyarray(py),
        )?;
        Ok(d)
    }

    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(&q, "q")?;
        let t = kinematics::forward_kinematics(&self.model, &q);
        Ok(Array2::from_shape_fn((4, 4), |(i, j)| t[(i, j)]).into_pyarray(py))
    }

    fn frames<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let q = self.q(&q, "q")?;
        let (rw, pw) = kinematics::world_frames(&self.model, &q);
        let out = Array3::from_shape_fn((self.n(), 4, 4), |(k, i, j)| {
            kinematics::homogeneous(&rw[k], &pw[k])[(i, j)]
        });
        Ok(out.into_pyarray(py))
    }

    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(&q, "q")?;
        Ok(dmatrix_to_py(py, &kinematics::jacobian(&self.model, &q)))
    }

    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(&q, "q")?;
        let mut d = Data::new(&self.model);
        dynamics::crba(&self.model, &mut d, &q);
        Ok(dmatrix_to_py(py, &d.mass_matrix()))
    }

    fn mass_matrix_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let q = self.q(&q, "q")?;
        let dh = dynamics::mass_matrix_derivatives(&self.model, &q);
        let n = self.n();
        Ok(Array3::from_shape_fn((n, n, n), |(k, i, j)| dh[k][(i, j)]).into_pyarray(py))
    }

    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        qd: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (q, qd) = (self.q(&q, "q")?, self.q(&qd, "qd")?);
        Ok(dmatrix_to_py(
            py,
            &dynamics::coriolis_matrix(&self.model, &q, &qd),
        ))
    }

    fn coriolis_transpose_qd<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        qd: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd) = (self.q(&q, "q")?, self.q(&qd, "qd")?);
        Ok(dynamics::coriolis_transpose_qd(&self.model, &q, &qd)
            .as_slice()
            .to_vec()
            .into_pyarray(py))
    }

    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q(&q, "q")?;
        let mut d = Data::new(&self.model);
        let z = vec![0.0; self.n()];
        dynamics::rnea(&self.model, &mut d, &q, &z, &z, 1.0);
        Ok(d.torque().as_slice().to_vec().into_pyarray(py))
    }

    fn gravity_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(&q, "q")?;
        Ok(dmatrix_to_py(
            py,
            &dynamics::gravity_jacobian(&self.model, &q),
        ))
    }

    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        qd: PyReadonlyArray1<'py, f64>,
        qdd: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, qdd) = (self.q(&q, "q")?, self.q(&qd, "qd")?, self.q(&qdd, "qdd")?);
        let mut d = Data::new(&self.model);
        dynamics::rnea(&self.model, &mut d, &q, &qd, &qdd, 1.0);
        Ok(d.torque().as_slice().to_vec().into_pyarray(py))
    }

    #[pyo3(signature = (q, qd, v, locked=None))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        qd: PyReadonlyArray1<'py, f64>,
        v: PyReadonlyArray1<'py, f64>,
        locked: Option<Vec<bool>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, v) = (self.q(&q, "q")?, self.q(&qd, "qd")?, self.q(&v, "v")?);
        if let Some(l) = &locked {
            if l.len() != self.n() {
                return Err(PyValueError::new_err(format!(
                    "locked: expected {} flags, got {}",
                    self.n(),
                    l.len()
                )));
            }
        }
        let torque: Vec<f64> = self
            .model
            .joints
            .iter()
            .zip(&v)
            .map(|(j, vi)| j.torque_per_volt() * vi)
            .collect();
        let mut d = Data::new(&self.model);
        let mut qdd = vec![0.0; self.n()];
        dynamics::forward_dynamics(
            &self.model,
            &mut d,
            &q,
            &qd,
            &torque,
            locked.as_deref(),
            &mut qdd,
        )
        .map_err(|_| SimulationError::new_err("mass matrix is not positive definite"))?;
        Ok(qdd.into_pyarray(py))
    }

    /// Open-loop RK4 simulation; `voltages` (steps, n). Returns states (steps + 1, 2n).
    fn simulate_open_loop<'py>(
        &self,
        py: Python<'py>,
        x0: PyReadonlyArray1<'py, f64>,
        voltages: PyReadonlyArray2<'py, f64>,
        dt: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.n();
        let x0 = vec_arg(&x0, "x0", 2 * n)?;
        let (steps, v) = mat_arg(&voltages, "voltages", None, n)?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PyValueError::new_err(format!(
                "dt: must be a positive finite step size (s), got {dt}"
            )));
        }
        let model = self.model.clone();
        let states = py
            .detach(move || Plant::new(model).simulate_open_loop(&x0, &v, dt))
            .map_err(|_| SimulationError::new_err("mass matrix is not positive definite"))?;
        Ok(rows_to_py(py, steps + 1, 2 * n, states))
    }
}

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
    m.add("RobotFileError", m.py().get_type::<RobotFileError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

// ------------------------------------------------------------------------------------------
// Closed-loop simulation
// ------------------------------------------------------------------------------------------

use crate::decision::{DecisionConfig, Family};
use crate::faults::{Fault, FaultKind};
use crate::observer::LinearObserver;
use crate::sim::{
    Controller, Record, ResidualConfig, Sensors, SimConfig, SimError, Simulation, StopReason,
    VelocitySource,
};
use nalgebra::DVector;
use pyo3::types::{PyAnyMethods, PyDict, PyDictMethods, PyList};

impl From<SimError> for PyErr {
    fn from(e: SimError) -> PyErr {
        match e {
            SimError::Config(s) => PyValueError::new_err(s),
            other => SimulationError::new_err(other.to_string()),
        }
    }
}

fn req<'py>(d: &Bound<'py, PyDict>, key: &str, ctx: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| PyValueError::new_err(format!("{ctx}: missing key `{key}`")))
}

fn get_vec(d: &Bound<'_, PyDict>, key: &str, ctx: &str, n: usize) -> PyResult<Vec<f64>> {
    let a: PyReadonlyArray1<f64> = req(d, key, ctx)?.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{ctx}.{key}: expected a float array of shape ({n},)"
        ))
    })?;
    vec_arg(&a, &format!("{ctx}.{key}"), n)
}

fn get_mat(
    d: &Bound<'_, PyDict>,
    key: &str,
    ctx: &str,
    rows: usize,
    cols: usize,
) -> PyResult<DMatrix<f64>> {
    let a: PyReadonlyArray2<f64> = req(d, key, ctx)?
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{ctx}.{key}: expected a 2-D float array")))?;
    let (_, v) = mat_arg(&a, &format!("{ctx}.{key}"), Some(rows), cols)?;
    Ok(DMatrix::from_row_slice(rows, cols, &v))
}

fn get_mat_any(d: &Bound<'_, PyDict>, key: &str, ctx: &str) -> PyResult<DMatrix<f64>> {
    let a: PyReadonlyArray2<f64> = req(d, key, ctx)?
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{ctx}.{key}: expected a 2-D float array")))?;
    let (r, c) = a.as_array().dim();
    let (_, v) = mat_arg(&a, &format!("{ctx}.{key}"), Some(r), c)?;
    Ok(DMatrix::from_row_slice(r, c, &v))
}

fn get_flags(d: &Bound<'_, PyDict>, key: &str, ctx: &str, n: usize) -> PyResult<Vec<bool>> {
    let v: Vec<bool> = req(d, key, ctx)?
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{ctx}.{key}: expected {n} booleans")))?;
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "{ctx}.{key}: expected {n} booleans, got {}",
            v.len()
        )));
    }
    Ok(v)
}

fn controller_from(d: &Bound<'_, PyDict>, n: usize) -> PyResult<Controller> {
    let ctx = "controller";
    Ok(Controller {
        q_ref: get_vec(d, "q_ref", ctx, n)?,
        v_e: get_vec(d, "v_e", ctx, n)?,
        kp: get_mat(d, "kp", ctx, n, n)?,
        kv: get_mat(d, "kv", ctx, n, n)?,
        position_from_estimate: get_flags(d, "position_from_estimate", ctx, n)?,
    })
}

fn observer_from(d: &Bound<'_, PyDict>, n: usize) -> PyResult<LinearObserver> {
    let ctx = "observer";
    let obs = LinearObserver {
        phi: get_mat_any(d, "phi", ctx)?,
        gamma_v: get_mat_any(d, "gamma_v", ctx)?,
        gamma_y: get_mat_any(d, "gamma_y", ctx)?,
        c: get_mat_any(d, "c", ctx)?,
        d: get_mat_any(d, "d", ctx)?,
        q_e: DVector::from_vec(get_vec(d, "q_e", ctx, n)?),
        v_e: DVector::from_vec(get_vec(d, "v_e", ctx, n)?),
    };
    obs.check(n).map_err(PyValueError::new_err)?;
    Ok(obs)
}

fn decision_from(d: &Bound<'_, PyDict>, n: usize) -> PyResult<DecisionConfig> {
    let ctx = "decision";
    let thr: Bound<'_, PyDict> = req(d, "thresholds", ctx)?
        .cast_into()
        .map_err(|_| PyValueError::new_err("decision.thresholds: expected a dict"))?;
    let mut thresholds: [Option<Vec<f64>>; 4] = [None, None, None, None];
    for (k, fam) in Family::ALL.iter().enumerate() {
        if let Some(v) = thr.get_item(fam.name())? {
            if !v.is_none() {
                let a: PyReadonlyArray1<f64> = v.extract().map_err(|_| {
                    PyValueError::new_err(format!(
                        "decision.thresholds.{}: expected a float array",
                        fam.name()
                    ))
                })?;
                thresholds[k] = Some(vec_arg(
                    &a,
                    &format!("decision.thresholds.{}", fam.name()),
                    n,
                )?);
            }
        }
    }
    let f = |key: &str| -> PyResult<f64> {
        req(d, key, ctx)?
            .extract::<f64>()
            .map_err(|_| PyValueError::new_err(format!("decision.{key}: expected a number")))
    };
    Ok(DecisionConfig {
        thresholds,
        hold: f("hold")?,
        arm_time: f("arm_time")?,
        isolation_window: f("isolation_window")?,
        persistence: f("persistence")?,
        jump_ratio: f("jump_ratio")?,
        enabled: get_flags(d, "enabled", ctx, n)?,
    })
}

fn fault_from(item: &Bound<'_, PyAny>, k: usize) -> PyResult<Fault> {
    let (kind, joint, onset, end, value): (String, usize, f64, f64, f64) =
        item.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "faults[{k}]: expected (kind, joint0, onset, end, value)"
            ))
        })?;
    let kind = FaultKind::from_name(&kind, value).ok_or_else(|| {
        PyValueError::new_err(format!("faults[{k}]: unknown fault kind `{kind}`"))
    })?;
    if !value.is_finite() {
        return Err(PyValueError::new_err(format!(
            "faults[{k}]: value is not finite"
        )));
    }
    Ok(Fault {
        kind,
        joint,
        onset,
        end,
    })
}

fn config_from(robot: &Model, d: &Bound<'_, PyDict>, residual_model: Model) -> PyResult<SimConfig> {
    let n = robot.n();
    let ctx = "config";
    let sensors: Bound<'_, PyDict> = req(d, "sensors", ctx)?
        .cast_into()
        .map_err(|_| PyValueError::new_err("sensors: expected a dict"))?;
    let residuals: Bound<'_, PyDict> = req(d, "residuals", ctx)?
        .cast_into()
        .map_err(|_| PyValueError::new_err("residuals: expected a dict"))?;
    let opt_vec = |key: &str| -> PyResult<Option<Vec<f64>>> {
        match residuals.get_item(key)? {
            Some(v) if !v.is_none() => {
                let a: PyReadonlyArray1<f64> = v.extract().map_err(|_| {
                    PyValueError::new_err(format!("residuals.{key}: expected a float array"))
                })?;
                Ok(Some(vec_arg(&a, &format!("residuals.{key}"), n)?))
            }
            _ => Ok(None),
        }
    };
    let velocity_source = match residuals.get_item("velocity_source")?.map(|v| v.extract::<String>()).transpose()?.as_deref() {
        None | Some("nonlinear_observer") => VelocitySource::NonlinearObserver,
        Some("linear_observer") => VelocitySource::LinearObserver,
        Some(other) => return Err(PyValueError::new_err(format!("residuals.velocity_source: `{other}` is not one of nonlinear_observer, linear_observer"))),
    };
    let bank = match residuals.get_item("bank")? {
        Some(v) if !v.is_none() => Some(v.extract::<(f64, f64, usize)>().map_err(|_| {
            PyValueError::new_err(
                "residuals.bank: expected (bandwidth, slow_bandwidth, period_steps)",
            )
        })?),
        _ => None,
    };
    let faults_list: Bound<'_, PyList> = req(d, "faults", ctx)?
        .cast_into()
        .map_err(|_| PyValueError::new_err("faults: expected a list"))?;
    let faults = faults_list
        .iter()
        .enumerate()
        .map(|(k, it)| fault_from(&it, k))
        .collect::<PyResult<Vec<_>>>()?;
    let ctrl: Bound<'_, PyDict> = req(d, "controller", ctx)?
        .cast_into()
        .map_err(|_| PyValueError::new_err("controller: expected a dict"))?;
    let obs: Bound<'_, PyDict> = req(d, "observer", ctx)?
        .cast_into()
        .map_err(|_| PyValueError::new_err("observer: expected a dict"))?;
    let dec: Bound<'_, PyDict> = req(d, "decision", ctx)?
        .cast_into()
        .map_err(|_| PyValueError::new_err("decision: expected a dict"))?;
    Ok(SimConfig {
        dt: req(d, "dt", ctx)?.extract()?,
        controller: controller_from(&ctrl, n)?,
        observer: observer_from(&obs, n)?,
        sensors: Sensors {
            noise_std: get_vec(&sensors, "noise_std", "sensors", n)?,
            resolution: get_vec(&sensors, "resolution", "sensors", n)?,
            seed: req(&sensors, "seed", "sensors")?.extract()?,
        },
        faults,
        residuals: ResidualConfig {
            model: residual_model,
            nonlinear_observer: opt_vec("nonlinear_observer")?,
            momentum_gain: opt_vec("momentum_gain")?,
            velocity_source,
            bank,
        },
        decision: decision_from(&dec, n)?,
        record_every: req(d, "record_every", ctx)?.extract()?,
    })
}

fn record_to_py<'py>(py: Python<'py>, rec: Record, n: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let steps = rec.t.len();
    d.set_item("t", rec.t.into_pyarray(py))?;
    let fields: [(&str, Vec<f64>); 13] = [
        ("q", rec.q),
        ("qd", rec.qd),
        ("y", rec.y),
        ("q_hat", rec.q_hat),
        ("qd_hat", rec.qd_hat),
        ("v_cmd", rec.v_cmd),
        ("v_applied", rec.v_applied),
        ("r_luenberger", rec.r_luenberger),
        ("r_momentum", rec.r_momentum),
        ("r_innovation", rec.r_innovation),
        ("r_bank", rec.r_bank),
        ("qd_nonlinear", rec.qd_nonlinear),
        ("locked", rec.locked),
    ];
    for (name, v) in fields {
        if v.is_empty() {
            d.set_item(name, py.None())?;
        } else {
            d.set_item(name, rows_to_py(py, steps, n, v))?;
        }
    }
    Ok(d)
}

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

// ------------------------------------------------------------------------------------------
// Campaigns
// ------------------------------------------------------------------------------------------

use crate::batch::{run_batch as core_run_batch, Job};

/// Run many closed loops in parallel in Rust (rayon, GIL released). `configs`, `x0s`, `z0s`,
/// `splits` (peak split times, s) are lists of equal length. Returns one dict per run with
/// `detection`, `isolation` (tuples or None; joints 0-based), `crossings`, `peak_before` and
/// `peak_after` (dict family -> array (n,) or None), `t_end` and `lockstep` (whether the run
/// started in lockstep with three others, its dynamics in SIMD lanes).
#[pyfunction]
#[pyo3(signature = (robot, configs, x0s, z0s, t_end, splits, watch_from, threads=0, residual_robot=None))]
#[allow(clippy::too_many_arguments)]
fn run_batch<'py>(
    py: Python<'py>,
    robot: &PyRobot,
    configs: Vec<Bound<'py, PyDict>>,
    x0s: Vec<PyReadonlyArray1<'py, f64>>,
    z0s: Vec<PyReadonlyArray1<'py, f64>>,
    t_end: f64,
    splits: Vec<f64>,
    watch_from: f64,
    threads: usize,
    residual_robot: Option<&PyRobot>,
) -> PyResult<Bound<'py, PyList>> {
    let m = configs.len();
    if x0s.len() != m || z0s.len() != m || splits.len() != m {
        return Err(PyValueError::new_err(
            "run_batch: configs, x0s, z0s and splits must have the same length",
        ));
    }
    let n = robot.model.n();
    let res_model = residual_robot.map_or_else(|| robot.model.clone(), |r| r.model.clone());
    let mut jobs = Vec::with_capacity(m);
    for k in 0..m {
        let cfg = config_from(&robot.model, &configs[k], res_model.clone())?;
        let nz = cfg.observer.nz();
        jobs.push(Job {
            model: robot.model.clone(),
            x0: vec_arg(&x0s[k], &format!("x0s[{k}]"), 2 * n)?,
            z0: vec_arg(&z0s[k], &format!("z0s[{k}]"), nz)?,
            cfg,
            t_end,
            split: splits[k],
            watch_from,
        });
    }
    let results = py.detach(move || core_run_batch(&jobs, threads));
    let out = PyList::empty(py);
    for r in results {
        let s = r?;
        let d = PyDict::new(py);
        d.set_item(
            "detection",
            s.detection.map(|x| (x.t, x.family.name(), x.channel)),
        )?;
        d.set_item(
            "isolation",
            s.isolation.map(|x| (x.t, x.class.name(), x.joint)),
        )?;
        d.set_item(
            "confirmed",
            s.confirmed.map(|x| (x.t, x.class.name(), x.joint)),
        )?;
        d.set_item("crossings", s.crossings)?;
        d.set_item("t_end", s.t_end)?;
        d.set_item("lockstep", s.lockstep)?;
        for (key, peaks) in [
            ("peak_before", &s.peak_before),
            ("peak_after", &s.peak_after),
        ] {
            let pd = PyDict::new(py);
            for (f, fam) in Family::ALL.iter().enumerate() {
                if peaks[f].is_empty() {
                    pd.set_item(fam.name(), py.None())?;
                } else {
                    pd.set_item(fam.name(), peaks[f].clone().into_pyarray(py))?;
                }
            }
            d.set_item(key, pd)?;
        }
        out.append(d)?;
    }
    Ok(out)
}
