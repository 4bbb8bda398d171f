//! Frame transforms (modified Denavit-Hartenberg, Khalil-Kleinfinger), forward kinematics and
//! the geometric Jacobian of the end effector.

use crate::lanes::Real;
use crate::model::Model;
use nalgebra::{DMatrix, Matrix3, Matrix4, Vector3};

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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MdhRotation<T = f64> {
    pub ct: T,
    pub st: T,
    pub ca: T,
    pub sa: T,
}

impl MdhRotation {
    pub const IDENTITY: MdhRotation = MdhRotation {
        ct: 1.0,
        st: 0.0,
        ca: 1.0,
        sa: 0.0,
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
        Vector3::new(
            x,
            self.ca * y - self.sa * v[2],
            self.sa * y + self.ca * v[2],
        )
    }

    /// Rᵀ v.
    #[inline(always)]
    pub fn tr_mul(&self, v: &Vector3<T>) -> Vector3<T> {
        let (y, z) = (
            self.ca * v[1] + self.sa * v[2],
            -self.sa * v[1] + self.ca * v[2],
        );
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
        let (c, s) = (self.ca, self.sa);
        let (cc, ss, cs) = (c * c, s * s, c * s);
        let yy2 = cc * yy1 - two * cs * yz1 + ss * zz;
        let zz2 = ss * yy1 + two * cs * yz1 + cc * zz;
        let yz2 = cs * (yy1 - zz) + (cc - ss) * yz1;
        let xy2 = c * xy1 - s * xz1;
        let xz2 = s * xy1 + c * xz1;
        Matrix3::new(xx1, xy2, xz2, xy2, yy2, yz2, xz2, yz2, zz2)
    }
}

/// Poses of every joint frame in the base frame (rotations and origins).
pub fn world_frames(model: &Model, q: &[f64]) -> (Vec<Matrix3<f64>>, Vec<Vector3<f64>>) {
    let n = model.n();
    let mut rw = Vec::with_capacity(n);
    let mut pw = Vec::with_capacity(n);
    let mut r0 = Matrix3::identity();
    let mut p0 = Vector3::zeros();
    for (i, j) in model.joints.iter().enumerate() {
        let (r, p) = joint_transform(j.alpha, j.d, j.theta + q[i], j.r);
        p0 += r0 * p;
        r0 *= r;
        rw.push(r0);
        pw.push(p0);
    }
    (rw, pw)
}

/// Homogeneous 4x4 pose from a rotation and an origin.
pub fn homogeneous(r: &Matrix3<f64>, p: &Vector3<f64>) -> Matrix4<f64> {
    let mut t = Matrix4::identity();
    t.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    t.fixed_view_mut::<3, 1>(0, 3).copy_from(p);
    t
}

/// Pose of the end effector (origin of the last frame) in the base frame.
pub fn forward_kinematics(model: &Model, q: &[f64]) -> Matrix4<f64> {
    let (rw, pw) = world_frames(model, q);
    homogeneous(rw.last().unwrap(), pw.last().unwrap())
}

/// Geometric Jacobian of the end effector in the base frame, 6 x n: rows 0..3 the linear
/// velocity of the end-effector point, rows 3..6 the angular velocity.
pub fn jacobian(model: &Model, q: &[f64]) -> DMatrix<f64> {
    let n = model.n();
    let (rw, pw) = world_frames(model, q);
    let pe = pw[n - 1];
    let mut jac = DMatrix::zeros(6, n);
    for i in 0..n {
        let z = rw[i].column(2).into_owned();
        let v = z.cross(&(pe - pw[i]));
        for k in 0..3 {
            jac[(k, i)] = v[k];
            jac[(k + 3, i)] = z[k];
        }
    }
    jac
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::PAPER5_TOML;

    #[test]
    fn paper_operating_point_position() {
        let m = Model::from_toml_str(PAPER5_TOML, "paper5").unwrap();
        let q: Vec<f64> = [60.0f64, -4.0, 45.0, -31.0, 0.0]
            .iter()
            .map(|d| d.to_radians())
            .collect();
        let t = forward_kinematics(&m, &q);
        let p = Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
        assert!((p - Vector3::new(0.298, 0.516, 0.801)).norm() < 2e-3, "{p}");
    }

    #[test]
    fn structured_rotation_matches_the_matrix() {
        let r = MdhRotation {
            ct: 0.3f64.cos(),
            st: 0.3f64.sin(),
            ca: 1.1f64.cos(),
            sa: 1.1f64.sin(),
        };
        let m = r.matrix();
        let (rm, _) = joint_transform(1.1, 0.0, 0.3, 0.0);
        assert!((m - rm).abs().max() < 1e-15);
        let v = Vector3::new(0.3, -1.2, 0.7);
        assert!((r.mul(&v) - m * v).norm() < 1e-15);
        assert!((r.tr_mul(&v) - m.transpose() * v).norm() < 1e-15);
        let s = Matrix3::new(2.0, 0.1, -0.3, 0.1, 1.5, 0.2, -0.3, 0.2, 1.1);
        assert!((r.congruence(&s) - m * s * m.transpose()).abs().max() < 1e-14);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let m = Model::from_toml_str(PAPER5_TOML, "paper5").unwrap();
        let q = [0.3, -0.2, 0.7, 0.1, -0.4];
        let jac = jacobian(&m, &q);
        let h = 1e-7;
        for i in 0..5 {
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let tp = forward_kinematics(&m, &qp);
            let tm = forward_kinematics(&m, &qm);
            for k in 0..3 {
                let fd = (tp[(k, 3)] - tm[(k, 3)]) / (2.0 * h);
                assert!((fd - jac[(k, i)]).abs() < 1e-7);
            }
        }
    }
}
