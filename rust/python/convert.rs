//! Arguments in and results out: arrays checked for shape and finiteness (errors name the
//! argument), dict entries, and nalgebra matrices and row-major buffers to numpy.

use super::errors::ArgumentError;
use nalgebra::DMatrix;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyAnyMethods, PyDict, PyDictMethods};

/// A 1-D float argument of length `n`, all finite.
pub(crate) fn vec_arg(a: &PyReadonlyArray1<'_, f64>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = a.as_array().iter().copied().collect();
    if v.len() != n {
        return Err(ArgumentError::new_err(format!(
            "{name}: expected shape ({n},), got ({},)",
            v.len()
        )));
    }
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        return Err(ArgumentError::new_err(format!(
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
        return Err(ArgumentError::new_err(format!(
            "{name}: expected shape ({want}, {cols}), got ({r}, {c})"
        )));
    }
    let v: Vec<f64> = arr.iter().copied().collect();
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        return Err(ArgumentError::new_err(format!(
            "{name}: element ({}, {}) is not finite ({})",
            k / cols,
            k % cols,
            v[k]
        )));
    }
    Ok((r, v))
}

/// Refuse a result `out` of `what` that is not finite (a finite argument too large for the
/// dynamics' products, such as a velocity of 1e200 rad/s): the error names the argument of
/// `args` with the largest element (relative to the other arguments' scale).
pub(crate) fn finite_result(what: &str, out: &[f64], args: &[(&str, &[f64])]) -> PyResult<()> {
    if out.iter().all(|x| x.is_finite()) {
        return Ok(());
    }
    let mut worst = ("", 0usize, 0.0f64);
    for (name, v) in args {
        for (k, x) in v.iter().enumerate() {
            if x.abs() >= worst.2.abs() {
                worst = (name, k, *x);
            }
        }
    }
    Err(ArgumentError::new_err(format!(
        "{what}: the result is not finite: {}[{}] = {} is too large for the dynamics (their \
         products overflow)",
        worst.0,
        worst.1,
        crate::sim::num(worst.2)
    )))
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

pub(super) fn req<'py>(
    d: &Bound<'py, PyDict>,
    key: &str,
    ctx: &str,
) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| ArgumentError::new_err(format!("{ctx}: missing key `{key}`")))
}

pub(super) fn get_vec(d: &Bound<'_, PyDict>, key: &str, ctx: &str, n: usize) -> PyResult<Vec<f64>> {
    let a: PyReadonlyArray1<f64> = req(d, key, ctx)?.extract().map_err(|_| {
        ArgumentError::new_err(format!(
            "{ctx}.{key}: expected a float array of shape ({n},)"
        ))
    })?;
    vec_arg(&a, &format!("{ctx}.{key}"), n)
}

pub(super) fn get_mat(
    d: &Bound<'_, PyDict>,
    key: &str,
    ctx: &str,
    rows: usize,
    cols: usize,
) -> PyResult<DMatrix<f64>> {
    let a: PyReadonlyArray2<f64> = req(d, key, ctx)?
        .extract()
        .map_err(|_| ArgumentError::new_err(format!("{ctx}.{key}: expected a 2-D float array")))?;
    let (_, v) = mat_arg(&a, &format!("{ctx}.{key}"), Some(rows), cols)?;
    Ok(DMatrix::from_row_slice(rows, cols, &v))
}

pub(super) fn get_mat_any(d: &Bound<'_, PyDict>, key: &str, ctx: &str) -> PyResult<DMatrix<f64>> {
    let a: PyReadonlyArray2<f64> = req(d, key, ctx)?
        .extract()
        .map_err(|_| ArgumentError::new_err(format!("{ctx}.{key}: expected a 2-D float array")))?;
    let (r, c) = a.as_array().dim();
    let (_, v) = mat_arg(&a, &format!("{ctx}.{key}"), Some(r), c)?;
    Ok(DMatrix::from_row_slice(r, c, &v))
}

pub(super) fn get_flags(
    d: &Bound<'_, PyDict>,
    key: &str,
    ctx: &str,
    n: usize,
) -> PyResult<Vec<bool>> {
    let v: Vec<bool> = req(d, key, ctx)?
        .extract()
        .map_err(|_| ArgumentError::new_err(format!("{ctx}.{key}: expected {n} booleans")))?;
    if v.len() != n {
        return Err(ArgumentError::new_err(format!(
            "{ctx}.{key}: expected {n} booleans, got {}",
            v.len()
        )));
    }
    Ok(v)
}
