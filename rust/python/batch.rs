//! `run_batch`: many closed loops in parallel (campaigns).

use super::config::*;
use super::convert::*;
use crate::decision::Family;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyDictMethods, PyList};

use super::robot::PyRobot;
use crate::batch::{run_batch as core_run_batch, Job};

/// Run many closed loops in parallel in Rust (rayon, GIL released). `configs`, `x0s`, `z0s`,
/// `splits` (peak split times, s) are lists of equal length. Returns one dict per run with
/// `detection`, `isolation` (tuples or None; joints 0-based), `crossings`, `peak_before` and
/// `peak_after` (dict family -> array (n,) or None), `t_end` and `lockstep` (whether the run
/// started in lockstep with three others, its dynamics in SIMD lanes).
#[pyfunction]
#[pyo3(signature = (robot, configs, x0s, z0s, t_end, splits, watch_from, threads=0, residual_robot=None))]
#[allow(clippy::too_many_arguments)]
pub(super) fn run_batch<'py>(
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
