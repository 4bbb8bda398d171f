//! Generalized-momentum residual (De Luca and Mattone): with p = M(q) q̇ (rotors included),
//! r = K_O [p(t) − p(0) − ∫ (τ + Cᵀ(q, q̇) q̇ − g(q) − D q̇ + r) dt], so that ṙ = K_O (τ_f − r):
//! one decoupled first-order channel per joint, valid along any trajectory, no acceleration.
//!
//! Discrete form, with the torque held over each step (zero-order hold):
//! I_{k} = I_{k−1} + h (β_{k−1} + r_{k−1}), β = τ + Cᵀq̇ − g − D q̇, r_k = K_O (p_k − p_0 − I_k).

use crate::dynamics::{momentum_terms, Data};
use crate::model::{Model, MAX_JOINTS};

#[derive(Clone, Debug)]
pub struct MomentumResidual {
    pub gain: Vec<f64>,
    pub r: Vec<f64>,
    p0: Vec<f64>,
    integral: Vec<f64>,
    beta_prev: Vec<f64>,
    started: bool,
    p: [f64; MAX_JOINTS],
    ct: [f64; MAX_JOINTS],
    g: [f64; MAX_JOINTS],
}

impl MomentumResidual {
    pub fn new(gain: Vec<f64>) -> Self {
        let n = gain.len();
        MomentumResidual {
            gain,
            r: vec![0.0; n],
            p0: vec![0.0; n],
            integral: vec![0.0; n],
            beta_prev: vec![0.0; n],
            started: false,
            p: [0.0; MAX_JOINTS],
            ct: [0.0; MAX_JOINTS],
            g: [0.0; MAX_JOINTS],
        }
    }

    /// Restart the residual from the current momentum (after a known change of the plant,
    /// such as a brake being applied).
    pub fn restart(&mut self) {
        self.started = false;
        self.r.iter_mut().for_each(|x| *x = 0.0);
    }

    /// The first half of a step's update: p, Cᵀq̇ and g at position `q` and velocity estimate
    /// `qd`.
    pub fn compute_terms(&mut self, model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
        momentum_terms(model, data, q, qd, &mut self.p, &mut self.ct, &mut self.g);
    }

    /// The terms `compute_terms` writes, to fill from elsewhere (four runs in lanes).
    pub(crate) fn terms_mut(&mut self) -> (&mut [f64], &mut [f64], &mut [f64]) {
        (&mut self.p, &mut self.ct, &mut self.g)
    }

    /// The second half, with the terms in place: the residual, and β for the torque `torque`
    /// that is about to be held over the next step of `h`.
    pub fn advance(&mut self, model: &Model, qd: &[f64], torque: &[f64], h: f64) {
        let n = model.n();
        if !self.started {
            self.p0.copy_from_slice(&self.p[..n]);
            self.integral.iter_mut().for_each(|x| *x = 0.0);
            self.r.iter_mut().for_each(|x| *x = 0.0);
            self.started = true;
        } else {
            for i in 0..n {
                self.integral[i] += h * (self.beta_prev[i] + self.r[i]);
                self.r[i] = self.gain[i] * (self.p[i] - self.p0[i] - self.integral[i]);
            }
        }
        for i in 0..n {
            self.beta_prev[i] =
                torque[i] + self.ct[i] - self.g[i] - model.joints[i].damping() * qd[i];
        }
    }
}
