//! A run that diverged: which part of the loop became non-finite, and the likely cause, in
//! one line (`SimError::Diverged`). Cold code, reached only when a run fails.

use super::limits::{num, MOMENTUM_BOUND, OBSERVER_BOUND};
use super::{SimError, Simulation};
use crate::faults::Fault;

/// A part of the closed loop whose state or output can diverge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Part {
    Plant,
    LinearObserver,
    NonlinearObserver,
    /// The bank's observer of joint k (0-based).
    Bank(usize),
    /// The momentum residual of joint j (0-based).
    Momentum(usize),
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Largest |x| of `v` (finite values only), for messages.
fn largest(v: &[f64]) -> f64 {
    v.iter()
        .filter(|x| x.is_finite())
        .fold(0.0f64, |a, x| a.max(x.abs()))
}

/// `a fault magnitude of 1e+300 N m (actuator_torque on joint 3 from t = 3 s)`.
fn fault_text(f: &Fault) -> String {
    let info = f.kind.info();
    let what = match (f.kind.value(), info.unit) {
        (Some(v), Some(unit)) => format!("a fault magnitude of {} {unit} (", num(v)),
        _ => "a fault (".to_string(),
    };
    format!(
        "{what}{} on joint {} from t = {} s)",
        info.name,
        f.joint + 1,
        num(f.onset)
    )
}

impl Simulation {
    /// The first part (in the order plant, linear observer, nonlinear observer, bank,
    /// momentum residual) that is not finite now; the plant when all are.
    #[cold]
    pub(crate) fn first_non_finite(&self) -> Part {
        let n = self.n();
        if !finite(&self.x) {
            return Part::Plant;
        }
        if !finite(self.z.as_slice()) {
            return Part::LinearObserver;
        }
        if self.nlo.as_ref().is_some_and(|o| !finite(&o.x)) {
            return Part::NonlinearObserver;
        }
        if let Some(k) = self.bank.iter().position(|o| !finite(&o.x)) {
            return Part::Bank(k);
        }
        if let Some(m) = &self.momentum {
            if let Some(j) = m.r[..n].iter().position(|r| !r.is_finite()) {
                return Part::Momentum(j);
            }
        }
        Part::Plant
    }

    /// The faults active at `t` that act on `sensors` (or on actuators), the one of largest
    /// magnitude first.
    fn active_faults(&self, t: f64, sensors: bool) -> Vec<&Fault> {
        let mut v: Vec<&Fault> = self
            .cfg
            .faults
            .iter()
            .filter(|f| f.active(t) && f.kind.is_sensor() == sensors)
            .collect();
        v.sort_by(|a, b| {
            let m = |f: &Fault| f.kind.value().map_or(0.0, f64::abs);
            m(b).total_cmp(&m(a))
        });
        v
    }

    /// `SimError::Diverged` for `part` at `t` (s): what is not finite, when, and the likely
    /// cause: a gain beyond its stability bound, an active fault (on the actuators for the
    /// plant, on the sensors first for the generators), or the step.
    #[cold]
    #[inline(never)]
    pub(crate) fn diverged(&self, part: Part, t: f64) -> SimError {
        let n = self.n();
        let dt = self.cfg.dt;
        let what = match part {
            Part::Plant => "plant state".to_string(),
            Part::LinearObserver => "linear observer state".to_string(),
            Part::NonlinearObserver => "nonlinear observer state".to_string(),
            Part::Bank(k) => format!("state of the observer bank's observer {}", k + 1),
            Part::Momentum(j) => format!("momentum residual of joint {}", j + 1),
        };
        // a gain beyond its bound (refused by `SimConfig::validate`; set otherwise)
        let res = &self.cfg.residuals;
        let gain = match part {
            Part::NonlinearObserver => res.nonlinear_observer.as_ref().and_then(|w| {
                let w = w.iter().fold(0.0f64, |a, b| a.max(*b));
                (w * dt >= OBSERVER_BOUND).then(|| {
                    format!(
                        "nonlinear_observer ω × dt = {} exceeds {}",
                        num(w * dt),
                        num(OBSERVER_BOUND)
                    )
                })
            }),
            Part::Bank(_) => res.bank.and_then(|(w, ws, every)| {
                let h = dt * every as f64;
                (w.max(ws) * h >= OBSERVER_BOUND).then(|| {
                    format!(
                        "bank ω × dt × period = {} exceeds {}",
                        num(w.max(ws) * h),
                        num(OBSERVER_BOUND)
                    )
                })
            }),
            Part::Momentum(j) => res.momentum_gain.as_ref().and_then(|g| {
                (g[j] * dt >= MOMENTUM_BOUND).then(|| {
                    format!(
                        "momentum_gain K_O × dt = {} exceeds {}",
                        num(g[j] * dt),
                        num(MOMENTUM_BOUND)
                    )
                })
            }),
            _ => None,
        };
        let plant_faults = self.active_faults(t, false);
        let sensor_faults = self.active_faults(t, true);
        let qd_max = largest(&self.x[n..]);
        let cause = if let Some(g) = gain {
            g
        } else if part == Part::Plant {
            match plant_faults.first() {
                Some(f) => fault_text(f),
                None => format!(
                    "no actuator fault is active: the step dt = {} s is likely too large for \
                     the arm's dynamics (|q̇| reached {} rad/s)",
                    num(dt),
                    num(qd_max)
                ),
            }
        } else if let Some(f) = sensor_faults.first() {
            fault_text(f)
        } else if let Some(f) = plant_faults.first() {
            format!(
                "the plant driven by {} (|q̇| reached {} rad/s)",
                fault_text(f),
                num(qd_max)
            )
        } else if part == Part::LinearObserver {
            "the observer's matrices (observer.phi) are not those of a stable observer".into()
        } else {
            format!(
                "no fault is active: the generators' model (residual_robot) departs too far \
                 from the plant, or the step dt = {} s is too large (|q̇| reached {} rad/s)",
                num(dt),
                num(qd_max)
            )
        };
        SimError::Diverged(format!("{what} not finite at t = {} s: {cause}", num(t)))
    }
}
