//! faultarm core: dynamics of serial arms with DC motors, RK4 plant integration, closed-loop
//! simulation with fault injection, residual generation and decision logic.
//!
//! The numeric core knows nothing of Python; the PyO3 bindings live in `python/` behind the
//! `python` feature.
//!
//! Modules in layers, each using only the ones above it (checked by `.ci/check_rust_layers.py`):
//!
//! | layer | modules |
//! |---|---|
//! | 0 vocabulary | `lanes` (the scalar of four lanes), `kernel` (compile-time joint counts, FMA copies), `mdh` (the one-joint convention) |
//! | 1 generated | `customized` (straight-line kernels on plain arrays) |
//! | 2 the arm | `model` (spec, validation, constants computed at load) |
//! | 3 | `kinematics` |
//! | 4 | `dynamics` (`rnea`, `crba`, `forward`, `momentum_terms`, `ldlt`, `derivatives`; `Data`) |
//! | 5 | `integrate`, `plant` |
//! | 6 | `observer`, `momentum`, `faults`, `decision` |
//! | 7 | `sim` (config, step, record) |
//! | 8 | `batch` (`lockstep`, `campaign`), `codegen` (the customized model's generator) |
//! | 9 | `python` (the bindings) |
//!
//! `customized` sits below `model` rather than beside `dynamics`: the model computes the
//! customized kernels' parameter expressions once, at load, and the kernels need nothing but
//! arrays, so the arrow points down from both `model` and `dynamics`.

// Loops over joints index several arrays of the same joint at once (the kernels' state, the
// model's constants, the outputs), written for the compile-time joint count.
#![allow(clippy::needless_range_loop)]

#[macro_use]
mod kernel;

pub mod batch;
#[cfg(any(test, feature = "codegen"))]
pub mod codegen;
mod customized;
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

pub use batch::{run_batch, Job, Summary};
pub use decision::{Decision, DecisionConfig, Detection, Family, FaultClass, Isolation};
pub use dynamics::{
    coriolis_matrix, coriolis_transpose_qd, crba, energy, forward_dynamics, gravity_jacobian,
    mass_matrix_derivatives, momentum_terms, rnea, Data, SingularMassMatrix,
};
pub use faults::{Fault, FaultKind, FAULT_MODELS};
pub use kinematics::{forward_kinematics, jacobian};
pub use model::{Model, ModelError, RobotSpec, MAX_JOINTS};
pub use momentum::MomentumResidual;
pub use observer::{LinearObserver, NonlinearObserver};
pub use plant::Plant;
pub use sim::{Peaks, Record, SimConfig, SimError, Simulation, StopReason};
