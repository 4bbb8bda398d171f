//! Many closed-loop runs in parallel (rayon), each reduced to a summary: the events and the
//! peak of every residual channel before and after a reference time (the fault onset).

use super::lockstep::{compatible, run_lanes};
use crate::decision::{Detection, Isolation, FAMILIES};
use crate::lanes::LANES;
use crate::model::Model;
use crate::sim::{Peaks, SimConfig, SimError, Simulation};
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
}

/// A job's simulation, keeping peaks instead of time series.
fn start(job: &Job) -> Result<Simulation, SimError> {
    let mut sim = Simulation::new(job.model.clone(), job.cfg.clone(), &job.x0, &job.z0)?;
    sim.peaks = Some(Peaks::new(job.watch_from, job.split));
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
    }
}

/// Run one job to its end (the decision keeps recording after a detection).
pub fn run_job(job: &Job) -> Result<Summary, SimError> {
    let mut sim = start(job)?;
    sim.run(job.t_end, false, false)?;
    Ok(summary(sim, false))
}

/// Run four jobs in lockstep (`lockstep::run_lanes`), or one by one when they cannot be:
/// the summaries are the same either way.
fn run_group(jobs: &[Job]) -> Vec<Result<Summary, SimError>> {
    let same_end = jobs
        .iter()
        .all(|j| j.t_end.to_bits() == jobs[0].t_end.to_bits());
    let sims: Vec<Simulation> = match (jobs.len() == LANES && same_end)
        .then(|| jobs.iter().map(start).collect::<Result<Vec<_>, _>>())
    {
        Some(Ok(sims)) => sims,
        _ => return jobs.iter().map(run_job).collect(),
    };
    let Ok(mut sims) = <[Simulation; LANES]>::try_from(sims) else {
        unreachable!("a group of LANES jobs")
    };
    let (results, lockstep) = {
        let [a, b, c, d] = &mut sims;
        let lockstep = compatible(&[&mut *a, &mut *b, &mut *c, &mut *d], jobs[0].t_end);
        (run_lanes([a, b, c, d], jobs[0].t_end), lockstep)
    };
    sims.into_iter()
        .zip(results)
        .map(|(sim, r)| r.map(|_| summary(sim, lockstep)))
        .collect()
}

/// Run every job, in parallel on `threads` worker threads (0: rayon's default), four at a
/// time in lockstep when there are at least four per thread. Jobs keep residual peaks, not
/// time series, so their `record_every` plays no part.
pub fn run_batch(jobs: &[Job], threads: usize) -> Vec<Result<Summary, SimError>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        // too few jobs to keep every thread busy with groups of four: one by one
        if jobs.len() < LANES * rayon::current_num_threads() {
            jobs.par_iter().map(run_job).collect()
        } else {
            jobs.par_chunks(LANES).flat_map_iter(run_group).collect()
        }
    })
}
