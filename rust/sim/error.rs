//! The errors of a closed-loop simulation.

use crate::dynamics::SingularMassMatrix;

/// Why a simulation could not be built or could not go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A configuration or initial state that does not fit the model (the message names it).
    #[error("{0}")]
    Config(String),
    /// A run refused before it started: too many steps, or a record too large for
    /// `RunLimits` (the message says how much it would need and how to reduce it).
    #[error("{0}")]
    Limit(String),
    /// A part of the loop (the plant, an observer, a residual) became non-finite during a
    /// run: the message names the part, the time and the likely cause (`Simulation::diverged`).
    #[error("{0}")]
    Diverged(String),
    /// The run was asked to stop (`Interrupt`) at t (s), between two steps: the simulation's
    /// state is that of a whole step.
    #[error("interrupted at t = {0:.6} s")]
    Interrupted(f64),
    /// The mass matrix stopped being positive definite at t (s).
    #[error("the mass matrix is not positive definite at t = {0:.6} s")]
    Singular(f64),
    /// The state became NaN or infinite at t (s).
    #[error(
        "the state became non-finite at t = {0:.6} s (step size too large or gains unstable?)"
    )]
    NonFinite(f64),
}

impl From<SingularMassMatrix> for SimError {
    fn from(_: SingularMassMatrix) -> Self {
        SimError::Singular(f64::NAN)
    }
}
