//! The customized symbolic model (Khalil and Kleinfinger's "customized" Newton-Euler): the
//! forward dynamics' bias torques and mass matrix written out for one structure of robot,
//! without the operations on its zero parameters.
//!
//! The general kernels (`rnea_at_rotations`, `crba_at_rotations`, `momentum_terms_at_rotations`)
//! multiply by every entry of every link's centre of mass, inertia and joint origin. In a robot
//! file most of them are exact zeros (`paper5`: 93 of the 148 constants the kernels read), and
//! so are the products they enter. The generator (`crate::codegen`) runs the general kernels
//! once on symbols, keeps the operations that do not involve a zero, sets apart those that
//! involve parameters only (computed once per model, `hoist`), and writes the rest out as
//! straight-line Rust (`paper5.rs`, checked in and checked current by a test). For `paper5` the
//! bias torques and mass matrix take 474 operations per call, and the momentum terms 262.
//!
//! The customized model reads the parameters' values at run time: any model with the
//! structure (joint count, twists, and zeros where the generator saw them) runs it, whatever
//! its masses, lengths and inertias. It performs the general kernels' remaining operations in
//! their order, so its results are theirs bit for bit (up to the sign of a zero); a test
//! checks it on random states and models. Other robots run the general kernels. So do states
//! that are not finite, or whose velocities are beyond `VELOCITY_MAX`: dropping 0 · x is exact
//! only for a finite x, and there a NaN must spread as it does in the general kernels.
//!
//! This module is arithmetic on plain arrays (sines and cosines, velocities, the flat parameter
//! list of `layout`) and knows neither the model nor the dynamics: the model computes its
//! parameter expressions at load (`KernelModel::customized_parameters`), and the dynamics
//! chooses between it and the general kernels (`dynamics::customized`). So it sits below both.

#[rustfmt::skip]
mod paper5;

use crate::mdh::Twist;

pub use paper5::{bias_and_mass, momentum_terms, N};

/// Parameter expressions the customized model reads.
pub const K: usize = paper5::K;

/// The flat parameter list the customized model reads (`KernelModel::parameters`): joint i's
/// constants at `PER_JOINT * i + offset`, matrices row by row, then the gravity vector.
pub mod layout {
    /// Frame origin in the parent frame (3).
    pub const ORIGIN: usize = 0;
    pub const MASS: usize = 3;
    /// Centre of mass (3).
    pub const COM: usize = 4;
    /// Inertia about the centre of mass (3 x 3, row by row).
    pub const INERTIA: usize = 7;
    /// First moment of mass (3).
    pub const FIRST_MOMENT: usize = 16;
    /// Inertia about the frame origin (3 x 3, row by row).
    pub const INERTIA_ORIGIN: usize = 19;
    pub const ARMATURE: usize = 28;
    pub const SIN_ALPHA: usize = 29;
    pub const COS_ALPHA: usize = 30;
    pub const PER_JOINT: usize = 31;

    /// Where the gravity vector starts for `n` joints.
    pub const fn gravity(n: usize) -> usize {
        PER_JOINT * n
    }

    /// Length of the list for `n` joints.
    pub const fn len(n: usize) -> usize {
        gravity(n) + 3
    }
}

/// The parameter expressions of the customized model for a robot of joint twists `twists` and
/// constants `parameters` (in `layout`'s order), if it has the customized structure.
pub fn hoisted(twists: &[Twist], parameters: &[f64]) -> Option<[f64; K]> {
    paper5::matches(twists, parameters).then(|| paper5::hoist(parameters))
}
