//! The scalar types the dynamics kernels are written for: `f64`, and `F64x4`, four
//! independent values side by side (one per simulation of a campaign run in lockstep).
//!
//! `F64x4` does every operation lane by lane with the same IEEE operations as `f64`, so a lane
//! computes bit for bit what the scalar kernel computes for the same inputs; compiled for
//! AVX2 (`multiversion!`) the four lanes go through one vector instruction.

use nalgebra::Scalar;
use num_traits::{One, Zero};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// Lanes of a `F64x4`.
pub const LANES: usize = 4;

/// A scalar of the dynamics kernels.
pub trait Real:
    Scalar
    + Copy
    + Zero
    + One
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// One flag per lane.
    type Mask: Copy;
    /// The same value in every lane.
    fn splat(x: f64) -> Self;
    /// Every lane strictly positive (false for a NaN).
    fn all_positive(self) -> bool;
    /// `a` in the lanes where `mask` is set, `b` elsewhere.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// Any lane of `mask` set.
    fn any(mask: Self::Mask) -> bool;
    /// The lanes where |self| > x.
    fn abs_gt(self, x: f64) -> Self::Mask;
    /// In the lanes of `mask`, replace (s, c) by the sine and cosine of `angle`.
    fn sin_cos_where(mask: Self::Mask, angle: Self, s: &mut Self, c: &mut Self);
    /// Lane-wise map of a scalar function of four arguments to a pair.
    fn map4(
        a: Self,
        b: Self,
        c: Self,
        d: Self,
        f: impl Fn(f64, f64, f64, f64) -> (f64, f64),
    ) -> (Self, Self);
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn any(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn abs_gt(self, x: f64) -> bool {
        self.abs() > x
    }
    #[inline(always)]
    fn sin_cos_where(mask: bool, angle: Self, s: &mut Self, c: &mut Self) {
        if mask {
            (*s, *c) = angle.sin_cos();
        }
    }
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn all_positive(self) -> bool {
        self > 0.0
    }
    #[inline(always)]
    fn select(mask: bool, a: Self, b: Self) -> Self {
        if mask {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn map4(
        a: Self,
        b: Self,
        c: Self,
        d: Self,
        f: impl Fn(f64, f64, f64, f64) -> (f64, f64),
    ) -> (Self, Self) {
        f(a, b, c, d)
    }
}

/// Four f64 lanes.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[repr(C, align(32))]
pub struct F64x4(pub [f64; LANES]);

impl F64x4 {
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        F64x4(std::array::from_fn(|i| f(self.0[i], o.0[i])))
    }
}

macro_rules! lane_op {
    ($Trait:ident, $f:ident, $TraitAssign:ident, $fa:ident, $op:tt) => {
        impl $Trait for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: F64x4) -> F64x4 {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl $TraitAssign for F64x4 {
            #[inline(always)]
            fn $fa(&mut self, o: F64x4) {
                *self = self.zip(o, |a, b| a $op b);
            }
        }
    };
}
lane_op!(Add, add, AddAssign, add_assign, +);
lane_op!(Sub, sub, SubAssign, sub_assign, -);
lane_op!(Mul, mul, MulAssign, mul_assign, *);
lane_op!(Div, div, DivAssign, div_assign, /);

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        F64x4(self.0.map(|a| -a))
    }
}

impl Zero for F64x4 {
    #[inline(always)]
    fn zero() -> Self {
        F64x4([0.0; LANES])
    }
    fn is_zero(&self) -> bool {
        self.0.iter().all(|a| *a == 0.0)
    }
}

impl One for F64x4 {
    #[inline(always)]
    fn one() -> Self {
        F64x4([1.0; LANES])
    }
}

impl Real for F64x4 {
    type Mask = [bool; LANES];
    #[inline(always)]
    fn any(mask: [bool; LANES]) -> bool {
        mask.iter().any(|&m| m)
    }
    #[inline(always)]
    fn abs_gt(self, x: f64) -> [bool; LANES] {
        self.0.map(|a| a.abs() > x)
    }
    #[inline(always)]
    fn sin_cos_where(mask: [bool; LANES], angle: Self, s: &mut Self, c: &mut Self) {
        for l in 0..LANES {
            if mask[l] {
                (s.0[l], c.0[l]) = angle.0[l].sin_cos();
            }
        }
    }
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F64x4([x; LANES])
    }
    #[inline(always)]
    fn all_positive(self) -> bool {
        self.0.iter().all(|a| *a > 0.0)
    }
    #[inline(always)]
    fn select(mask: [bool; LANES], a: Self, b: Self) -> Self {
        F64x4(std::array::from_fn(
            |i| if mask[i] { a.0[i] } else { b.0[i] },
        ))
    }
    #[inline(always)]
    fn map4(
        a: Self,
        b: Self,
        c: Self,
        d: Self,
        f: impl Fn(f64, f64, f64, f64) -> (f64, f64),
    ) -> (Self, Self) {
        let (mut x, mut y) = ([0.0; LANES], [0.0; LANES]);
        for i in 0..LANES {
            (x[i], y[i]) = f(a.0[i], b.0[i], c.0[i], d.0[i]);
        }
        (F64x4(x), F64x4(y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_compute_what_scalars_compute() {
        let a = F64x4([1.5, -2.0, 3.25, 1e-300]);
        let b = F64x4([0.1, 7.0, -0.3, 1e300]);
        let r = (a * b + a) / b - -a;
        for i in 0..LANES {
            let (x, y) = (a.0[i], b.0[i]);
            assert_eq!(r.0[i], (x * y + x) / y - -x);
        }
        assert!(F64x4::splat(1.0).all_positive());
        assert!(!F64x4([1.0, 1.0, f64::NAN, 1.0]).all_positive());
        let s = F64x4::select([true, false, true, false], a, b);
        assert_eq!(s.0, [1.5, 7.0, 3.25, 1e300]);
    }
}
