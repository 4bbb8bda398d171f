//! Derivatives and energies off the hot path (linearization, analysis, tests), in the base frame
//! with spatial vectors: ∂H/∂q, the Coriolis matrix in Christoffel form, Cᵀ(q, q̇) q̇ in O(n),
//! ∂g/∂q, and the kinetic and potential energies.

use super::{crba, Data};
use crate::kinematics::world_frames;
use crate::model::Model;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};

/// Motion cross product (ω1, v1) × (ω2, v2) of spatial motion vectors (angular part first).
fn cross_motion(a: &Vector6<f64>, b: &Vector6<f64>) -> Vector6<f64> {
    let (wa, va) = (a.fixed_rows::<3>(0), a.fixed_rows::<3>(3));
    let (wb, vb) = (b.fixed_rows::<3>(0), b.fixed_rows::<3>(3));
    let w = wa.cross(&wb);
    let v = wa.cross(&vb) + va.cross(&wb);
    Vector6::new(w[0], w[1], w[2], v[0], v[1], v[2])
}

/// 6x6 matrix of the motion cross product `crm(s)`, so that crm(s) m = s × m.
fn crm(s: &Vector6<f64>) -> Matrix6<f64> {
    let w = s.fixed_rows::<3>(0).into_owned().cross_matrix();
    let v = s.fixed_rows::<3>(3).into_owned().cross_matrix();
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&v);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    m
}

/// World-frame quantities: joint twists S_i (axis through the joint origin, at the base
/// origin) and link spatial inertias about the base origin.
struct WorldChain {
    axes: Vec<Vector6<f64>>,
    inertias: Vec<Matrix6<f64>>,
}

fn world_chain(model: &Model, q: &[f64]) -> WorldChain {
    let (rw, pw) = world_frames(model, q);
    let mut axes = Vec::with_capacity(model.n());
    let mut inertias = Vec::with_capacity(model.n());
    for (i, j) in model.joints.iter().enumerate() {
        let z = rw[i].column(2).into_owned();
        let v = pw[i].cross(&z);
        axes.push(Vector6::new(z[0], z[1], z[2], v[0], v[1], v[2]));
        let c = pw[i] + rw[i] * j.com;
        let ic = rw[i] * j.inertia * rw[i].transpose();
        let cx = c.cross_matrix();
        // spatial inertia about the origin: [Ic + m cx cxᵀ, m cx; m cxᵀ, m 1]
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(ic - j.mass * cx * cx));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(j.mass * cx));
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-j.mass * cx));
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(j.mass * Matrix3::identity()));
        inertias.push(m);
    }
    WorldChain { axes, inertias }
}

/// ∂H/∂q_k for every k, each n x n (rigid-body part; the rotor inertia is constant).
pub fn mass_matrix_derivatives(model: &Model, q: &[f64]) -> Vec<DMatrix<f64>> {
    let n = model.n();
    let wc = world_chain(model, q);
    // composite inertias Ic_m = sum over l >= m
    let mut comp = wc.inertias.clone();
    for m in (0..n - 1).rev() {
        let next = comp[m + 1];
        comp[m] += next;
    }
    let s = &wc.axes;
    let mut out = vec![DMatrix::zeros(n, n); n];
    for k in 0..n {
        let crm_k = crm(&s[k]);
        let crf_k = -crm_k.transpose();
        for i in 0..n {
            for j in i..n {
                // H_ij = S_iᵀ Ic_j S_j for i <= j
                let ds_i = if k < i {
                    cross_motion(&s[k], &s[i])
                } else {
                    Vector6::zeros()
                };
                let ds_j = if k < j {
                    cross_motion(&s[k], &s[j])
                } else {
                    Vector6::zeros()
                };
                let ic = &comp[j.max(k)];
                let dic = crf_k * ic - ic * crm_k;
                let v = ds_i.dot(&(comp[j] * s[j]))
                    + s[i].dot(&(dic * s[j]))
                    + s[i].dot(&(comp[j] * ds_j));
                out[k][(i, j)] = v;
                out[k][(j, i)] = v;
            }
        }
    }
    out
}

/// Coriolis and centrifugal matrix in Christoffel form,
/// C_ij = Σ_k ½ (∂H_ij/∂q_k + ∂H_ik/∂q_j − ∂H_jk/∂q_i) q̇_k, so that Ḣ − 2C is skew-symmetric.
pub fn coriolis_matrix(model: &Model, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
    let n = model.n();
    let dh = mass_matrix_derivatives(model, q);
    let mut c = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            let mut s = 0.0;
            for k in 0..n {
                s += (dh[k][(i, j)] + dh[j][(i, k)] - dh[i][(j, k)]) * qd[k];
            }
            c[(i, j)] = 0.5 * s;
        }
    }
    c
}

/// Cᵀ(q, q̇) q̇ = ∂T/∂q (T the kinetic energy), in O(n):
/// (Cᵀq̇)_i = −(S_i × V_i) · Σ_{l ≥ i} h_l, with V_i the spatial velocity of link i and h_l
/// the spatial momentum of link l, all in the base frame.
pub fn coriolis_transpose_qd(model: &Model, q: &[f64], qd: &[f64]) -> DVector<f64> {
    let n = model.n();
    let wc = world_chain(model, q);
    let mut vel = Vec::with_capacity(n);
    let mut v = Vector6::zeros();
    for i in 0..n {
        v += wc.axes[i] * qd[i];
        vel.push(v);
    }
    let mut out = DVector::zeros(n);
    let mut momentum = Vector6::zeros();
    for i in (0..n).rev() {
        momentum += wc.inertias[i] * vel[i];
        out[i] = -cross_motion(&wc.axes[i], &vel[i]).dot(&momentum);
    }
    out
}

/// ∂g/∂q at q, n x n and symmetric (the Hessian of the potential energy).
pub fn gravity_jacobian(model: &Model, q: &[f64]) -> DMatrix<f64> {
    let n = model.n();
    let (rw, pw) = world_frames(model, q);
    let g0 = model.gravity;
    // w_i = Σ_{l>=i} m_l (c_l − p_i)
    let mut first = vec![Vector3::zeros(); n];
    let mut mass = vec![0.0; n];
    let mut acc_first = Vector3::zeros();
    let mut acc_mass = 0.0;
    for i in (0..n).rev() {
        let j = &model.joints[i];
        acc_first += j.mass * (pw[i] + rw[i] * j.com);
        acc_mass += j.mass;
        first[i] = acc_first;
        mass[i] = acc_mass;
    }
    let w: Vec<Vector3<f64>> = (0..n).map(|i| first[i] - mass[i] * pw[i]).collect();
    let z: Vec<Vector3<f64>> = (0..n).map(|i| rw[i].column(2).into_owned()).collect();
    let mut out = DMatrix::zeros(n, n);
    for i in 0..n {
        for k in 0..n {
            out[(i, k)] = if k <= i {
                -(z[k].cross(&z[i]).dot(&w[i].cross(&g0)) + z[i].dot(&z[k].cross(&w[i]).cross(&g0)))
            } else {
                -z[i].dot(&z[k].cross(&w[k]).cross(&g0))
            };
        }
    }
    out
}

/// Kinetic energy ½ q̇ᵀ (H + Ia N²) q̇ and potential energy −Σ m_l g0·c_l (J).
pub fn energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> (f64, f64) {
    crba(model, data, q);
    let n = model.n();
    let mut t = 0.0;
    for i in 0..n {
        t += 0.5 * model.joints[i].armature() * qd[i] * qd[i];
        for k in 0..n {
            t += 0.5 * qd[i] * data.h[(i, k)] * qd[k];
        }
    }
    let (rw, pw) = world_frames(model, q);
    let u: f64 = model
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| -j.mass * model.gravity.dot(&(pw[i] + rw[i] * j.com)))
        .sum();
    (t, u)
}
