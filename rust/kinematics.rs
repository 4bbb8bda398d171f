//! Frame transforms (modified Denavit-Hartenberg, Khalil-Kleinfinger), forward kinematics and
//! the geometric Jacobian of the end effector.
//!
//! The single-joint transforms are the convention's (`crate::mdh`); this module chains them
//! along a model.

use crate::mdh::transform_sc;
use crate::model::Model;
use nalgebra::{DMatrix, Matrix3, Matrix4, Vector3};

/// Poses of every joint frame in the base frame (rotations and origins).
pub fn world_frames(model: &Model, q: &[f64]) -> (Vec<Matrix3<f64>>, Vec<Vector3<f64>>) {
    let n = model.n();
    let mut rw = Vec::with_capacity(n);
    let mut pw = Vec::with_capacity(n);
    let mut r0 = Matrix3::identity();
    let mut p0 = Vector3::zeros();
    for (i, j) in model.joints.iter().enumerate() {
        let (r, p) = transform_sc(j.sin_alpha, j.cos_alpha, j.d, j.theta + q[i], j.r);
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
