//! Many closed-loop runs in parallel (rayon), each reduced to a summary: the events and the
//! peak of every residual channel before and after a reference time (the fault onset).

use super::lockstep::{compatible, run_lanes};
use crate::decision::{Detection, Isolation, FAMILIES};
use crate::lanes::LANES;
use crate::model::Model;
use crate::sim::{Interrupt, LimitEvent, Peaks, RunLimits, SimConfig, SimError, Simulation};
use rayon::prelude::*;

/// One run of a campaign.
#[derive(Clone, Debug)]
pub struct Job {
    pub model: Model,
    pub cfg: SimConfig,
    pub x0: Vec<f64>,
    pub z0: Vec<f64>,
    pub t_end: f64,
    /// Residual peaks are split at this time (the fault onset; +∞ for a fault-free run).
    pub split: f64,
    /// Peaks are taken from this time on (the decision's arm time).
    pub watch_from: f64,
    /// The run's ceilings (its step count; it keeps no record).
    pub limits: RunLimits,
}

#[derive(Clone, Debug)]
pub struct Summary {
    pub detection: Option<Detection>,
    pub isolation: Option<Isolation>,
    pub confirmed: Option<Isolation>,
    pub crossings: usize,
    /// Per family (luenberger, momentum, innovation, bank), per channel: max |r| over
    /// [watch_from, split) and over [split, t_end).
    pub peak_before: [Vec<f64>; FAMILIES],
    pub peak_after: [Vec<f64>; FAMILIES],
    /// Simulated time (s).
    pub t_end: f64,
    /// The run started in lockstep with three others (`lockstep::run_lanes`); it may have
    /// finished alone after one of them failed.
    pub lockstep: bool,
    /// The first time each joint left its limits.
    pub limit_events: Vec<LimitEvent>,
}

/// A job's simulation, keeping peaks instead of time series.
fn start(job: &Job) -> Result<Simulation, SimError> {
    let mut sim = Simulation::new(job.model.clone(), job.cfg.clone(), &job.x0, &job.z0)?;
    sim.peaks = Some(Peaks::new(job.watch_from, job.split));
    sim.limits = job.limits;
    Ok(sim)
}

/// The summary of a job's simulation run to its end.
fn summary(mut sim: Simulation, lockstep: bool) -> Summary {
    let n = sim.n();
    let Peaks { before, after, .. } = sim.peaks.take().expect("set by start");
    // a family that is on has n channels on both sides, even a side with no step in it
    let on = [
        true,
        sim.momentum.is_some(),
        sim.nlo.is_some(),
        !sim.bank.is_empty(),
    ];
    let fill = |mut p: [Vec<f64>; FAMILIES]| {
        for (a, &on) in p.iter_mut().zip(&on) {
            if on && a.is_empty() {
                a.resize(n, 0.0);
            }
        }
        p
    };
    let (peak_before, peak_after) = (fill(before), fill(after));
    Summary {
        detection: sim.decision.detection,
        isolation: sim.decision.isolation,
        confirmed: sim.decision.confirmed,
        crossings: sim.decision.crossings.len(),
        peak_before,
        peak_after,
        t_end: sim.t,
        lockstep,
        limit_events: std::mem::take(&mut sim.limit_events),
    }
}

/// Run one job to its end (the decision keeps recording after a detection), asking
/// `interrupt` every few milliseconds whether to stop (`SimError::Interrupted`).
pub fn run_job(job: &Job, interrupt: &dyn Interrupt) -> Result<Summary, SimError> {
    let mut sim = start(job)?;
    sim.run_with(job.t_end, false, false, interrupt)?;
    Ok(summary(sim, false))
}

/// Run four jobs in lockstep (`lockstep::run_lanes`), or one by one when they cannot be:
/// the summaries are the same either way.
fn run_group(jobs: &[Job], interrupt: &dyn Interrupt) -> Vec<Result<Summary, SimError>> {
    let same_end = jobs
        .iter()
        .all(|j| j.t_end.to_bits() == jobs[0].t_end.to_bits());
    let sims: Vec<Simulation> = match (jobs.len() == LANES && same_end)
        .then(|| jobs.iter().map(start).collect::<Result<Vec<_>, _>>())
    {
        Some(Ok(sims)) => sims,
        _ => return jobs.iter().map(|j| run_job(j, interrupt)).collect(),
    };
    let Ok(mut sims) = <[Simulation; LANES]>::try_from(sims) else {
        unreachable!("a group of LANES jobs")
    };
    let (results, lockstep) = {
        let [a, b, c, d] = &mut sims;
        let lockstep = compatible(&[&mut *a, &mut *b, &mut *c, &mut *d], jobs[0].t_end);
        (run_lanes([a, b, c, d], jobs[0].t_end, interrupt), lockstep)
    };
    sims.into_iter()
        .zip(results)
        .map(|(sim, r)| r.map(|_| summary(sim, lockstep)))
        .collect()
}

/// Run every job, in parallel on `threads` worker threads (0: rayon's default), four at a
/// time in lockstep when there are at least four per thread. Jobs keep residual peaks, not
/// time series, so their `record_every` plays no part. Every run asks `interrupt` every few
/// milliseconds whether to stop; once it says so, every run not yet finished stops with
/// `SimError::Interrupted` (those not started at their first step).
pub fn run_batch(
    jobs: &[Job],
    threads: usize,
    interrupt: &dyn Interrupt,
) -> Vec<Result<Summary, SimError>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        // too few jobs to keep every thread busy with groups of four: one by one
        if jobs.len() < LANES * rayon::current_num_threads() {
            jobs.par_iter().map(|j| run_job(j, interrupt)).collect()
        } else {
            jobs.par_chunks(LANES)
                .flat_map_iter(|g| run_group(g, interrupt))
                .collect()
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decision::Family;
    use crate::faults::{Fault, FaultKind};

    /// A short run of paper5 holding a pose (the sim tests' configuration at 1 ms), with a
    /// torque fault of 3 N m on joint 1 at 0.05 s, the momentum residual, the nonlinear
    /// observer and the innovation thresholds on, the bank off.
    fn job() -> Job {
        let fault = Fault {
            kind: FaultKind::ActuatorTorque(3.0),
            joint: 1,
            onset: 0.05,
            end: f64::INFINITY,
        };
        let (model, mut cfg, x0) = crate::sim::tests::config(1e-3, vec![fault]);
        cfg.residuals.bank = None;
        cfg.decision.thresholds[Family::Innovation as usize] = Some(vec![0.01; model.n()]);
        Job {
            model,
            cfg,
            x0,
            z0: vec![0.0; 5],
            t_end: 0.1,
            split: 0.05,
            watch_from: 0.01,
            limits: RunLimits::default(),
        }
    }

    /// max |r| per channel of a recorded series (rows of n) over the samples with t in [a, b).
    fn peak(t: &[f64], r: &[f64], n: usize, a: f64, b: f64) -> Vec<f64> {
        let mut p = vec![0.0f64; n];
        for (k, &tk) in t.iter().enumerate().filter(|(_, &tk)| tk >= a && tk < b) {
            let _ = tk;
            for c in 0..n {
                p[c] = p[c].max(r[k * n + c].abs());
            }
        }
        p
    }

    /// A campaign's summary keeps of a run what its full record shows: the events, and the
    /// peaks of each residual family over [watch_from, split) and [split, t_end), exactly.
    #[test]
    fn the_summary_is_the_reduction_of_the_record_split_at_the_onset() {
        let job = job();
        let summary = run_job(&job, &crate::sim::Never).unwrap();
        let mut sim =
            Simulation::new(job.model.clone(), job.cfg.clone(), &job.x0, &job.z0).unwrap();
        let (rec, _) = sim.run(job.t_end, false, false).unwrap();
        let n = 5;
        let families = [
            (Family::Luenberger, &rec.r_luenberger),
            (Family::Momentum, &rec.r_momentum),
            (Family::Innovation, &rec.r_innovation),
        ];
        for (fam, r) in families {
            let f = fam as usize;
            let before = peak(&rec.t, r, n, job.watch_from, job.split);
            let after = peak(&rec.t, r, n, job.split, f64::INFINITY);
            assert_eq!(summary.peak_before[f], before, "{fam:?} before");
            assert_eq!(summary.peak_after[f], after, "{fam:?} after");
        }
        // the bank is off: no channels; the events are the recorded run's
        assert!(summary.peak_before[Family::Bank as usize].is_empty());
        assert_eq!(summary.detection, sim.decision.detection);
        assert_eq!(summary.isolation, sim.decision.isolation);
        assert_eq!(summary.crossings, sim.decision.crossings.len());
        assert!((summary.t_end - job.t_end).abs() < 1e-9);
        // the split separates two different stretches (the comparison is not of equal sides)
        let m = Family::Momentum as usize;
        assert_ne!(summary.peak_before[m], summary.peak_after[m]);
        assert!(summary.peak_after[m].iter().any(|&p| p > 0.0));
    }
}
