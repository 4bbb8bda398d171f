//! A joint that locks (a jam or a commanded brake) stops by a perfectly plastic impulse.

use crate::dynamics::{crba, Data, SingularMassMatrix};
use crate::model::Model;
use nalgebra::DMatrix;

/// Stop joint `j` of the state `x` = [q, q̇] by a perfectly plastic impulse, the joints in
/// `held` already locked: Δq̇_f = −M_ff⁻¹ e_j λ with λ = q̇_j / (M_ff⁻¹)_jj on the free joints f
/// (j included), M = H(q) + Ia N². The other joints keep their share of the momentum.
pub fn plastic_stop(
    model: &Model,
    x: &mut [f64],
    held: &[bool],
    j: usize,
) -> Result<(), SingularMassMatrix> {
    let n = model.n();
    if x[n + j] == 0.0 {
        return Ok(());
    }
    let mut data = Data::new(model);
    crba(model, &mut data, &x[..n]);
    let mut m = data.mass_matrix();
    for i in 0..n {
        m[(i, i)] += model.joints[i].armature();
    }
    let free: Vec<usize> = (0..n).filter(|&i| !held[i] || i == j).collect();
    let mf = DMatrix::from_fn(free.len(), free.len(), |a, b| m[(free[a], free[b])]);
    let minv = mf.try_inverse().ok_or(SingularMassMatrix)?;
    let jj = free.iter().position(|&i| i == j).expect("j is free");
    let lambda = x[n + j] / minv[(jj, jj)];
    for (a, &i) in free.iter().enumerate() {
        x[n + i] -= minv[(a, jj)] * lambda;
    }
    x[n + j] = 0.0;
    Ok(())
}
