//! Many closed-loop runs: campaigns in parallel (`campaign`, rayon), and four runs advanced in
//! lockstep with their dynamics in the lanes of `F64x4` (`lockstep`).

pub mod campaign;
pub mod lockstep;

pub use campaign::{run_batch, run_job, Job, Summary};
