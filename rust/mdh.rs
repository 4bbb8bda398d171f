//! The modified Denavit-Hartenberg convention (Khalil-Kleinfinger) for one joint: its
//! transform, its rotation kept as sines and cosines (`MdhRotation`), and the twists whose
//! products are written out (`Twist`).
//!
//! The convention alone, without a robot: the model, the kinematics, the dynamics and the
//! customized model all build on it, so it sits at the bottom of the crate with `lanes`.

use crate::lanes::Real;
use nalgebra::{Matrix3, Vector3};

/// Rotation and translation of frame i in frame i-1:
/// `Rot_x(alpha) Trans_x(d) Rot_z(theta + q) Trans_z(r)`.
#[inline]
pub fn joint_transform(alpha: f64, d: f64, theta: f64, r: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let (sa, ca) = alpha.sin_cos();
    transform_sc(sa, ca, d, theta, r)
}

/// `joint_transform` with sin α and cos α given (they are constants of the model).
#[inline]
pub fn transform_sc(sa: f64, ca: f64, d: f64, theta: f64, r: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let (st, ct) = theta.sin_cos();
    let rot = Matrix3::new(ct, -st, 0.0, ca * st, ca * ct, -sa, sa * st, sa * ct, ca);
    let pos = Vector3::new(d, -r * sa, r * ca);
    (rot, pos)
}

/// The rotation of frame i in frame i-1, R = Rot_x(α) Rot_z(θ + q), kept as its sines and
/// cosines: applying it, its transpose, or the congruence R I Rᵀ costs about half as much as
/// with a full 3x3 matrix (the hot path of the dynamics).
///
/// When the twist α is a multiple of 90° (`Twist`), the products with Rot_x(α) are
/// permutations and sign changes, written out: for paper5 (α = 0°, 90°, 0°, 0°, 90°) this
/// halves the work of the rotations. They give the same numbers as the general products with
/// the exact cosine and sine (which the model stores for such angles), up to the sign of a zero
/// (for finite inputs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MdhRotation<T = f64> {
    pub ct: T,
    pub st: T,
    pub ca: T,
    pub sa: T,
    pub twist: Twist,
}

/// A twist α whose cosine and sine are exactly 0 or ±1, or any other (`General`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Twist {
    /// α = 0: Rot_x is the identity.
    Zero,
    /// α = 90°: (x, y, z) ↦ (x, −z, y).
    Quarter,
    /// α = −90°: (x, y, z) ↦ (x, z, −y).
    MinusQuarter,
    /// α = 180°: (x, y, z) ↦ (x, −y, −z).
    Half,
    General,
}

impl Twist {
    /// The twist whose cosine and sine are `ca` and `sa` exactly.
    pub fn of(ca: f64, sa: f64) -> Twist {
        if ca == 1.0 && sa == 0.0 {
            Twist::Zero
        } else if ca == 0.0 && sa == 1.0 {
            Twist::Quarter
        } else if ca == 0.0 && sa == -1.0 {
            Twist::MinusQuarter
        } else if ca == -1.0 && sa == 0.0 {
            Twist::Half
        } else {
            Twist::General
        }
    }
}

/// sin and cos of an angle given in degrees, exact (0 or ±1) at the multiples of 90°, where
/// `to_radians().sin_cos()` leaves a round-off such as cos 90° = 6.1e-17.
pub fn sin_cos_deg(deg: f64) -> (f64, f64) {
    if deg.is_finite() && deg % 90.0 == 0.0 {
        match (deg / 90.0).rem_euclid(4.0) as u8 {
            0 => (0.0, 1.0),
            1 => (1.0, 0.0),
            2 => (0.0, -1.0),
            _ => (-1.0, 0.0),
        }
    } else {
        deg.to_radians().sin_cos()
    }
}

impl MdhRotation {
    pub const IDENTITY: MdhRotation = MdhRotation {
        ct: 1.0,
        st: 0.0,
        ca: 1.0,
        sa: 0.0,
        twist: Twist::Zero,
    };

    pub fn matrix(&self) -> Matrix3<f64> {
        let (ct, st, ca, sa) = (self.ct, self.st, self.ca, self.sa);
        Matrix3::new(ct, -st, 0.0, ca * st, ca * ct, -sa, sa * st, sa * ct, ca)
    }
}

impl<T: Real> MdhRotation<T> {
    /// R v.
    #[inline(always)]
    pub fn mul(&self, v: &Vector3<T>) -> Vector3<T> {
        let (x, y) = (
            self.ct * v[0] - self.st * v[1],
            self.st * v[0] + self.ct * v[1],
        );
        let (y, z) = match self.twist {
            Twist::Zero => (y, v[2]),
            Twist::Quarter => (-v[2], y),
            Twist::MinusQuarter => (v[2], -y),
            Twist::Half => (-y, -v[2]),
            Twist::General => (self.ca * y - self.sa * v[2], self.sa * y + self.ca * v[2]),
        };
        Vector3::new(x, y, z)
    }

    /// Rᵀ v.
    #[inline(always)]
    pub fn tr_mul(&self, v: &Vector3<T>) -> Vector3<T> {
        let (y, z) = match self.twist {
            Twist::Zero => (v[1], v[2]),
            Twist::Quarter => (v[2], -v[1]),
            Twist::MinusQuarter => (-v[2], v[1]),
            Twist::Half => (-v[1], -v[2]),
            Twist::General => (
                self.ca * v[1] + self.sa * v[2],
                -self.sa * v[1] + self.ca * v[2],
            ),
        };
        Vector3::new(
            self.ct * v[0] + self.st * y,
            -self.st * v[0] + self.ct * y,
            z,
        )
    }

    /// R m Rᵀ for a symmetric m (the result is symmetric).
    #[inline(always)]
    pub fn congruence(&self, m: &Matrix3<T>) -> Matrix3<T> {
        let two = T::splat(2.0);
        let (c, s) = (self.ct, self.st);
        let (xx, xy, xz, yy, yz, zz) = (
            m[(0, 0)],
            m[(0, 1)],
            m[(0, 2)],
            m[(1, 1)],
            m[(1, 2)],
            m[(2, 2)],
        );
        // about z
        let (cc, ss, cs) = (c * c, s * s, c * s);
        let xx1 = cc * xx - two * cs * xy + ss * yy;
        let yy1 = ss * xx + two * cs * xy + cc * yy;
        let xy1 = cs * (xx - yy) + (cc - ss) * xy;
        let xz1 = c * xz - s * yz;
        let yz1 = s * xz + c * yz;
        // about x
        let (xy2, xz2, yy2, yz2, zz2) = match self.twist {
            Twist::Zero => (xy1, xz1, yy1, yz1, zz),
            Twist::Quarter => (-xz1, xy1, zz, -yz1, yy1),
            Twist::MinusQuarter => (xz1, -xy1, zz, -yz1, yy1),
            Twist::Half => (-xy1, -xz1, yy1, yz1, zz),
            Twist::General => {
                let (c, s) = (self.ca, self.sa);
                let (cc, ss, cs) = (c * c, s * s, c * s);
                (
                    c * xy1 - s * xz1,
                    s * xy1 + c * xz1,
                    cc * yy1 - two * cs * yz1 + ss * zz,
                    cs * (yy1 - zz) + (cc - ss) * yz1,
                    ss * yy1 + two * cs * yz1 + cc * zz,
                )
            }
        };
        Matrix3::new(xx1, xy2, xz2, xy2, yy2, yz2, xz2, yz2, zz2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_rotation_matches_the_matrix() {
        // a general twist, and each special one: the written-out products against the
        // matrix, and (for the special ones) bit for bit against the general products with
        // the same exact cosine and sine
        for alpha_deg in [63.0f64, 0.0, 90.0, -90.0, 180.0, 450.0, -270.0] {
            let (sa, ca) = sin_cos_deg(alpha_deg);
            let twist = Twist::of(ca, sa);
            assert_eq!(twist == Twist::General, alpha_deg == 63.0, "{alpha_deg}");
            let r = MdhRotation {
                ct: 0.3f64.cos(),
                st: 0.3f64.sin(),
                ca,
                sa,
                twist,
            };
            let m = r.matrix();
            let (rm, _) = joint_transform(alpha_deg.to_radians(), 0.0, 0.3, 0.0);
            assert!((m - rm).abs().max() < 1e-15);
            let v = Vector3::new(0.3, -1.2, 0.7);
            assert!((r.mul(&v) - m * v).norm() < 1e-15);
            assert!((r.tr_mul(&v) - m.transpose() * v).norm() < 1e-15);
            let s = Matrix3::new(2.0, 0.1, -0.3, 0.1, 1.5, 0.2, -0.3, 0.2, 1.1);
            assert!((r.congruence(&s) - m * s * m.transpose()).abs().max() < 1e-14);
            let g = MdhRotation {
                twist: Twist::General,
                ..r
            };
            assert_eq!(r.mul(&v), g.mul(&v), "{alpha_deg}");
            assert_eq!(r.tr_mul(&v), g.tr_mul(&v), "{alpha_deg}");
            assert_eq!(r.congruence(&s), g.congruence(&s), "{alpha_deg}");
        }
        assert_eq!(sin_cos_deg(90.0), (1.0, 0.0));
        assert_eq!(sin_cos_deg(-180.0), (0.0, -1.0));
        assert_eq!(sin_cos_deg(30.0), 30f64.to_radians().sin_cos());
    }
}
