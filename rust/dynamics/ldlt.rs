//! The LDLᵀ solve of the forward dynamics, for a symmetric positive definite mass matrix.

use crate::kernel::{MatN, VecN};
use crate::lanes::Real;

/// Error of the forward dynamics: the mass matrix is not positive definite.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularMassMatrix;

/// Solve H x = b for the symmetric positive definite top-left n x n block of `h` by an
/// in-place LDLᵀ factorization (`h` is overwritten, `b` becomes x). A fixed-capacity,
/// allocation-free kernel for n ≤ 7: nalgebra's generic Cholesky costs about 5x more here.
pub fn ldlt_solve_in_place(h: &mut MatN, b: &mut VecN, n: usize) -> Result<(), SingularMassMatrix> {
    with_n!(n, N => ldlt_solve_n::<f64, N>(h, b))
}

/// Row by row (up-looking): row j of L from u_jk = l_jk d_k = h_jk − Σ_{m<k} u_jm l_km, then
/// d_j = h_jj − Σ_k u_jk l_jk, with the forward substitution L z = b folded into the same
/// pass. The chain of dependent operations (what bounds a 5 x 5 solve, not the operation
/// count) is then one division, one product and one subtraction per row.
#[inline(always)]
pub(super) fn ldlt_solve_n<T: Real, const N: usize>(
    h: &mut MatN<T>,
    b: &mut VecN<T>,
) -> Result<(), SingularMassMatrix> {
    let mut inv_d = [T::zero(); N];
    for j in 0..N {
        let mut u = [T::zero(); N];
        let mut zj = b[j];
        let mut dj = h[(j, j)];
        for k in 0..j {
            let mut ujk = h[(j, k)];
            for m in 0..k {
                ujk -= u[m] * h[(k, m)];
            }
            u[k] = ujk;
            let ljk = ujk * inv_d[k];
            h[(j, k)] = ljk;
            zj -= ljk * b[k];
            dj -= ujk * ljk;
        }
        if !dj.all_positive() {
            return Err(SingularMassMatrix);
        }
        h[(j, j)] = dj;
        inv_d[j] = T::one() / dj;
        b[j] = zj;
    }
    for i in (0..N).rev() {
        let mut xi = b[i] * inv_d[i];
        for k in i + 1..N {
            xi -= h[(k, i)] * b[k];
        }
        b[i] = xi;
    }
    Ok(())
}
