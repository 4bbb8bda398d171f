//! faultarm core: dynamics of serial arms with DC motors, RK4 plant integration, closed-loop
//! simulation with fault injection, residual generation and decision logic.
//!
//! The numeric core knows nothing of Python; the PyO3 bindings live in `python.rs` behind the
//! `python` feature.

#[macro_use]
pub mod kernel;

pub mod batch;
#[cfg(any(test, feature = "codegen"))]
pub mod codegen;
pub mod customized;
pub mod decision;
pub mod dynamics;
pub mod faults;
pub mod integrate;
pub mod kinematics;
pub mod lanes;
pub mod mdh;
pub mod model;
pub mod momentum;
pub mod observer;
pub mod plant;
pub mod sim;

#[cfg(feature = "python")]
mod python;

pub use dynamics::Data;
pub use model::Model;
