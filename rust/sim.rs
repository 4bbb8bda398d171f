//! The closed-loop step and the run-until-event loop, with result buffers.
//!
//! One step of length h at time t_k:
//! 1. measurement y_k = quantize(q_k + noise) + sensor faults;
//! 2. residuals: the paper's r = y − ŷ (linear observer), the nonlinear observer's innovation,
//!    the bank's output errors, the generalized-momentum residual;
//! 3. control law v = v_e − Kp (y − q_ref) − Kv q̂̇ (the paper's, with the linear observer's
//!    velocity estimate), clipped at the amplifier's voltage limit;
//! 4. amplifier and actuator faults give the applied voltage and the joint torque;
//! 5. decision logic on the residuals;
//! 6. observer updates with the clipped command and y_k held over the step;
//! 7. plant RK4 step with the torque held; a joint that becomes locked (a jam or a commanded
//!    brake) stops by a perfectly plastic impulse, the others keep their momentum.
//!
//! The state (plant, observers, residual integrators, noise generator, decision) lives in
//! `Simulation`, so a run can stop at an event, be reconfigured, and continue exactly.

use crate::decision::{Decision, DecisionConfig, Family, FAMILIES};
use crate::dynamics::{crba, Data, SingularMassMatrix};
use crate::faults::{self, Fault};
use crate::kernel::head;
use crate::model::{Model, MAX_JOINTS};
use crate::momentum::MomentumResidual;
use crate::observer::{LinearObserver, NonlinearObserver, PackedLinearObserver};
use crate::plant::Plant;
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// v = v_e − Kp (y_sel − q_ref) − Kv q̂̇. Rows of a braked joint are zero (its motor is off).
#[derive(Clone, Debug)]
pub struct Controller {
    pub q_ref: Vec<f64>,
    pub v_e: Vec<f64>,
    pub kp: DMatrix<f64>,
    pub kv: DMatrix<f64>,
    /// Per joint: take the position for the control law from the linear observer's ŷ instead
    /// of the measurement (a sensor declared faulty).
    pub position_from_estimate: Vec<bool>,
}

/// Encoder model: y = Δ round((q + w)/Δ), w ~ N(0, σ²), seeded.
#[derive(Clone, Debug)]
pub struct Sensors {
    pub noise_std: Vec<f64>,
    pub resolution: Vec<f64>,
    pub seed: u64,
}

/// Which velocity feeds the momentum residual.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VelocitySource {
    LinearObserver,
    NonlinearObserver,
}

#[derive(Clone, Debug)]
pub struct ResidualConfig {
    /// Model used by the residual generators (may differ from the plant: parameter errors).
    pub model: Model,
    /// Nonlinear observer bandwidth ω per joint (rad/s), None: not run.
    pub nonlinear_observer: Option<Vec<f64>>,
    /// Momentum-residual gains K_O per joint (1/s), None: not run.
    pub momentum_gain: Option<Vec<f64>>,
    pub velocity_source: VelocitySource,
    /// Observer bank: (fast bandwidth ω, slow bandwidth ω_s (rad/s), update period in steps);
    /// None: not run. Observer j corrects joint j only slowly (ω_s) and every other joint fast
    /// (ω), so its output error on joint j, |y_j − q̂ʲ_j|, reacts to a fault of sensor j while
    /// its other joints keep it on the true trajectory.
    pub bank: Option<(f64, f64, usize)>,
}

#[derive(Clone, Debug)]
pub struct SimConfig {
    pub dt: f64,
    pub controller: Controller,
    pub observer: LinearObserver,
    pub sensors: Sensors,
    pub faults: Vec<Fault>,
    pub residuals: ResidualConfig,
    pub decision: DecisionConfig,
    /// Keep every k-th step in the result buffers.
    pub record_every: usize,
}

/// Ask the kernel to map the spare capacity of `buf` now, in one call, instead of page by page
/// on first write (a 5 s run at 0.1 ms records about 16 MB: 4,000 page faults otherwise).
/// Linux 5.14 and later; elsewhere, or if refused, the pages fault in as usual.
fn prefault(buf: &mut Vec<f64>) {
    #[cfg(target_os = "linux")]
    {
        const POPULATE_MIN: usize = 1 << 20;
        let spare = buf.spare_capacity_mut();
        let bytes = std::mem::size_of_val(spare);
        if bytes < POPULATE_MIN {
            return;
        }
        // SAFETY: sysconf has no preconditions.
        let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) }.max(4096) as usize;
        let start = spare.as_mut_ptr() as usize;
        let first = start.div_ceil(page) * page;
        let last = (start + bytes) / page * page;
        if last > first {
            // SAFETY: [first, last) lies inside the allocation of `buf` (its spare capacity,
            // rounded inwards to whole pages); MADV_POPULATE_WRITE only maps those pages (their
            // contents, uninitialized capacity, are not read), and a failure changes nothing.
            unsafe {
                libc::madvise(
                    first as *mut libc::c_void,
                    last - first,
                    libc::MADV_POPULATE_WRITE,
                );
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = buf;
}

/// The velocity estimate `src` names: the linear observer's, or the nonlinear observer's (of
/// `n` joints). A function of the fields, so that callers can hold other fields mutably.
fn velocity_from<'a>(
    src: VelocitySource,
    qd_hat: &'a DVector<f64>,
    nlo: &'a Option<NonlinearObserver>,
    n: usize,
) -> &'a [f64] {
    match src {
        VelocitySource::LinearObserver => qd_hat.as_slice(),
        VelocitySource::NonlinearObserver => &nlo.as_ref().expect("validated").x[n..],
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    EndTime,
    Detection,
    Isolation,
}

/// Time series of one run segment, each row-major (rows = recorded steps).
#[derive(Clone, Debug, Default)]
pub struct Record {
    pub t: Vec<f64>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub y: Vec<f64>,
    pub q_hat: Vec<f64>,
    pub qd_hat: Vec<f64>,
    pub v_cmd: Vec<f64>,
    pub v_applied: Vec<f64>,
    pub r_luenberger: Vec<f64>,
    pub r_momentum: Vec<f64>,
    pub r_innovation: Vec<f64>,
    pub r_bank: Vec<f64>,
    pub qd_nonlinear: Vec<f64>,
    pub locked: Vec<f64>,
}

/// What the first part of a step leaves for the rest of it (filled in place: moving it
/// costs a `memcpy` per step).
#[derive(Default)]
pub(crate) struct StepState {
    pub t: f64,
    /// Joint torque the residual generators assume (from the commanded voltage).
    pub tau_cmd: [f64; MAX_JOINTS],
    /// Joint torque applied to the plant (faults included).
    pub tau: [f64; MAX_JOINTS],
    pub locked: [bool; MAX_JOINTS],
    /// Commanded (clipped) and applied voltages, and the paper's residual y − ŷ.
    pub v_cmd: [f64; MAX_JOINTS],
    pub v_app: [f64; MAX_JOINTS],
    pub r_l: [f64; MAX_JOINTS],
    pub bank_due: bool,
    pub det: bool,
    pub iso: bool,
}

/// Running maxima of |r| per residual family and channel, over [watch_from, split) and from
/// split on: what a campaign keeps of a run instead of its time series.
#[derive(Clone, Debug)]
pub struct Peaks {
    pub watch_from: f64,
    pub split: f64,
    /// Per family (luenberger, momentum, innovation, bank): empty when the family is off.
    pub before: [Vec<f64>; FAMILIES],
    pub after: [Vec<f64>; FAMILIES],
}

impl Peaks {
    pub fn new(watch_from: f64, split: f64) -> Self {
        Peaks {
            watch_from,
            split,
            before: Default::default(),
            after: Default::default(),
        }
    }

    fn update(&mut self, t: f64, residuals: &[Option<&[f64]>; FAMILIES]) {
        if t < self.watch_from {
            return;
        }
        let side = if t < self.split {
            &mut self.before
        } else {
            &mut self.after
        };
        for (peak, r) in side.iter_mut().zip(residuals) {
            if let Some(r) = r {
                if peak.is_empty() {
                    peak.resize(r.len(), 0.0);
                }
                for (p, x) in peak.iter_mut().zip(r.iter()) {
                    *p = p.max(x.abs());
                }
            }
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    Config(String),
    Singular(f64),
    NonFinite(f64),
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Config(s) => write!(f, "{s}"),
            SimError::Singular(t) => write!(f, "the mass matrix is not positive definite at t = {t:.6} s"),
            SimError::NonFinite(t) => write!(f, "the state became non-finite at t = {t:.6} s (step size too large or gains unstable?)"),
        }
    }
}

impl std::error::Error for SimError {}

impl From<SingularMassMatrix> for SimError {
    fn from(_: SingularMassMatrix) -> Self {
        SimError::Singular(f64::NAN)
    }
}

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

/// A closed-loop simulation: configuration plus the complete state.
#[derive(Clone, Debug)]
pub struct Simulation {
    /// The configuration. Change the controller, observer and decision with `reconfigure`,
    /// which also rebuilds what is derived from them (`obs`).
    pub cfg: SimConfig,
    /// `cfg.observer` packed for the per-step products.
    obs: PackedLinearObserver,
    pub(crate) plant: Plant,
    res_data: Data,
    pub t: f64,
    pub step: u64,
    /// Plant state [q, q̇].
    pub x: Vec<f64>,
    /// Linear observer state (deviation from the equilibrium).
    pub z: DVector<f64>,
    pub nlo: Option<NonlinearObserver>,
    pub bank: Vec<NonlinearObserver>,
    pub momentum: Option<MomentumResidual>,
    /// Brakes commanded by the supervisor.
    pub brakes: Vec<bool>,
    /// Sensors declared faulty: the residual generators take the linear observer's estimate
    /// of these joints instead of the measurement.
    pub excluded: Vec<bool>,
    /// The measurements the residual generators use (excluded sensors replaced).
    pub(crate) y_res: Vec<f64>,
    locked_prev: Vec<bool>,
    stuck: Vec<Option<f64>>,
    rng: ChaCha8Rng,
    pub decision: Decision,
    /// When set, `run` keeps the residual peaks here and records no time series.
    pub peaks: Option<Peaks>,
    // scratch
    y: Vec<f64>,
    y_hat: DVector<f64>,
    qd_hat: DVector<f64>,
    r_bank: Vec<f64>,
    innov: Vec<f64>,
}

fn check_vec(name: &str, v: &[f64], n: usize) -> Result<(), SimError> {
    if v.len() != n {
        return Err(SimError::Config(format!(
            "{name}: expected length {n}, got {}",
            v.len()
        )));
    }
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        return Err(SimError::Config(format!(
            "{name}: element {k} is not finite"
        )));
    }
    Ok(())
}

fn check_mat(name: &str, m: &DMatrix<f64>, r: usize, c: usize) -> Result<(), SimError> {
    if m.nrows() != r || m.ncols() != c {
        return Err(SimError::Config(format!(
            "{name}: expected shape ({r}, {c}), got ({}, {})",
            m.nrows(),
            m.ncols()
        )));
    }
    if m.iter().any(|x| !x.is_finite()) {
        return Err(SimError::Config(format!(
            "{name}: contains a non-finite value"
        )));
    }
    Ok(())
}

impl SimConfig {
    pub fn validate(&self, n: usize) -> Result<(), SimError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(SimError::Config(format!(
                "dt: must be a positive step size (s), got {}",
                self.dt
            )));
        }
        let c = &self.controller;
        check_vec("controller.q_ref", &c.q_ref, n)?;
        check_vec("controller.v_e", &c.v_e, n)?;
        check_mat("controller.kp", &c.kp, n, n)?;
        check_mat("controller.kv", &c.kv, n, n)?;
        if c.position_from_estimate.len() != n {
            return Err(SimError::Config(format!(
                "controller.position_from_estimate: expected {n} flags"
            )));
        }
        self.observer.check(n).map_err(SimError::Config)?;
        check_vec("sensors.noise_std", &self.sensors.noise_std, n)?;
        check_vec("sensors.resolution", &self.sensors.resolution, n)?;
        if self
            .sensors
            .noise_std
            .iter()
            .chain(&self.sensors.resolution)
            .any(|&x| x < 0.0)
        {
            return Err(SimError::Config(
                "sensors: noise_std and resolution must be non-negative".into(),
            ));
        }
        for (k, f) in self.faults.iter().enumerate() {
            if f.joint >= n {
                return Err(SimError::Config(format!(
                    "faults[{k}]: joint {} does not exist on a {n}-joint arm",
                    f.joint + 1
                )));
            }
            if !f.onset.is_finite() || f.end.is_nan() || f.end <= f.onset {
                return Err(SimError::Config(format!(
                    "faults[{k}]: needs a finite onset before its end"
                )));
            }
        }
        if self.residuals.model.n() != n {
            return Err(SimError::Config(
                "residuals.model: joint count differs from the plant's".into(),
            ));
        }
        if let Some(w) = &self.residuals.nonlinear_observer {
            check_vec("residuals.nonlinear_observer", w, n)?;
        }
        if let Some(g) = &self.residuals.momentum_gain {
            check_vec("residuals.momentum_gain", g, n)?;
            if self.residuals.velocity_source == VelocitySource::NonlinearObserver
                && self.residuals.nonlinear_observer.is_none()
            {
                return Err(SimError::Config("residuals: the momentum residual's velocity source is the nonlinear observer, which is not configured".into()));
            }
        }
        if let Some((w, ws, every)) = self.residuals.bank {
            if !(w.is_finite() && w > 0.0 && ws.is_finite() && ws > 0.0) || every == 0 {
                return Err(SimError::Config(
                    "residuals.bank: needs a positive bandwidth and period".into(),
                ));
            }
        }
        for (k, thr) in self.decision.thresholds.iter().enumerate() {
            if let Some(t) = thr {
                check_vec(
                    &format!("decision.thresholds[{}]", Family::ALL[k].name()),
                    t,
                    n,
                )?;
                if t.iter().any(|&x| x <= 0.0) {
                    return Err(SimError::Config(format!(
                        "decision.thresholds[{}]: must be positive",
                        Family::ALL[k].name()
                    )));
                }
            }
        }
        if self.decision.enabled.len() != n {
            return Err(SimError::Config(format!(
                "decision.enabled: expected {n} flags"
            )));
        }
        if self.record_every == 0 {
            return Err(SimError::Config("record_every: must be at least 1".into()));
        }
        Ok(())
    }
}

impl Simulation {
    /// A simulation from the plant `model`, initial plant state `x0` (2n) and initial linear
    /// observer state `z0`; the nonlinear observers start at `x0`.
    pub fn new(model: Model, cfg: SimConfig, x0: &[f64], z0: &[f64]) -> Result<Self, SimError> {
        let n = model.n();
        cfg.validate(n)?;
        check_vec("x0", x0, 2 * n)?;
        check_vec("z0", z0, cfg.observer.nz())?;
        let nlo = cfg
            .residuals
            .nonlinear_observer
            .as_ref()
            .map(|w| NonlinearObserver::new(w, vec![true; n], x0));
        let bank = match cfg.residuals.bank {
            Some((w, ws, _)) => (0..n)
                .map(|k| {
                    let omega: Vec<f64> = (0..n).map(|i| if i == k { ws } else { w }).collect();
                    NonlinearObserver::new(&omega, vec![true; n], x0)
                })
                .collect(),
            None => Vec::new(),
        };
        let momentum = cfg
            .residuals
            .momentum_gain
            .clone()
            .map(MomentumResidual::new);
        let res_data = Data::new(&cfg.residuals.model);
        let rng = ChaCha8Rng::seed_from_u64(cfg.sensors.seed);
        let nf = cfg.faults.len();
        Ok(Simulation {
            decision: Decision::new(cfg.decision.clone()),
            obs: PackedLinearObserver::new(&cfg.observer),
            cfg,
            plant: Plant::new(model),
            res_data,
            t: 0.0,
            step: 0,
            x: x0.to_vec(),
            z: DVector::from_column_slice(z0),
            nlo,
            bank,
            momentum,
            brakes: vec![false; n],
            excluded: vec![false; n],
            y_res: vec![0.0; n],
            locked_prev: vec![false; n],
            stuck: vec![None; nf],
            rng,
            peaks: None,
            y: vec![0.0; n],
            y_hat: DVector::zeros(n),
            qd_hat: DVector::zeros(n),
            r_bank: vec![0.0; n],
            innov: vec![0.0; n],
        })
    }

    pub fn n(&self) -> usize {
        self.plant.n()
    }

    pub fn model(&self) -> &Model {
        &self.plant.model
    }

    /// Replace the controller, linear observer (with its new state `z`) and decision
    /// configuration, keeping everything else (plant state, nonlinear observers, noise).
    pub fn reconfigure(
        &mut self,
        controller: Controller,
        observer: LinearObserver,
        z: &[f64],
        decision: DecisionConfig,
    ) -> Result<(), SimError> {
        let mut cfg = self.cfg.clone();
        cfg.controller = controller;
        cfg.observer = observer;
        cfg.decision = decision;
        cfg.validate(self.n())?;
        check_vec("z", z, cfg.observer.nz())?;
        self.z = DVector::from_column_slice(z);
        self.decision.reset(cfg.decision.clone());
        self.obs = PackedLinearObserver::new(&cfg.observer);
        self.cfg = cfg;
        Ok(())
    }

    /// Apply the brake of joint `j` (0-based) now: the joint stops by a plastic impulse.
    pub fn brake(&mut self, j: usize) -> Result<(), SimError> {
        if j >= self.n() {
            return Err(SimError::Config(format!(
                "brake: joint {} does not exist",
                j + 1
            )));
        }
        let held_before = self.brakes.clone();
        self.brakes[j] = true;
        let mut locked = self.brakes.clone();
        faults::jammed(&self.cfg.faults, self.t, &mut locked);
        self.apply_locks(&locked)?;
        // the residual generators know of the brake: the nonlinear observer's estimate stops
        // the same way, the bank restarts from it, the momentum residual from the new momentum
        let res_model = &self.cfg.residuals.model;
        if let Some(nlo) = &mut self.nlo {
            plastic_stop(res_model, &mut nlo.x, &held_before, j)
                .map_err(|_| SimError::Singular(self.t))?;
            for ob in self.bank.iter_mut() {
                ob.x.copy_from_slice(&nlo.x);
            }
        } else {
            for ob in self.bank.iter_mut() {
                plastic_stop(res_model, &mut ob.x, &held_before, j)
                    .map_err(|_| SimError::Singular(self.t))?;
            }
        }
        if let Some(m) = &mut self.momentum {
            m.restart();
        }
        Ok(())
    }

    /// Declare the sensor of joint `j` (0-based) faulty: the nonlinear observers, the bank and
    /// the momentum residual take the linear observer's estimate of that joint (the supervisor
    /// re-designs that observer without the sensor) in place of the measurement.
    pub fn exclude_sensor(&mut self, j: usize) -> Result<(), SimError> {
        if j >= self.n() {
            return Err(SimError::Config(format!(
                "exclude_sensor: joint {} does not exist",
                j + 1
            )));
        }
        self.excluded[j] = true;
        // the nonlinear observers restart joint j from the linear observer's estimate (which
        // the supervisor re-designs without the faulty sensor) and are corrected with it from
        // now on, instead of running that joint open loop
        let n = self.n();
        with_n!(n, N => self.obs.outputs::<N>(
            self.z.as_slice(),
            self.y_hat.as_mut_slice(),
            self.qd_hat.as_mut_slice(),
        ));
        for ob in self.nlo.iter_mut().chain(self.bank.iter_mut()) {
            ob.x[j] = self.y_hat[j];
            ob.x[n + j] = if self.brakes[j] { 0.0 } else { self.qd_hat[j] };
        }
        if let Some(m) = &mut self.momentum {
            m.restart();
        }
        Ok(())
    }

    /// Stop newly locked joints by a plastic impulse (see `plastic_stop`), each with the
    /// joints locked before it held, so a second joint locking in the same step sees the first.
    fn apply_locks(&mut self, locked: &[bool]) -> Result<(), SimError> {
        let n = self.n();
        for j in 0..n {
            if locked[j] && !self.locked_prev[j] {
                plastic_stop(&self.plant.model, &mut self.x, &self.locked_prev, j)
                    .map_err(|_| SimError::Singular(self.t))?;
                self.locked_prev[j] = true;
            }
        }
        self.locked_prev.copy_from_slice(locked);
        Ok(())
    }

    /// Run until `t_end` (s) or the first event asked for; returns the record and the reason.
    pub fn run(
        &mut self,
        t_end: f64,
        stop_on_detection: bool,
        stop_on_isolation: bool,
    ) -> Result<(Record, StopReason), SimError> {
        let steps = self.steps_to(t_end);
        self.run_steps(steps, stop_on_detection, stop_on_isolation)
    }

    /// `run` for a number of steps (what `run` counts once from `t_end`). On x86-64 CPUs with
    /// FMA and AVX2 (checked at run time) the loop runs in a copy compiled for them, with the
    /// step inlined; it performs the same IEEE operations (as the kernels' copies, see
    /// `kernel.rs`), so its results are the same bit for bit.
    pub(crate) fn run_steps(
        &mut self,
        steps: usize,
        stop_on_detection: bool,
        stop_on_isolation: bool,
    ) -> Result<(Record, StopReason), SimError> {
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx2,fma")]
            unsafe fn fast(
                sim: &mut Simulation,
                steps: usize,
                stop_on_detection: bool,
                stop_on_isolation: bool,
            ) -> Result<(Record, StopReason), SimError> {
                sim.run_steps_plain(steps, stop_on_detection, stop_on_isolation)
            }
            if std::is_x86_feature_detected!("fma") && std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports the features `fast` is compiled for.
                return unsafe { fast(self, steps, stop_on_detection, stop_on_isolation) };
            }
        }
        self.run_steps_plain(steps, stop_on_detection, stop_on_isolation)
    }

    /// `run_steps` in the baseline instruction set.
    #[inline(always)]
    pub(crate) fn run_steps_plain(
        &mut self,
        steps: usize,
        stop_on_detection: bool,
        stop_on_isolation: bool,
    ) -> Result<(Record, StopReason), SimError> {
        with_n!(self.n(), N => self.run_steps_n::<N>(steps, stop_on_detection, stop_on_isolation))
    }

    /// `run_steps_plain` for the model's `N` joints.
    #[inline(always)]
    fn run_steps_n<const N: usize>(
        &mut self,
        steps: usize,
        stop_on_detection: bool,
        stop_on_isolation: bool,
    ) -> Result<(Record, StopReason), SimError> {
        let n = N;
        let every = self.cfg.record_every;
        let mut rec = Record::default();
        let cap = if self.peaks.is_some() {
            0
        } else {
            steps / every + 2
        };
        for buf in [
            &mut rec.q,
            &mut rec.qd,
            &mut rec.y,
            &mut rec.q_hat,
            &mut rec.qd_hat,
            &mut rec.v_cmd,
            &mut rec.v_applied,
            &mut rec.r_luenberger,
            &mut rec.locked,
        ] {
            buf.reserve(cap * n);
            prefault(buf);
        }
        rec.t.reserve(cap);
        prefault(&mut rec.t);
        let mut reason = StopReason::EndTime;
        let mut st = StepState::default();
        for _ in 0..steps {
            self.step_begin::<N>(&mut st, &mut rec)?;
            self.step_observers(&st)?;
            self.step_plant::<N>(&st)?;
            self.step_end::<N>(&st)?;
            let (det, iso) = (st.det, st.iso);
            if (stop_on_detection && det) || (stop_on_isolation && iso) {
                reason = if iso && stop_on_isolation {
                    StopReason::Isolation
                } else {
                    StopReason::Detection
                };
                break;
            }
        }
        Ok((rec, reason))
    }

    /// The number of steps from now to `t_end`.
    pub fn steps_to(&self, t_end: f64) -> usize {
        ((t_end - self.t) / self.cfg.dt - 1e-9).ceil().max(0.0) as usize
    }

    /// One step's first part: locks, measurement, residuals and estimates, control law and
    /// faults, momentum, decision, record (or peaks), linear observer update. What the rest of
    /// the step needs is written to `st`.
    #[inline(always)]
    pub(crate) fn step_begin<const N: usize>(
        &mut self,
        st: &mut StepState,
        rec: &mut Record,
    ) -> Result<(), SimError> {
        self.step_measure::<N>(st)?;
        self.momentum_terms();
        self.step_decide::<N>(st, rec);
        Ok(())
    }

    /// The momentum residual's terms at the measurements of `step_measure` (if it runs).
    #[inline(always)]
    pub(crate) fn momentum_terms(&mut self) {
        if let Some(m) = &mut self.momentum {
            let n = self.plant.n();
            let src = self.cfg.residuals.velocity_source;
            let qd_src = velocity_from(src, &self.qd_hat, &self.nlo, n);
            m.compute_terms(
                &self.cfg.residuals.model,
                &mut self.res_data,
                &self.y_res,
                qd_src,
            );
        }
    }

    /// The velocity the momentum residual uses (`ResidualConfig::velocity_source`).
    pub(crate) fn momentum_velocity(&self) -> &[f64] {
        let src = self.cfg.residuals.velocity_source;
        velocity_from(src, &self.qd_hat, &self.nlo, self.n())
    }

    /// `step_begin` up to the momentum terms: locks, measurement, residuals and estimates,
    /// control law and faults, and the measurements the residual generators use.
    #[inline(always)]
    pub(crate) fn step_measure<const N: usize>(
        &mut self,
        st: &mut StepState,
    ) -> Result<(), SimError> {
        debug_assert_eq!(
            N,
            self.n(),
            "the step is compiled for the model's joint count"
        );
        let n = N;
        let StepState {
            v_cmd,
            v_app,
            tau_cmd,
            tau,
            r_l,
            locked,
            ..
        } = st;
        locked.fill(false);
        let t = self.t;
        // 1. locks active now (faults and brakes)
        locked[..n].copy_from_slice(&self.brakes[..n]);
        faults::jammed(&self.cfg.faults, t, &mut locked[..n]);
        if locked[..n] != self.locked_prev[..n] {
            self.apply_locks(&locked[..n])?;
        }
        // 2. measurement
        for i in 0..n {
            let mut yi = self.x[i];
            let s = self.cfg.sensors.noise_std[i];
            if s > 0.0 {
                let w: f64 = StandardNormal.sample(&mut self.rng);
                yi += s * w;
            }
            let res = self.cfg.sensors.resolution[i];
            if res > 0.0 {
                yi = res * (yi / res).round();
            }
            self.y[i] = yi;
        }
        faults::apply_to_measurement(&self.cfg.faults, t, &mut self.y, &mut self.stuck);
        // 3. residuals and estimates
        self.obs.outputs::<N>(
            self.z.as_slice(),
            self.y_hat.as_mut_slice(),
            self.qd_hat.as_mut_slice(),
        );
        for i in 0..n {
            r_l[i] = self.y[i] - self.y_hat[i];
        }
        if let Some(nlo) = &self.nlo {
            nlo.innovation(&self.y, &mut self.innov);
        }
        // 4. control law, clipping, actuator faults
        let c = &self.cfg.controller;
        let mut e = [0.0; MAX_JOINTS];
        for j in 0..n {
            let pos = if c.position_from_estimate[j] {
                self.y_hat[j]
            } else {
                self.y[j]
            };
            e[j] = pos - c.q_ref[j];
        }
        let qd_hat = self.qd_hat.as_slice();
        for i in 0..n {
            let mut v = c.v_e[i];
            for j in 0..n {
                v -= c.kp[(i, j)] * e[j] + c.kv[(i, j)] * qd_hat[j];
            }
            let lim = self.plant.model.joints[i].voltage_limit;
            v_cmd[i] = if self.brakes[i] {
                0.0
            } else {
                v.clamp(-lim, lim)
            };
        }
        v_app[..n].copy_from_slice(&v_cmd[..n]);
        faults::apply_to_voltage(&self.cfg.faults, t, &mut v_app[..n]);
        self.plant.motor_torque(&v_app[..n], &mut tau[..n]);
        faults::apply_to_torque(&self.cfg.faults, t, &mut tau[..n]);
        let res_model = &self.cfg.residuals.model;
        for i in 0..n {
            tau_cmd[i] = res_model.joints[i].torque_per_volt() * v_cmd[i];
        }
        // 5. generalized momentum at (y, q̂̇), excluded sensors replaced by estimates
        self.y_res[..n].copy_from_slice(&self.y[..n]);
        for i in 0..n {
            if self.excluded[i] {
                self.y_res[i] = self.y_hat[i];
            }
        }
        (st.t, st.bank_due, st.det, st.iso) = (t, false, false, false);
        Ok(())
    }

    /// `step_begin` from the momentum terms on (computed into `self.momentum` for the
    /// measurements of `step_measure`): the momentum residual, the bank residuals, the
    /// decision, the record (or peaks) and the linear observer's update.
    #[inline(always)]
    pub(crate) fn step_decide<const N: usize>(&mut self, st: &mut StepState, rec: &mut Record) {
        debug_assert_eq!(
            N,
            self.n(),
            "the step is compiled for the model's joint count"
        );
        let n = N;
        let h = self.cfg.dt;
        let every = self.cfg.record_every;
        let t = st.t;
        let (v_cmd, v_app, r_l, locked) = (&st.v_cmd, &st.v_app, &st.r_l, &st.locked);
        let res_model = &self.cfg.residuals.model;
        if let Some(m) = &mut self.momentum {
            let src = self.cfg.residuals.velocity_source;
            let qd_src = velocity_from(src, &self.qd_hat, &self.nlo, n);
            m.advance(res_model, qd_src, &st.tau_cmd[..n], h);
        }
        // bank residuals: observer j's output error on its slowly corrected joint j
        let bank_period = self.bank_period();
        let bank_due = !self.bank.is_empty() && self.step % bank_period as u64 == 0;
        if bank_due {
            for (kb, ob) in self.bank.iter().enumerate() {
                self.r_bank[kb] = if self.excluded[kb] {
                    0.0
                } else {
                    self.y[kb] - ob.x[kb]
                };
            }
        }
        // 6. decision
        let fams: [Option<&[f64]>; FAMILIES] = [
            Some(&r_l[..n]),
            self.momentum.as_ref().map(|m| m.r.as_slice()),
            self.nlo.as_ref().map(|_| self.innov.as_slice()),
            if self.bank.is_empty() {
                None
            } else {
                Some(self.r_bank.as_slice())
            },
        ];
        let (y, x_res) = (&self.y_res, &mut self.res_data);
        let mut mass = || {
            crba(res_model, x_res, y);
            let mut m = x_res.mass_matrix();
            for i in 0..n {
                m[(i, i)] += res_model.joints[i].armature();
            }
            Some(m)
        };
        let (det, iso) = self.decision.update(t, fams, &mut mass);
        // record
        if let Some(p) = &mut self.peaks {
            p.update(t, &fams);
        } else if self.step % every as u64 == 0 {
            rec.t.push(t);
            rec.q.extend_from_slice(&self.x[..n]);
            rec.qd.extend_from_slice(&self.x[n..2 * n]);
            rec.y.extend_from_slice(&self.y[..n]);
            rec.q_hat.extend_from_slice(&self.y_hat.as_slice()[..n]);
            rec.qd_hat.extend_from_slice(&self.qd_hat.as_slice()[..n]);
            rec.v_cmd.extend_from_slice(&v_cmd[..n]);
            rec.v_applied.extend_from_slice(&v_app[..n]);
            rec.r_luenberger.extend_from_slice(&r_l[..n]);
            if let Some(m) = &self.momentum {
                rec.r_momentum.extend_from_slice(&m.r[..n]);
            }
            if let Some(nlo) = &self.nlo {
                rec.r_innovation.extend_from_slice(&self.innov[..n]);
                rec.qd_nonlinear.extend_from_slice(&nlo.x[n..2 * n]);
            }
            if !self.bank.is_empty() {
                rec.r_bank.extend_from_slice(&self.r_bank[..n]);
            }
            let locked: [f64; N] = std::array::from_fn(|i| if locked[i] { 1.0 } else { 0.0 });
            rec.locked.extend_from_slice(&locked);
        }
        // 7. observer updates with the clipped command and y held over the step
        self.obs
            .update::<N>(self.z.as_mut_slice(), &v_cmd[..n], &self.y);
        (st.bank_due, st.det, st.iso) = (bank_due, det, iso);
    }

    /// The nonlinear observer and (when due) the bank, each one dynamics evaluation.
    #[inline(always)]
    fn step_observers(&mut self, st: &StepState) -> Result<(), SimError> {
        self.step_nlo(st)?;
        self.step_bank_from(st, 0)
    }

    /// The nonlinear observer's update.
    #[inline(always)]
    pub(crate) fn step_nlo(&mut self, st: &StepState) -> Result<(), SimError> {
        let n = self.n();
        if let Some(nlo) = &mut self.nlo {
            nlo.update(
                &self.cfg.residuals.model,
                &mut self.res_data,
                &st.tau_cmd[..n],
                &self.y_res,
                &self.brakes,
                self.cfg.dt,
            )
            .map_err(|_| SimError::Singular(st.t))?;
        }
        Ok(())
    }

    /// The updates of bank observers `first..` when the bank is due.
    #[inline(always)]
    pub(crate) fn step_bank_from(&mut self, st: &StepState, first: usize) -> Result<(), SimError> {
        if !st.bank_due {
            return Ok(());
        }
        let n = self.n();
        let hb = self.bank_step();
        for ob in self.bank.iter_mut().skip(first) {
            ob.update(
                &self.cfg.residuals.model,
                &mut self.res_data,
                &st.tau_cmd[..n],
                &self.y_res,
                &self.brakes,
                hb,
            )
            .map_err(|_| SimError::Singular(st.t))?;
        }
        Ok(())
    }

    /// The bank's integration step (s): it is updated every `bank_period` steps.
    pub(crate) fn bank_step(&self) -> f64 {
        self.cfg.dt * self.bank_period() as f64
    }

    /// The plant's RK4 step.
    #[inline(always)]
    pub(crate) fn step_plant<const N: usize>(&mut self, st: &StepState) -> Result<(), SimError> {
        let (t, tau, locked) = (st.t, &st.tau, &st.locked);
        // 8. plant
        self.plant
            .step_n::<N>(&mut self.x, head(tau), Some(head(locked)), self.cfg.dt)
            .map_err(|_| SimError::Singular(t))?;
        Ok(())
    }

    /// The step's end: locked joints at rest, the state checked, the clock advanced.
    #[inline(always)]
    pub(crate) fn step_end<const N: usize>(&mut self, st: &StepState) -> Result<(), SimError> {
        let n = N;
        let (t, locked) = (st.t, &st.locked);
        let h = self.cfg.dt;
        for i in 0..n {
            if locked[i] {
                self.x[n + i] = 0.0;
            }
        }
        if self.x[..2 * n].iter().any(|v| !v.is_finite()) {
            return Err(SimError::NonFinite(t));
        }
        self.step += 1;
        self.t = self.step as f64 * h;
        Ok(())
    }

    /// Steps between two bank updates.
    pub(crate) fn bank_period(&self) -> usize {
        self.cfg.residuals.bank.map_or(1, |b| b.2)
    }
}
