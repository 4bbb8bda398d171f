//! Fixed-step fourth-order Runge-Kutta for the second-order system q̈ = f(q, q̇), that is for the
//! state x = [q, q̇] with ẋ = [q̇, f(q, q̇)]: allocation-free, on fixed-size arrays.

use crate::lanes::Real;

/// Advance (`q`, `qd`) by one RK4 step of length `h`; `f(q, qd, qdd)` writes q̈. Written out
/// for x = [q, q̇], the stages are the textbook ones: k_s = (q̇_s, f(q_s, q̇_s)) with
/// (q_s, q̇_s) = (q₀, q̇₀) + c_s h k_{s-1}, and x += h/6 (k1 + 2 k2 + 2 k3 + k4). The first
/// error returned by `f` aborts the step and leaves `q` and `qd` unchanged.
/// Generic over the scalar (`f64`, or `F64x4` for four systems in lanes, each lane computing
/// what the scalar version computes).
#[inline(always)]
pub fn rk4_second_order<T: Real, const N: usize, E>(
    q: &mut [T; N],
    qd: &mut [T; N],
    h: f64,
    mut f: impl FnMut(&[T; N], &[T; N], &mut [T; N]) -> Result<(), E>,
) -> Result<(), E> {
    let z = T::zero();
    let (half_h, full_h, sixth_h, two) = (
        T::splat(0.5 * h),
        T::splat(h),
        T::splat(h / 6.0),
        T::splat(2.0),
    );
    let (q0, v1) = (*q, *qd);
    let (mut a1, mut a2, mut a3, mut a4) = ([z; N], [z; N], [z; N], [z; N]);
    let (mut qs, mut v2, mut v3, mut v4) = ([z; N], [z; N], [z; N], [z; N]);
    f(&q0, &v1, &mut a1)?;
    for i in 0..N {
        qs[i] = q0[i] + half_h * v1[i];
        v2[i] = v1[i] + half_h * a1[i];
    }
    f(&qs, &v2, &mut a2)?;
    for i in 0..N {
        qs[i] = q0[i] + half_h * v2[i];
        v3[i] = v1[i] + half_h * a2[i];
    }
    f(&qs, &v3, &mut a3)?;
    for i in 0..N {
        qs[i] = q0[i] + full_h * v3[i];
        v4[i] = v1[i] + full_h * a3[i];
    }
    f(&qs, &v4, &mut a4)?;
    for i in 0..N {
        q[i] = q0[i] + sixth_h * (v1[i] + two * v2[i] + two * v3[i] + v4[i]);
        qd[i] = v1[i] + sixth_h * (a1[i] + two * a2[i] + two * a3[i] + a4[i]);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator q̈ = −q: the error at t = 1 drops about 16x when the step halves.
    #[test]
    fn fourth_order_convergence() {
        let err = |steps: usize| {
            let h = 1.0 / steps as f64;
            let (mut q, mut qd) = ([1.0], [0.0]);
            for _ in 0..steps {
                rk4_second_order::<f64, 1, ()>(&mut q, &mut qd, h, |q, _, a| {
                    a[0] = -q[0];
                    Ok(())
                })
                .unwrap();
            }
            ((q[0] - 1f64.cos()).powi(2) + (qd[0] + 1f64.sin()).powi(2)).sqrt()
        };
        let ratio = err(20) / err(40);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }

    #[test]
    fn an_error_leaves_the_state_unchanged() {
        let (mut q, mut qd) = ([1.0, 2.0], [3.0, 4.0]);
        let mut calls = 0;
        let r = rk4_second_order(&mut q, &mut qd, 0.1, |_, _, a| {
            calls += 1;
            a.fill(1.0);
            if calls == 3 {
                Err("singular")
            } else {
                Ok(())
            }
        });
        assert_eq!(r, Err("singular"));
        assert_eq!((q, qd), ([1.0, 2.0], [3.0, 4.0]));
    }
}
