//! The per-step kernels with the joint count as a compile-time constant, and their dispatch.
//!
//! `with_n!` turns the model's n (1..=7) into a `const N`, so a kernel written for `N` joints
//! unrolls its loops and drops its bounds checks; `multiversion!` wraps a kernel so that, on
//! x86-64 CPUs with FMA and AVX2 (checked at run time: one build runs everywhere), a copy
//! compiled for those instructions runs instead. It performs the same IEEE operations (Rust
//! does not fuse a multiply and an add on its own), so its results are the same bit for bit.

use nalgebra::{SMatrix, SVector};

/// Maximum number of joints of a serial chain handled by the core.
pub const MAX_JOINTS: usize = 7;

/// Fixed-capacity square matrix and vector of the hot path (unused rows padded).
pub type MatN<T = f64> = SMatrix<T, MAX_JOINTS, MAX_JOINTS>;
pub type VecN<T = f64> = SVector<T, MAX_JOINTS>;

/// Run `$body` with `$N` a `const usize` equal to `$n` (1..=MAX_JOINTS, validated by `Model`).
macro_rules! with_n {
    ($n:expr, $N:ident => $body:expr) => {
        match $n {
            1 => {
                const $N: usize = 1;
                $body
            }
            2 => {
                const $N: usize = 2;
                $body
            }
            3 => {
                const $N: usize = 3;
                $body
            }
            4 => {
                const $N: usize = 4;
                $body
            }
            5 => {
                const $N: usize = 5;
                $body
            }
            6 => {
                const $N: usize = 6;
                $body
            }
            7 => {
                const $N: usize = 7;
                $body
            }
            n => unreachable!(
                "a model has 1 to {} joints, not {n}",
                $crate::kernel::MAX_JOINTS
            ),
        }
    };
}

/// `fn $name<const N>(args) -> ret` and the kernel `fn $kernel<const N>(args) -> ret { body }`
/// it calls, through a copy compiled with FMA and AVX2 when the CPU has them (the kernel and
/// everything it inlines is recompiled). The kernel itself stays callable: it is the plain copy.
macro_rules! multiversion {
    ($(#[$m:meta])* $vis:vis fn $name:ident<const $N:ident>($($p:ident: $t:ty),* $(,)?) -> $ret:ty => $kernel:ident $body:block) => {
        #[inline(always)]
        #[allow(clippy::too_many_arguments, clippy::type_complexity, clippy::unused_unit)]
        pub(crate) fn $kernel<const $N: usize>($($p: $t),*) -> $ret $body

        $(#[$m])*
        #[inline(always)]
        #[allow(clippy::too_many_arguments, clippy::type_complexity, clippy::unused_unit)]
        $vis fn $name<const $N: usize>($($p: $t),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,fma")]
                #[allow(clippy::too_many_arguments, clippy::type_complexity, clippy::unused_unit)]
                unsafe fn fast<const $N: usize>($($p: $t),*) -> $ret {
                    $kernel::<$N>($($p),*)
                }
                if std::is_x86_feature_detected!("fma") && std::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports the features `fast` is compiled for.
                    return unsafe { fast::<$N>($($p),*) };
                }
            }
            $kernel::<$N>($($p),*)
        }
    };
}

/// The first `N` entries of `v` as a fixed-size array (one length check).
#[inline(always)]
pub fn head<T, const N: usize>(v: &[T]) -> &[T; N] {
    v[..N].try_into().expect("length checked by the slice")
}

#[inline(always)]
pub fn head_mut<T, const N: usize>(v: &mut [T]) -> &mut [T; N] {
    (&mut v[..N])
        .try_into()
        .expect("length checked by the slice")
}
