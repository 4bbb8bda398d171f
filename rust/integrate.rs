//! Fixed-step fourth-order Runge-Kutta for the second-order system q̈ = f(q, q̇), that is for the
//! state x = [q, q̇] with ẋ = [q̇, f(q, q̇)]: allocation-free, on fixed-size arrays.

/// Advance (`q`, `qd`) by one RK4 step of length `h`; `f(q, qd, qdd)` writes q̈. Written out
/// for x = [q, q̇], the stages are the textbook ones: k_s = (q̇_s, f(q_s, q̇_s)) with
/// (q_s, q̇_s) = (q₀, q̇₀) + c_s h k_{s-1}, and x += h/6 (k1 + 2 k2 + 2 k3 + k4). The first
/// error returned by `f` aborts the step and leaves `q` and `qd` unchanged.
#[inline(always)]
pub fn rk4_second_order<const N: usize, E>(
    q: &mut [f64; N],
    qd: &mut [f64; N],
    h: f64,
    mut f: impl FnMut(&[f64; N], &[f64; N], &mut [f64; N]) -> Result<(), E>,
) -> Result<(), E> {
    let (q0, v1) = (*q, *qd);
    let (mut a1, mut a2, mut a3, mut a4) = ([0.0; N], [0.0; N], [0.0; N], [0.0; N]);
    let (mut qs, mut v2, mut v3, mut v4) = ([0.0; N], [0.0; N], [0.0; N], [0.0; N]);
    f(&q0, &v1, &mut a1)?;
    for i in 0..N {
        qs[i] = q0[i] + 0.5 * h * v1[i];
        v2[i] = v1[i] + 0.5 * h * a1[i];
    }
    f(&qs, &v2, &mut a2)?;
    for i in 0..N {
        qs[i] = q0[i] + 0.5 * h * v2[i];
        v3[i] = v1[i] + 0.5 * h * a2[i];
    }
    f(&qs, &v3, &mut a3)?;
    for i in 0..N {
        qs[i] = q0[i] + h * v3[i];
        v4[i] = v1[i] + h * a3[i];
    }
    f(&qs, &v4, &mut a4)?;
    for i in 0..N {
        q[i] = q0[i] + h / 6.0 * (v1[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
        qd[i] = v1[i] + h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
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
                rk4_second_order::<1, ()>(&mut q, &mut qd, h, |q, _, a| {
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
