//! The errors of a closed-loop simulation.

use crate::dynamics::SingularMassMatrix;

/// Why a simulation could not be built or could not go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A configuration or initial state that does not fit the model (the message names it).
    #[error("{0}")]
    Config(String),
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
