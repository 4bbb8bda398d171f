//! The 10-state (2n-state) motorised plant x = [q, q̇] of the paper's eq. 3, integrated by RK4
//! with the input held over each step.

use crate::dynamics::{
    forward_dynamics, forward_dynamics_lanes, forward_dynamics_mv, forward_dynamics_near_mv, Data,
    KernelModel, SingularMassMatrix,
};
use crate::integrate::rk4_second_order;
use crate::kernel::{head, head_mut};
use crate::lanes::{F64x4, LANES};
use crate::model::{Model, MAX_JOINTS};

/// Plant workspace: model, dynamics scratch and RK4 buffers.
#[derive(Clone, Debug)]
pub struct Plant {
    pub model: Model,
    pub data: Data,
    qdd: [f64; MAX_JOINTS],
}

impl Plant {
    pub fn new(model: Model) -> Self {
        let data = Data::new(&model);
        Plant {
            model,
            data,
            qdd: [0.0; MAX_JOINTS],
        }
    }

    pub fn n(&self) -> usize {
        self.model.n()
    }

    /// ẋ = [q̇, q̈(q, q̇, torque)] for the state `x` = [q, q̇]; `torque` is the joint-side torque.
    pub fn derivative(
        &mut self,
        x: &[f64],
        torque: &[f64],
        locked: Option<&[bool]>,
        dx: &mut [f64],
    ) -> Result<(), SingularMassMatrix> {
        let n = self.n();
        let (q, qd) = x.split_at(n);
        forward_dynamics(
            &self.model,
            &mut self.data,
            q,
            qd,
            torque,
            locked,
            &mut self.qdd,
        )?;
        dx[..n].copy_from_slice(qd);
        dx[n..2 * n].copy_from_slice(&self.qdd[..n]);
        Ok(())
    }

    /// One RK4 step of length `h` with joint-side `torque` held constant over the step.
    pub fn step(
        &mut self,
        x: &mut [f64],
        torque: &[f64],
        locked: Option<&[bool]>,
        h: f64,
    ) -> Result<(), SingularMassMatrix> {
        with_n!(self.n(), N => self.step_n::<N>(x, head(torque), locked.map(head), h))
    }

    /// `step` for the model's `N` joints.
    #[inline(always)]
    pub(crate) fn step_n<const N: usize>(
        &mut self,
        x: &mut [f64],
        torque: &[f64; N],
        locked: Option<&[bool; N]>,
        h: f64,
    ) -> Result<(), SingularMassMatrix> {
        let (q, qd) = x[..2 * N].split_at_mut(N);
        plant_step_n::<N>(
            &self.model,
            &mut self.data,
            head_mut(q),
            head_mut(qd),
            torque,
            locked,
            h,
        )
    }

    /// Joint-side motor torque N Kc K v for the applied voltages `v`.
    pub fn motor_torque(&self, v: &[f64], out: &mut [f64]) {
        for (i, j) in self.model.joints.iter().enumerate() {
            out[i] = j.torque_per_volt() * v[i];
        }
    }

    /// Open-loop simulation: `voltages` is steps x n (row-major), held over each step of `h`.
    /// Returns the states, (steps + 1) x 2n row-major, the initial state first.
    pub fn simulate_open_loop(
        &mut self,
        x0: &[f64],
        voltages: &[f64],
        h: f64,
    ) -> Result<Vec<f64>, SingularMassMatrix> {
        let n = self.n();
        let steps = voltages.len() / n;
        let mut out = Vec::with_capacity((steps + 1) * 2 * n);
        let mut x = x0.to_vec();
        out.extend_from_slice(&x);
        let mut torque = [0.0; MAX_JOINTS];
        for k in 0..steps {
            self.motor_torque(&voltages[k * n..(k + 1) * n], &mut torque);
            self.step(&mut x, &torque[..n], None, h)?;
            out.extend_from_slice(&x);
        }
        Ok(out)
    }
}

/// One RK4 step of four plants at once, lane l with the constants of `km`'s lane l (see
/// `KernelModel::from_lanes`), its state, torque and locks; each lane computes bit for bit what
/// `Plant::step` computes for it. On an error (a lane's mass matrix not positive definite)
/// nothing is changed.
#[allow(clippy::too_many_arguments)]
pub fn step_lanes<const N: usize>(
    km: &KernelModel<F64x4>,
    data: &mut Data<F64x4>,
    q: &mut [F64x4; N],
    qd: &mut [F64x4; N],
    torque: &[F64x4; N],
    locked: &[[bool; LANES]; N],
    h: f64,
) -> Result<(), SingularMassMatrix> {
    let q0 = *q;
    let mut base = None;
    let (mut q1, mut qd1) = (*q, *qd);
    rk4_second_order(&mut q1, &mut qd1, h, |qs, vs, qdd| {
        let near = base.as_ref().map(|b| (b, &q0));
        forward_dynamics_lanes(km, data, near, qs, vs, torque, Some(locked), qdd)?;
        if base.is_none() {
            base = Some(data.sin_cos::<N>());
        }
        Ok(())
    })?;
    (*q, *qd) = (q1, qd1);
    Ok(())
}

#[inline(always)]
fn plant_step_n<const N: usize>(
    model: &Model,
    data: &mut Data,
    q: &mut [f64; N],
    qd: &mut [f64; N],
    torque: &[f64; N],
    locked: Option<&[bool; N]>,
    h: f64,
) -> Result<(), SingularMassMatrix> {
    // the first stage is at q0; the others near it, so their sines and cosines follow from
    // those of q0 (Data::update_rotations_near)
    let q0 = *q;
    let mut base = None;
    rk4_second_order(q, qd, h, |qs, vs, qdd| match &base {
        None => {
            forward_dynamics_mv(model, data, qs, vs, torque, locked, qdd)?;
            base = Some(data.sin_cos::<N>());
            Ok(())
        }
        Some(b) => forward_dynamics_near_mv(model, data, b, &q0, qs, vs, torque, locked, qdd),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::energy;
    use crate::model::PAPER5_TOML;

    /// Without friction and input, the total energy is conserved to a tolerance that shrinks
    /// about 16x when the step halves.
    #[test]
    fn energy_conservation_converges_at_fourth_order() {
        let mut spec = Model::from_toml_str(PAPER5_TOML, "paper5").unwrap().spec;
        for j in spec.joints.iter_mut() {
            j.motor.viscous_friction = 0.0;
        }
        let model = Model::from_spec(spec, "paper5-frictionless").unwrap();
        let x0 = [0.3, 0.2, 0.7, 0.1, -0.4, 1.0, -0.5, 0.8, 1.2, -2.0];
        let drift = |h: f64| {
            let mut p = Plant::new(model.clone());
            let steps = (0.5 / h).round() as usize;
            let xs = p.simulate_open_loop(&x0, &vec![0.0; steps * 5], h).unwrap();
            let mut d = Data::new(&model);
            let e0 = {
                let (t, u) = energy(&model, &mut d, &x0[..5], &x0[5..]);
                t + u
            };
            let last = &xs[xs.len() - 10..];
            let (t, u) = energy(&model, &mut d, &last[..5], &last[5..]);
            (t + u - e0).abs()
        };
        let (a, b) = (drift(4e-3), drift(2e-3));
        let ratio = a / b;
        assert!(
            ratio > 10.0 && ratio < 25.0,
            "energy drift {a:e} -> {b:e}, ratio {ratio}"
        );
    }
}
