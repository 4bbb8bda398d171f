//! Rigid-body dynamics of a serial chain of revolute joints with geared DC motors.
//!
//! Textbook algorithms, in the frames of the modified Denavit-Hartenberg convention:
//! * `rnea`: recursive Newton-Euler inverse dynamics, H(q) q̈ + C(q, q̇) q̇ + g(q);
//! * `crba`: composite-rigid-body mass matrix H(q);
//! * `coriolis_matrix`: C(q, q̇) in Christoffel form (Ḣ − 2C skew-symmetric);
//! * `coriolis_transpose_qd`: Cᵀ(q, q̇) q̇ = ∂T/∂q, the term of the generalized-momentum residual;
//! * `gravity_jacobian`: ∂g/∂q (the Hessian of the potential energy), for linearization;
//! * `forward_dynamics`: the paper's eq. 2, motors included:
//!   (Ia N² + H) q̈ = N Kc K v − (N² Fv + C) q̇ − g.
//!
//! `Data` is the preallocated workspace (the Data of a Model/Data split): the per-step
//! functions do not allocate.
//!
//! The per-step kernels (`rnea`, `crba`, `forward_dynamics`, `momentum_terms`) are generic over
//! the number of joints `N`, dispatched once per call on the model's n (`with_n!`): with n a
//! compile-time constant the loops unroll and the bounds checks go. They read the model's
//! constants from `KernelModel` (computed once when the model loads) and use that the joint
//! axis is z in its own frame: products with z are written out instead of multiplied
//! through. On x86-64 CPUs with FMA and AVX2 (checked at run time, so one build runs
//! everywhere) they run a copy compiled for those instructions; it performs the same IEEE
//! operations, so the results are the same bit for bit.
//!
//! For a model with the structure of the reference robot (joint count, twists, and its zero
//! parameters), the forward dynamics' bias torques and mass matrix, and the momentum terms, run
//! the customized model instead (`customized`): these kernels generated without the operations
//! on zero parameters, with the same results bit for bit.
//!
//! The forward dynamics is also generic over the scalar (`lanes::Real`): with `F64x4` it
//! computes four independent states at once, lane for lane what the scalar kernel computes
//! (campaigns run their simulations four in lockstep).

use crate::customized;
use crate::kernel::{head, head_mut};
use crate::kinematics::{world_frames, MdhRotation, Twist};
use crate::lanes::{sin_cos, F64x4, Real, LANES};
use crate::model::{Model, MAX_JOINTS};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, SMatrix, SVector, Vector3, Vector6};

/// Fixed-capacity square matrix and vector of the hot path (unused rows padded).
pub type MatN<T = f64> = SMatrix<T, MAX_JOINTS, MAX_JOINTS>;
pub type VecN<T = f64> = SVector<T, MAX_JOINTS>;

/// The constants of one joint the kernels read, as scalars of type `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelJoint<T> {
    pub theta: T,
    pub sin_alpha: T,
    pub cos_alpha: T,
    /// The twist α when it is a multiple of 90° (the same in every lane).
    pub twist: Twist,
    /// Origin of this frame in its parent, (d, −r sin α, r cos α) (m).
    pub origin: Vector3<T>,
    pub mass: T,
    /// Centre of mass (m) and inertia about it (kg m²), in the joint's frame.
    pub com: Vector3<T>,
    pub inertia: Matrix3<T>,
    /// First moment of mass m c (kg m).
    pub first_moment: Vector3<T>,
    /// Inertia about the frame origin, I − m [c]×[c]× (kg m²).
    pub inertia_origin: Matrix3<T>,
    /// Ia N² (kg m²) and Fv N² (N m s/rad), joint side.
    pub armature: T,
    pub damping: T,
}

/// The model's constants for the kernels: built once from a `Model` (`f64`), or lane by lane
/// from several models (`F64x4`).
#[derive(Clone, Debug, PartialEq)]
pub struct KernelModel<T> {
    pub joints: Vec<KernelJoint<T>>,
    pub gravity: Vector3<T>,
    /// The parameter expressions of the customized model, when the model has its structure
    /// (see `customized`): the forward dynamics then runs it instead of the general kernels.
    /// Derived from the other fields by `from_model` and `from_lanes`.
    pub(crate) customized: Option<[T; customized::K]>,
}

impl KernelModel<f64> {
    pub fn from_model(model: &Model) -> Self {
        let joints = model
            .joints
            .iter()
            .map(|j| {
                let cx = j.com.cross_matrix();
                KernelJoint {
                    theta: j.theta,
                    sin_alpha: j.sin_alpha,
                    cos_alpha: j.cos_alpha,
                    twist: Twist::of(j.cos_alpha, j.sin_alpha),
                    origin: Vector3::new(j.d, -j.r * j.sin_alpha, j.r * j.cos_alpha),
                    mass: j.mass,
                    com: j.com,
                    inertia: j.inertia,
                    first_moment: j.mass * j.com,
                    inertia_origin: j.inertia - j.mass * cx * cx,
                    armature: j.armature(),
                    damping: j.damping(),
                }
            })
            .collect();
        let mut km = KernelModel {
            joints,
            gravity: model.gravity,
            customized: None,
        };
        km.customized = customized::hoisted(&km);
        km
    }
}

impl<T: Real> KernelModel<T> {
    pub fn n(&self) -> usize {
        self.joints.len()
    }

    /// Lane by lane from scalar models of equal n: lane l holds `models[l]`.
    pub fn from_lanes<const L: usize>(
        models: [&KernelModel<f64>; L],
        lane: impl Fn([f64; L]) -> T,
    ) -> Self {
        let n = models[0].n();
        assert!(
            models.iter().all(|m| m.n() == n),
            "lanes of different joint counts"
        );
        let v3 = |f: &dyn Fn(&KernelModel<f64>) -> Vector3<f64>| {
            Vector3::from_fn(|r, _| lane(models.map(|m| f(m)[r])))
        };
        let joints = (0..n)
            .map(|i| {
                let s = |f: fn(&KernelJoint<f64>) -> f64| lane(models.map(|m| f(&m.joints[i])));
                let v = |f: fn(&KernelJoint<f64>) -> Vector3<f64>| {
                    Vector3::from_fn(|r, _| lane(models.map(|m| f(&m.joints[i])[r])))
                };
                let mat = |f: fn(&KernelJoint<f64>) -> Matrix3<f64>| {
                    Matrix3::from_fn(|r, c| lane(models.map(|m| f(&m.joints[i])[(r, c)])))
                };
                KernelJoint {
                    theta: s(|j| j.theta),
                    sin_alpha: s(|j| j.sin_alpha),
                    cos_alpha: s(|j| j.cos_alpha),
                    // the written-out products only where every lane has that twist
                    twist: if models
                        .iter()
                        .all(|m| m.joints[i].twist == models[0].joints[i].twist)
                    {
                        models[0].joints[i].twist
                    } else {
                        Twist::General
                    },
                    origin: v(|j| j.origin),
                    mass: s(|j| j.mass),
                    com: v(|j| j.com),
                    inertia: mat(|j| j.inertia),
                    first_moment: v(|j| j.first_moment),
                    inertia_origin: mat(|j| j.inertia_origin),
                    armature: s(|j| j.armature),
                    damping: s(|j| j.damping),
                }
            })
            .collect();
        // lane by lane what each lane's model computes once (the same IEEE operations)
        let customized = models.iter().all(|m| m.customized.is_some()).then(|| {
            std::array::from_fn(|k| lane(models.map(|m| m.customized.expect("checked")[k])))
        });
        KernelModel {
            joints,
            gravity: v3(&|m| m.gravity),
            customized,
        }
    }

    #[inline(always)]
    pub(crate) fn joints<const N: usize>(&self) -> &[KernelJoint<T>; N] {
        self.joints
            .as_slice()
            .try_into()
            .expect("N is the model's n")
    }
}

/// m v, written out (inlined into the kernels, in nalgebra's order of operations).
#[inline(always)]
fn mat_vec<T: Real>(m: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::from_fn(|r, _| m[(r, 0)] * v[0] + m[(r, 1)] * v[1] + m[(r, 2)] * v[2])
}

/// z × v for the joint axis z = (0, 0, 1).
#[inline(always)]
fn z_cross<T: Real>(v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(-v[1], v[0], T::zero())
}

/// Scratch space for the dynamics of one model (`T = F64x4`: of four states at once).
#[derive(Clone, Debug)]
pub struct Data<T: Real = f64> {
    n: usize,
    rot: [MdhRotation<T>; MAX_JOINTS],
    omega: [Vector3<T>; MAX_JOINTS],
    domega: [Vector3<T>; MAX_JOINTS],
    acc: [Vector3<T>; MAX_JOINTS],
    force: [Vector3<T>; MAX_JOINTS],
    moment: [Vector3<T>; MAX_JOINTS],
    // composite inertias: mass, first moment, rotational inertia about the frame origin
    cmass: [T; MAX_JOINTS],
    cfirst: [Vector3<T>; MAX_JOINTS],
    cinertia: [Matrix3<T>; MAX_JOINTS],
    /// Mass matrix of the last `crba` call, in the top-left n x n block (the motorised,
    /// constrained and factorized one after `forward_dynamics`).
    pub h: MatN<T>,
    /// Joint torques of the last `rnea` call (first n entries).
    pub tau: VecN<T>,
    rhs: VecN<T>,
}

impl Data<f64> {
    pub fn new(model: &Model) -> Self {
        Data::with_joints(model.n())
    }

    /// H(q) of the last `crba` call as an n x n matrix.
    pub fn mass_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n, self.n, |i, j| self.h[(i, j)])
    }

    /// τ of the last `rnea` call as an n-vector.
    pub fn torque(&self) -> DVector<f64> {
        DVector::from_fn(self.n, |i, _| self.tau[i])
    }

    fn check(&self, model: &Model) {
        assert_eq!(self.n, model.n(), "Data built for another model");
    }
}

impl<T: Real> Data<T> {
    /// The workspace for `n` joints.
    pub fn with_joints(n: usize) -> Self {
        let rot = MdhRotation {
            ct: T::one(),
            st: T::zero(),
            ca: T::one(),
            sa: T::zero(),
            twist: Twist::Zero,
        };
        Data {
            n,
            rot: [rot; MAX_JOINTS],
            omega: [Vector3::zeros(); MAX_JOINTS],
            domega: [Vector3::zeros(); MAX_JOINTS],
            acc: [Vector3::zeros(); MAX_JOINTS],
            force: [Vector3::zeros(); MAX_JOINTS],
            moment: [Vector3::zeros(); MAX_JOINTS],
            cmass: [T::zero(); MAX_JOINTS],
            cfirst: [Vector3::zeros(); MAX_JOINTS],
            cinertia: [Matrix3::zeros(); MAX_JOINTS],
            h: MatN::zeros(),
            tau: VecN::zeros(),
            rhs: VecN::zeros(),
        }
    }

    /// The rotations R_i = Rot_x(α_i) Rot_z(θ_i + q_i) of every joint at `q`.
    #[inline(always)]
    fn update_rotations<const N: usize>(&mut self, joints: &[KernelJoint<T>; N], q: &[T; N]) {
        for i in 0..N {
            let j = &joints[i];
            let (st, ct) = sin_cos(j.theta + q[i]);
            self.set_rotation(i, j, st, ct);
        }
    }

    #[inline(always)]
    pub(crate) fn set_rotation(&mut self, i: usize, j: &KernelJoint<T>, st: T, ct: T) {
        self.rot[i] = MdhRotation {
            ct,
            st,
            ca: j.cos_alpha,
            sa: j.sin_alpha,
            twist: j.twist,
        };
    }

    /// `update_rotations` for a `q` near a `q0` whose sines and cosines `base` are known:
    /// sin and cos of θ + q0 + δ by the angle-addition formulas, with sin δ and cos δ from
    /// their Taylor series when |δ| ≤ 1/64 (`small_angle_sin_cos`: the result is as
    /// accurate as `sin_cos`, at a fraction of its cost), from `sin_cos` otherwise. This is
    /// what the later stages of an RK4 step need: their q differ from the step's start by h q̇.
    #[inline(always)]
    fn update_rotations_near<const N: usize>(
        &mut self,
        joints: &[KernelJoint<T>; N],
        base: &[(T, T); N],
        q0: &[T; N],
        q: &[T; N],
    ) {
        for i in 0..N {
            let j = &joints[i];
            let d = q[i] - q0[i];
            let (s0, c0) = base[i];
            let (sd, one_minus_cd) = small_angle_sin_cos(d);
            let mut st = s0 + (c0 * sd - s0 * one_minus_cd);
            let mut ct = c0 - (s0 * sd + c0 * one_minus_cd);
            T::sin_cos_where(d.abs_gt(1.0 / 64.0), j.theta + q[i], &mut st, &mut ct);
            self.set_rotation(i, j, st, ct);
        }
    }

    /// sin and cos of θ_i + q_i of the last call, joint by joint.
    #[inline(always)]
    pub(crate) fn sin_cos<const N: usize>(&self) -> [(T, T); N] {
        std::array::from_fn(|i| (self.rot[i].st, self.rot[i].ct))
    }
}

/// Offsets |d| up to which `small_angle_sin_cos` takes its short series (sin to d⁵, 1 − cos to
/// d⁶: truncation below 2e-22 of their magnitudes). An RK4 stage at 0.1 ms moves a joint
/// this far only beyond about 10 rad/s.
const SHORT_SERIES_MAX: f64 = 1.0 / 1024.0;

/// (sin d, 1 − cos d) for |d| ≤ 1/64 by their Taylor series: to d⁵ and d⁶ in Horner form where
/// |d| ≤ `SHORT_SERIES_MAX`, elsewhere to d⁹ and d¹⁰ (truncation below 1e-20 of their
/// magnitudes), with the reciprocals of the factorial ratios as constants (no division).
#[inline(always)]
fn small_angle_sin_cos<T: Real>(d: T) -> (T, T) {
    let (c, one) = (T::splat, T::one());
    let d2 = d * d;
    let mut s = d + d * d2 * (c(-1.0 / 6.0) + d2 * c(1.0 / 120.0));
    let mut omc = d2 * (c(0.5) + d2 * (c(-1.0 / 24.0) + d2 * c(1.0 / 720.0)));
    let long = d.abs_gt(SHORT_SERIES_MAX);
    if T::any(long) {
        let s_long = d
            * (one
                - d2 * c(1.0 / 6.0)
                    * (one
                        - d2 * c(1.0 / 20.0)
                            * (one - d2 * c(1.0 / 42.0) * (one - d2 * c(1.0 / 72.0)))));
        let omc_long = d2
            * c(0.5)
            * (one
                - d2 * c(1.0 / 12.0)
                    * (one
                        - d2 * c(1.0 / 30.0)
                            * (one - d2 * c(1.0 / 56.0) * (one - d2 * c(1.0 / 90.0)))));
        s = T::select(long, s_long, s);
        omc = T::select(long, omc_long, omc);
    }
    (s, omc)
}

/// Error of the forward dynamics: the mass matrix is not positive definite.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularMassMatrix;

/// Recursive Newton-Euler: τ = H(q) q̈ + C(q, q̇) q̇ + `gravity_scale` · g(q), written to
/// `data.tau`. Rigid-body terms only (no rotor inertia, no friction).
pub fn rnea(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity_scale: f64,
) {
    data.check(model);
    with_n!(model.n(), N => rnea_mv::<N>(model, data, head(q), head(qd), head(qdd), gravity_scale))
}

multiversion!(fn rnea_mv<const N>(
    model: &Model, data: &mut Data, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], gravity_scale: f64,
) -> () => rnea_n {
    let km = model.kernel();
    data.update_rotations(km.joints::<N>(), q);
    rnea_at_rotations(km, data, qd, Some(qdd), gravity_scale);
});

/// `rnea` with the rotations of `data` already at q; `qdd` None means q̈ = 0.
#[inline(always)]
pub(crate) fn rnea_at_rotations<T: Real, const N: usize>(
    km: &KernelModel<T>,
    data: &mut Data<T>,
    qd: &[T; N],
    qdd: Option<&[T; N]>,
    gravity_scale: f64,
) {
    let js = km.joints::<N>();
    let mut w_prev = Vector3::zeros();
    let mut dw_prev = Vector3::zeros();
    let mut a_prev = km.gravity * T::splat(-gravity_scale);
    let qdd0 = match qdd {
        Some(qdd) => qdd[0],
        None => T::zero(),
    };
    if N > 0 {
        // the first link, on the fixed base: ω = q̇ z, ω̇ = q̈ z, a = Rᵀ a_base, written out
        // (the general step computes the same numbers from zero vectors, up to zeros' signs)
        let (r, j) = (&data.rot[0], &js[0]);
        let (wz, dz, c, m) = (qd[0], qdd0, j.com, &j.inertia);
        let w = Vector3::new(T::zero(), T::zero(), wz);
        let dw = Vector3::new(T::zero(), T::zero(), dz);
        let a = r.tr_mul(&a_prev);
        // z × v scaled: (ω z) × v = ω (−v_y, v_x, 0)
        let zc = z_cross(&c);
        let w_c = zc * wz;
        let ac = a + zc * dz + z_cross(&w_c) * wz;
        data.force[0] = ac * j.mass;
        let i_z = Vector3::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]);
        let iw = i_z * wz;
        data.moment[0] = i_z * dz + z_cross(&iw) * wz;
        w_prev = w;
        dw_prev = dw;
        a_prev = a;
    }
    for i in 1..N {
        let r = data.rot[i];
        let j = &js[i];
        let p = j.origin;
        // ω_i = Rᵀω_{i-1} + q̇_i z, ω̇_i = Rᵀω̇_{i-1} + (Rᵀω_{i-1}) × q̇_i z + q̈_i z
        let w_in = r.tr_mul(&w_prev);
        let w = Vector3::new(w_in[0], w_in[1], w_in[2] + qd[i]);
        let dw_in = r.tr_mul(&dw_prev);
        let dw = Vector3::new(
            dw_in[0] + w_in[1] * qd[i],
            dw_in[1] - w_in[0] * qd[i],
            match qdd {
                Some(qdd) => dw_in[2] + qdd[i],
                None => dw_in[2],
            },
        );
        let a = r.tr_mul(&(dw_prev.cross(&p) + w_prev.cross(&w_prev.cross(&p)) + a_prev));
        let c = j.com;
        let ac = a + dw.cross(&c) + w.cross(&w.cross(&c));
        data.force[i] = ac * j.mass;
        data.moment[i] = mat_vec(&j.inertia, &dw) + w.cross(&mat_vec(&j.inertia, &w));
        w_prev = w;
        dw_prev = dw;
        a_prev = a;
    }
    let mut f_next = Vector3::zeros();
    let mut n_next = Vector3::zeros();
    for i in (0..N).rev() {
        let c = js[i].com;
        let (f_child, n_child) = if i + 1 < N {
            let r = data.rot[i + 1];
            let rf = r.mul(&f_next);
            (rf, r.mul(&n_next) + js[i + 1].origin.cross(&rf))
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        let f = f_child + data.force[i];
        let m = data.moment[i] + n_child + c.cross(&data.force[i]);
        data.tau[i] = m[2];
        f_next = f;
        n_next = m;
    }
}

/// Composite-rigid-body algorithm: H(q) written to `data.h` (rigid-body part only).
pub fn crba(model: &Model, data: &mut Data, q: &[f64]) {
    data.check(model);
    with_n!(model.n(), N => crba_mv::<N>(model, data, head(q)))
}

multiversion!(fn crba_mv<const N>(model: &Model, data: &mut Data, q: &[f64; N]) -> () => crba_n {
    let km = model.kernel();
    data.update_rotations(km.joints::<N>(), q);
    crba_at_rotations(km.joints::<N>(), data);
});

/// `crba` with the rotations of `data` already at q.
#[inline(always)]
pub(crate) fn crba_at_rotations<T: Real, const N: usize>(
    js: &[KernelJoint<T>; N],
    data: &mut Data<T>,
) {
    for i in 0..N {
        data.cmass[i] = js[i].mass;
        data.cfirst[i] = js[i].first_moment;
        data.cinertia[i] = js[i].inertia_origin;
    }
    for i in (1..N).rev() {
        let (r, p) = (data.rot[i], js[i].origin);
        let m = data.cmass[i];
        let rh = r.mul(&data.cfirst[i]);
        // parallel-axis shift by p of a body with first moment rh:
        // −m[p]×[p]× − [p]×[rh]× − [rh]×[p]× = m(pᵀp 1 − p pᵀ) + 2(p·rh) 1 − p rhᵀ − rh pᵀ
        let s0 = m * p.dot(&p) + T::splat(2.0) * p.dot(&rh);
        let u = p * m + rh;
        let shift = Matrix3::from_fn(|r, c| {
            let diag = if r == c { s0 } else { T::zero() };
            diag - u[r] * p[c] - p[r] * rh[c]
        });
        let inertia = r.congruence(&data.cinertia[i]) + shift;
        data.cmass[i - 1] += m;
        data.cfirst[i - 1] += rh + p * m;
        data.cinertia[i - 1] += inertia;
    }
    for i in 0..N {
        // spatial force of subtree i under a unit acceleration of joint i, at origin i:
        // moment I_i z (the third column), force z × F_i
        let ci = &data.cinertia[i];
        let mut nn = Vector3::new(ci[(0, 2)], ci[(1, 2)], ci[(2, 2)]);
        let mut f = z_cross(&data.cfirst[i]);
        data.h[(i, i)] = nn[2];
        for j in (0..i).rev() {
            let r = data.rot[j + 1];
            let rf = r.mul(&f);
            nn = r.mul(&nn) + js[j + 1].origin.cross(&rf);
            f = rf;
            data.h[(j, i)] = nn[2];
            data.h[(i, j)] = nn[2];
        }
    }
}

/// Motorised forward dynamics (the paper's eq. 2) with optional locked joints:
/// (Ia N² + H) q̈ = `torque` − (N² Fv + C) q̇ − g, where `torque` is the joint-side motor torque
/// N Kc K v plus any additive fault torque. A joint with `locked[i]` has q̈_i = 0 and its
/// reaction is absorbed by the lock. Writes q̈ into `qdd`.
pub fn forward_dynamics(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    torque: &[f64],
    locked: Option<&[bool]>,
    qdd: &mut [f64],
) -> Result<(), SingularMassMatrix> {
    data.check(model);
    with_n!(model.n(), N => forward_dynamics_mv::<N>(
        model,
        data,
        head(q),
        head(qd),
        head(torque),
        locked.map(head),
        head_mut(qdd),
    ))
}

multiversion!(
    /// `forward_dynamics` for `N` joints (for `Plant::step`).
    pub(crate) fn forward_dynamics_mv<const N>(
    model: &Model,
    data: &mut Data,
    q: &[f64; N],
    qd: &[f64; N],
    torque: &[f64; N],
    locked: Option<&[bool; N]>,
    qdd: &mut [f64; N],
) -> Result<(), SingularMassMatrix> => forward_dynamics_n {
    let km = model.kernel();
    data.update_rotations(km.joints::<N>(), q);
    forward_dynamics_at_rotations(km, data, qd, torque, locked, qdd)
});

multiversion!(
    /// `forward_dynamics` at a `q` near `q0`, whose sines and cosines `base` are known (see
    /// `Data::update_rotations_near`): the later stages of an RK4 step (for `Plant::step`).
    pub(crate) fn forward_dynamics_near_mv<const N>(
    model: &Model,
    data: &mut Data,
    base: &[(f64, f64); N],
    q0: &[f64; N],
    q: &[f64; N],
    qd: &[f64; N],
    torque: &[f64; N],
    locked: Option<&[bool; N]>,
    qdd: &mut [f64; N],
) -> Result<(), SingularMassMatrix> => forward_dynamics_near_n {
    let km = model.kernel();
    data.update_rotations_near(km.joints::<N>(), base, q0, q);
    forward_dynamics_at_rotations(km, data, qd, torque, locked, qdd)
});

multiversion!(
    /// Four forward dynamics at once, lane l for the state, torque and locks of lane l, with the
    /// model constants of `km` (see `KernelModel::from_lanes`). With `near` = (sines and cosines,
    /// q0) the rotations come from a nearby q0, as in `forward_dynamics_near_mv`. Lane l computes
    /// bit for bit what `forward_dynamics` computes for it. A lane whose mass matrix is not
    /// positive definite fails the whole call.
    pub(crate) fn forward_dynamics_lanes<const N>(
    km: &KernelModel<F64x4>,
    data: &mut Data<F64x4>,
    near: Option<(&[(F64x4, F64x4); N], &[F64x4; N])>,
    q: &[F64x4; N],
    qd: &[F64x4; N],
    torque: &[F64x4; N],
    locked: Option<&[[bool; LANES]; N]>,
    qdd: &mut [F64x4; N],
) -> Result<(), SingularMassMatrix> => forward_dynamics_lanes_n {
    match near {
        None => data.update_rotations(km.joints::<N>(), q),
        Some((base, q0)) => data.update_rotations_near(km.joints::<N>(), base, q0, q),
    }
    forward_dynamics_at_rotations(km, data, qd, torque, locked, qdd)
});

/// `forward_dynamics` with the rotations of `data` already at q.
#[inline(always)]
fn forward_dynamics_at_rotations<T: Real, const N: usize>(
    km: &KernelModel<T>,
    data: &mut Data<T>,
    qd: &[T; N],
    torque: &[T; N],
    locked: Option<&[T::Mask; N]>,
    qdd: &mut [T; N],
) -> Result<(), SingularMassMatrix> {
    let js = km.joints::<N>();
    let done = match &km.customized {
        Some(k) => customized::bias_and_mass(k, data, qd),
        None => false,
    };
    if !done {
        rnea_at_rotations(km, data, qd, None, 1.0);
        crba_at_rotations(js, data);
    }
    for i in 0..N {
        let j = &js[i];
        data.h[(i, i)] += j.armature;
        data.rhs[i] = torque[i] - data.tau[i] - j.damping * qd[i];
    }
    if let Some(locked) = locked {
        let (zero, one) = (T::zero(), T::one());
        for i in (0..N).filter(|&i| T::any(locked[i])) {
            for k in 0..N {
                if k != i {
                    data.h[(i, k)] = T::select(locked[i], zero, data.h[(i, k)]);
                    data.h[(k, i)] = T::select(locked[i], zero, data.h[(k, i)]);
                }
            }
            data.h[(i, i)] = T::select(locked[i], one, data.h[(i, i)]);
            data.rhs[i] = T::select(locked[i], zero, data.rhs[i]);
        }
    }
    ldlt_solve_n::<T, N>(&mut data.h, &mut data.rhs)?;
    qdd.copy_from_slice(&data.rhs.as_slice()[..N]);
    Ok(())
}

/// The terms of the generalized-momentum residual in one O(n) pass, allocation-free:
/// `p` = (H + Ia N²) q̇ (generalized momentum, rotors included), `ctqd` = Cᵀ(q, q̇) q̇ and
/// `g` = g(q). In frame i, with S_i = (z, 0), V_i = (ω_i, v_i) the link's spatial velocity at
/// origin i and (L_i, P_i) the spatial momentum of the subtree from link i, about origin i:
/// p_i = z·L_i + Ia N² q̇_i, (Cᵀq̇)_i = −(S_i × V_i)·(L_i, P_i), g_i = −z·(F_i × g_i) with F_i
/// the subtree's first moment of mass and g_i the gravity vector in frame i.
pub fn momentum_terms(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    p: &mut [f64],
    ctqd: &mut [f64],
    g: &mut [f64],
) {
    data.check(model);
    with_n!(model.n(), N => momentum_terms_mv::<N>(
        model,
        data,
        head(q),
        head(qd),
        head_mut(p),
        head_mut(ctqd),
        head_mut(g),
    ))
}

multiversion!(fn momentum_terms_mv<const N>(
    model: &Model,
    data: &mut Data,
    q: &[f64; N],
    qd: &[f64; N],
    p: &mut [f64; N],
    ctqd: &mut [f64; N],
    g: &mut [f64; N],
) -> () => momentum_terms_n {
    momentum_terms_kernel(model.kernel(), data, q, qd, p, ctqd, g)
});

multiversion!(
    /// `momentum_terms` of four states at once, lane l with the constants of `km`'s lane l;
    /// lane l computes bit for bit what `momentum_terms` computes for it.
    pub(crate) fn momentum_terms_lanes<const N>(
    km: &KernelModel<F64x4>,
    data: &mut Data<F64x4>,
    q: &[F64x4; N],
    qd: &[F64x4; N],
    p: &mut [F64x4; N],
    ctqd: &mut [F64x4; N],
    g: &mut [F64x4; N],
) -> () => momentum_terms_lanes_n {
    momentum_terms_kernel(km, data, q, qd, p, ctqd, g)
});

#[inline(always)]
fn momentum_terms_kernel<T: Real, const N: usize>(
    km: &KernelModel<T>,
    data: &mut Data<T>,
    q: &[T; N],
    qd: &[T; N],
    p: &mut [T; N],
    ctqd: &mut [T; N],
    g: &mut [T; N],
) {
    data.update_rotations(km.joints::<N>(), q);
    let done = match &km.customized {
        Some(k) => customized::momentum_terms(k, data, qd, p, ctqd, g),
        None => false,
    };
    if !done {
        momentum_terms_at_rotations(km, data, qd, p, ctqd, g);
    }
}

/// `momentum_terms` with the rotations of `data` already at q.
#[inline(always)]
pub(crate) fn momentum_terms_at_rotations<T: Real, const N: usize>(
    km: &KernelModel<T>,
    data: &mut Data<T>,
    qd: &[T; N],
    p: &mut [T; N],
    ctqd: &mut [T; N],
    g: &mut [T; N],
) {
    let js = km.joints::<N>();
    // forward: velocities (omega, origin velocity in `acc`), gravity in `domega`
    let mut w_prev = Vector3::zeros();
    let mut v_prev = Vector3::zeros();
    let mut g_prev = km.gravity;
    for i in 0..N {
        let r = data.rot[i];
        let w_in = r.tr_mul(&w_prev);
        let w = Vector3::new(w_in[0], w_in[1], w_in[2] + qd[i]);
        let v = r.tr_mul(&(v_prev + w_prev.cross(&js[i].origin)));
        let gl = r.tr_mul(&g_prev);
        data.omega[i] = w;
        data.acc[i] = v;
        data.domega[i] = gl;
        w_prev = w;
        v_prev = v;
        g_prev = gl;
    }
    // backward: subtree momentum (moment = angular about origin i, force = linear), mass and
    // first moment (cmass, cfirst)
    for i in (0..N).rev() {
        let j = &js[i];
        let (w, v) = (data.omega[i], data.acc[i]);
        let lin = (v + w.cross(&j.com)) * j.mass;
        let mut ang = mat_vec(&j.inertia, &w) + j.com.cross(&lin);
        let mut lin_sub = lin;
        let mut mass = j.mass;
        let mut first = j.first_moment;
        if i + 1 < N {
            let (r, pc) = (data.rot[i + 1], js[i + 1].origin);
            let rl = r.mul(&data.force[i + 1]);
            lin_sub += rl;
            ang += r.mul(&data.moment[i + 1]) + pc.cross(&rl);
            mass += data.cmass[i + 1];
            first += r.mul(&data.cfirst[i + 1]) + pc * data.cmass[i + 1];
        }
        data.force[i] = lin_sub;
        data.moment[i] = ang;
        data.cmass[i] = mass;
        data.cfirst[i] = first;
        p[i] = ang[2] + j.armature * qd[i];
        ctqd[i] = -(z_cross(&w).dot(&ang) + z_cross(&v).dot(&lin_sub));
        g[i] = -first.cross(&data.domega[i])[2];
    }
}

/// Solve H x = b for the symmetric positive definite top-left n x n block of `h` by an
/// in-place LDLᵀ factorization (`h` is overwritten, `b` becomes x). A fixed-capacity,
/// allocation-free kernel for n ≤ 7: nalgebra's generic Cholesky costs about 5x more here.
pub fn ldlt_solve_in_place(h: &mut MatN, b: &mut VecN, n: usize) -> Result<(), SingularMassMatrix> {
    with_n!(n, N => ldlt_solve_n::<f64, N>(h, b))
}

/// Row by row (up-looking): row j of L from u_jk = l_jk d_k = h_jk − Σ_{m<k} u_jm l_km, then
/// d_j = h_jj − Σ_k u_jk l_jk, with the forward substitution L z = b folded into the same
/// pass. The chain of dependent operations (what bounds a 5 x 5 solve, not the operation
/// count) is then one division, one product and one subtraction per row.
#[inline(always)]
fn ldlt_solve_n<T: Real, const N: usize>(
    h: &mut MatN<T>,
    b: &mut VecN<T>,
) -> Result<(), SingularMassMatrix> {
    let mut inv_d = [T::zero(); N];
    for j in 0..N {
        let mut u = [T::zero(); N];
        let mut zj = b[j];
        let mut dj = h[(j, j)];
        for k in 0..j {
            let mut ujk = h[(j, k)];
            for m in 0..k {
                ujk -= u[m] * h[(k, m)];
            }
            u[k] = ujk;
            let ljk = ujk * inv_d[k];
            h[(j, k)] = ljk;
            zj -= ljk * b[k];
            dj -= ujk * ljk;
        }
        if !dj.all_positive() {
            return Err(SingularMassMatrix);
        }
        h[(j, j)] = dj;
        inv_d[j] = T::one() / dj;
        b[j] = zj;
    }
    for i in (0..N).rev() {
        let mut xi = b[i] * inv_d[i];
        for k in i + 1..N {
            xi -= h[(k, i)] * b[k];
        }
        b[i] = xi;
    }
    Ok(())
}

/// Motion cross product (ω1, v1) × (ω2, v2) of spatial motion vectors (angular part first).
fn cross_motion(a: &Vector6<f64>, b: &Vector6<f64>) -> Vector6<f64> {
    let (wa, va) = (a.fixed_rows::<3>(0), a.fixed_rows::<3>(3));
    let (wb, vb) = (b.fixed_rows::<3>(0), b.fixed_rows::<3>(3));
    let w = wa.cross(&wb);
    let v = wa.cross(&vb) + va.cross(&wb);
    Vector6::new(w[0], w[1], w[2], v[0], v[1], v[2])
}

/// 6x6 matrix of the motion cross product `crm(s)`, so that crm(s) m = s × m.
fn crm(s: &Vector6<f64>) -> Matrix6<f64> {
    let w = s.fixed_rows::<3>(0).into_owned().cross_matrix();
    let v = s.fixed_rows::<3>(3).into_owned().cross_matrix();
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&v);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    m
}

/// World-frame quantities: joint twists S_i (axis through the joint origin, at the base
/// origin) and link spatial inertias about the base origin.
struct WorldChain {
    axes: Vec<Vector6<f64>>,
    inertias: Vec<Matrix6<f64>>,
}

fn world_chain(model: &Model, q: &[f64]) -> WorldChain {
    let (rw, pw) = world_frames(model, q);
    let mut axes = Vec::with_capacity(model.n());
    let mut inertias = Vec::with_capacity(model.n());
    for (i, j) in model.joints.iter().enumerate() {
        let z = rw[i].column(2).into_owned();
        let v = pw[i].cross(&z);
        axes.push(Vector6::new(z[0], z[1], z[2], v[0], v[1], v[2]));
        let c = pw[i] + rw[i] * j.com;
        let ic = rw[i] * j.inertia * rw[i].transpose();
        let cx = c.cross_matrix();
        // spatial inertia about the origin: [Ic + m cx cxᵀ, m cx; m cxᵀ, m 1]
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(ic - j.mass * cx * cx));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(j.mass * cx));
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-j.mass * cx));
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(j.mass * Matrix3::identity()));
        inertias.push(m);
    }
    WorldChain { axes, inertias }
}

/// ∂H/∂q_k for every k, each n x n (rigid-body part; the rotor inertia is constant).
pub fn mass_matrix_derivatives(model: &Model, q: &[f64]) -> Vec<DMatrix<f64>> {
    let n = model.n();
    let wc = world_chain(model, q);
    // composite inertias Ic_m = sum over l >= m
    let mut comp = wc.inertias.clone();
    for m in (0..n - 1).rev() {
        let next = comp[m + 1];
        comp[m] += next;
    }
    let s = &wc.axes;
    let mut out = vec![DMatrix::zeros(n, n); n];
    for k in 0..n {
        let crm_k = crm(&s[k]);
        let crf_k = -crm_k.transpose();
        for i in 0..n {
            for j in i..n {
                // H_ij = S_iᵀ Ic_j S_j for i <= j
                let ds_i = if k < i {
                    cross_motion(&s[k], &s[i])
                } else {
                    Vector6::zeros()
                };
                let ds_j = if k < j {
                    cross_motion(&s[k], &s[j])
                } else {
                    Vector6::zeros()
                };
                let ic = &comp[j.max(k)];
                let dic = crf_k * ic - ic * crm_k;
                let v = ds_i.dot(&(comp[j] * s[j]))
                    + s[i].dot(&(dic * s[j]))
                    + s[i].dot(&(comp[j] * ds_j));
                out[k][(i, j)] = v;
                out[k][(j, i)] = v;
            }
        }
    }
    out
}

/// Coriolis and centrifugal matrix in Christoffel form,
/// C_ij = Σ_k ½ (∂H_ij/∂q_k + ∂H_ik/∂q_j − ∂H_jk/∂q_i) q̇_k, so that Ḣ − 2C is skew-symmetric.
pub fn coriolis_matrix(model: &Model, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
    let n = model.n();
    let dh = mass_matrix_derivatives(model, q);
    let mut c = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            let mut s = 0.0;
            for k in 0..n {
                s += (dh[k][(i, j)] + dh[j][(i, k)] - dh[i][(j, k)]) * qd[k];
            }
            c[(i, j)] = 0.5 * s;
        }
    }
    c
}

/// Cᵀ(q, q̇) q̇ = ∂T/∂q (T the kinetic energy), in O(n):
/// (Cᵀq̇)_i = −(S_i × V_i) · Σ_{l ≥ i} h_l, with V_i the spatial velocity of link i and h_l
/// the spatial momentum of link l, all in the base frame.
pub fn coriolis_transpose_qd(model: &Model, q: &[f64], qd: &[f64]) -> DVector<f64> {
    let n = model.n();
    let wc = world_chain(model, q);
    let mut vel = Vec::with_capacity(n);
    let mut v = Vector6::zeros();
    for i in 0..n {
        v += wc.axes[i] * qd[i];
        vel.push(v);
    }
    let mut out = DVector::zeros(n);
    let mut momentum = Vector6::zeros();
    for i in (0..n).rev() {
        momentum += wc.inertias[i] * vel[i];
        out[i] = -cross_motion(&wc.axes[i], &vel[i]).dot(&momentum);
    }
    out
}

/// ∂g/∂q at q, n x n and symmetric (the Hessian of the potential energy).
pub fn gravity_jacobian(model: &Model, q: &[f64]) -> DMatrix<f64> {
    let n = model.n();
    let (rw, pw) = world_frames(model, q);
    let g0 = model.gravity;
    // w_i = Σ_{l>=i} m_l (c_l − p_i)
    let mut first = vec![Vector3::zeros(); n];
    let mut mass = vec![0.0; n];
    let mut acc_first = Vector3::zeros();
    let mut acc_mass = 0.0;
    for i in (0..n).rev() {
        let j = &model.joints[i];
        acc_first += j.mass * (pw[i] + rw[i] * j.com);
        acc_mass += j.mass;
        first[i] = acc_first;
        mass[i] = acc_mass;
    }
    let w: Vec<Vector3<f64>> = (0..n).map(|i| first[i] - mass[i] * pw[i]).collect();
    let z: Vec<Vector3<f64>> = (0..n).map(|i| rw[i].column(2).into_owned()).collect();
    let mut out = DMatrix::zeros(n, n);
    for i in 0..n {
        for k in 0..n {
            out[(i, k)] = if k <= i {
                -(z[k].cross(&z[i]).dot(&w[i].cross(&g0)) + z[i].dot(&z[k].cross(&w[i]).cross(&g0)))
            } else {
                -z[i].dot(&z[k].cross(&w[k]).cross(&g0))
            };
        }
    }
    out
}

/// Kinetic energy ½ q̇ᵀ (H + Ia N²) q̇ and potential energy −Σ m_l g0·c_l (J).
pub fn energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> (f64, f64) {
    crba(model, data, q);
    let n = model.n();
    let mut t = 0.0;
    for i in 0..n {
        t += 0.5 * model.joints[i].armature() * qd[i] * qd[i];
        for k in 0..n {
            t += 0.5 * qd[i] * data.h[(i, k)] * qd[k];
        }
    }
    let (rw, pw) = world_frames(model, q);
    let u: f64 = model
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| -j.mass * model.gravity.dot(&(pw[i] + rw[i] * j.com)))
        .sum();
    (t, u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::PAPER5_TOML;

    fn paper5() -> Model {
        Model::from_toml_str(PAPER5_TOML, "paper5").unwrap()
    }

    /// paper5 with a centre of mass off its link's axis: not the customized model's
    /// structure, so the general kernels run.
    fn paper5_general() -> Model {
        let mut spec = paper5().spec;
        spec.joints[1].link.com[1] = 0.01;
        let m = Model::from_spec(spec, "paper5, general").unwrap();
        assert!(m.kernel().customized.is_none() && paper5().kernel().customized.is_some());
        m
    }

    const Q: [f64; 5] = [0.3, -0.2, 0.7, 0.1, -0.4];
    const QD: [f64; 5] = [0.5, -1.1, 0.8, 1.3, -0.7];

    /// The dispatched kernels (the FMA/AVX2 copy where the CPU has it) and the plain copy
    /// perform the same IEEE operations: their results are equal bit for bit.
    #[test]
    fn dispatched_and_plain_kernels_agree() {
        dispatched_and_plain_kernels_agree_on(paper5());
        dispatched_and_plain_kernels_agree_on(paper5_general());
    }

    fn dispatched_and_plain_kernels_agree_on(m: Model) {
        let (mut d1, mut d2) = (Data::new(&m), Data::new(&m));
        let torque = [0.5, 27.0, 7.0, 0.1, -0.2];
        let (mut a1, mut a2) = ([0.0; 5], [0.0; 5]);
        for locked in [None, Some(&[false, true, false, false, true])] {
            forward_dynamics(
                &m,
                &mut d1,
                &Q,
                &QD,
                &torque,
                locked.map(|l| &l[..]),
                &mut a1,
            )
            .unwrap();
            forward_dynamics_n::<5>(&m, &mut d2, &Q, &QD, &torque, locked, &mut a2).unwrap();
            for i in 0..5 {
                assert_eq!(a1[i].to_bits(), a2[i].to_bits(), "{a1:?} {a2:?}");
            }
        }
        let (mut p1, mut c1, mut g1) = ([0.0; 5], [0.0; 5], [0.0; 5]);
        let (mut p2, mut c2, mut g2) = ([0.0; 5], [0.0; 5], [0.0; 5]);
        momentum_terms(&m, &mut d1, &Q, &QD, &mut p1, &mut c1, &mut g1);
        momentum_terms_n::<5>(&m, &mut d2, &Q, &QD, &mut p2, &mut c2, &mut g2);
        for (x, y) in p1
            .iter()
            .chain(&c1)
            .chain(&g1)
            .zip(p2.iter().chain(&c2).chain(&g2))
        {
            assert_eq!(x.to_bits(), y.to_bits(), "{x} {y}");
        }
    }

    /// Four lanes of forward dynamics (different models, states, torques and locks) give,
    /// lane for lane, the scalar kernel's results bit for bit, directly and near a q0.
    #[test]
    fn lanes_compute_the_scalar_forward_dynamics_bit_for_bit() {
        lanes_compute_the_scalar_forward_dynamics_on(paper5());
        lanes_compute_the_scalar_forward_dynamics_on(paper5_general());
    }

    fn lanes_compute_the_scalar_forward_dynamics_on(base: Model) {
        let models: Vec<Model> = (0..LANES)
            .map(|l| {
                let mut spec = base.spec.clone();
                spec.joints[2].link.mass *= 1.0 + 0.1 * l as f64;
                spec.joints[4].motor.viscous_friction *= 1.0 + 0.2 * l as f64;
                Model::from_spec(spec, "lane").unwrap()
            })
            .collect();
        let km = KernelModel::<F64x4>::from_lanes([0, 1, 2, 3].map(|l| models[l].kernel()), F64x4);
        let lane = |f: &dyn Fn(usize, usize) -> f64| -> [F64x4; 5] {
            std::array::from_fn(|i| F64x4(std::array::from_fn(|l| f(l, i))))
        };
        let q0 = lane(&|l, i| Q[i] + 0.3 * l as f64);
        // offsets of each joint in the short and long series' ranges (in different lanes), and
        // beyond both (lane 3)
        let q = lane(&|l, i| {
            let offset = 1e-3 * (i as f64 - 2.0) * (1.0 - 0.4 * l as f64);
            Q[i] + 0.3 * l as f64 + offset + if l == 3 { 0.1 } else { 0.0 }
        });
        let qd = lane(&|l, i| QD[i] * (1.0 - 0.2 * l as f64));
        let tau = lane(&|l, i| [0.5, 27.0, 7.0, 0.1, -0.2][i] + l as f64);
        let locks: [[bool; LANES]; 5] = std::array::from_fn(|i| {
            std::array::from_fn(|l| (l == 1 && i == 2) || (l == 2 && i != 0))
        });
        let mut dl = Data::<F64x4>::with_joints(5);
        for with_locks in [false, true] {
            let locked = with_locks.then_some(&locks);
            let mut a = [F64x4::default(); 5];
            forward_dynamics_lanes(&km, &mut dl, None, &q0, &qd, &tau, locked, &mut a).unwrap();
            let sc = dl.sin_cos::<5>();
            let mut a_near = [F64x4::default(); 5];
            forward_dynamics_lanes(
                &km,
                &mut dl,
                Some((&sc, &q0)),
                &q,
                &qd,
                &tau,
                locked,
                &mut a_near,
            )
            .unwrap();
            for l in 0..LANES {
                let m = &models[l];
                let mut d = Data::new(m);
                let pick = |v: &[F64x4; 5]| -> [f64; 5] { std::array::from_fn(|i| v[i].0[l]) };
                let lk: [bool; 5] = std::array::from_fn(|i| locks[i][l]);
                let lk = with_locks.then_some(&lk);
                let mut s = [0.0; 5];
                forward_dynamics_n::<5>(m, &mut d, &pick(&q0), &pick(&qd), &pick(&tau), lk, &mut s)
                    .unwrap();
                assert_eq!(pick(&a), s, "lane {l}");
                let base = d.sin_cos::<5>();
                let mut s_near = [0.0; 5];
                forward_dynamics_near_n::<5>(
                    m,
                    &mut d,
                    &base,
                    &pick(&q0),
                    &pick(&q),
                    &pick(&qd),
                    &pick(&tau),
                    lk,
                    &mut s_near,
                )
                .unwrap();
                assert_eq!(pick(&a_near), s_near, "lane {l}, near");
                if with_locks {
                    for i in 0..5 {
                        if locks[i][l] {
                            assert_eq!(s[i], 0.0);
                        }
                    }
                }
            }
        }
        // the momentum residual's terms, bit for bit (zeros' signs included)
        let z = [F64x4::default(); 5];
        let (mut p, mut ct, mut g) = (z, z, z);
        momentum_terms_lanes(&km, &mut dl, &q, &qd, &mut p, &mut ct, &mut g);
        for l in 0..LANES {
            let m = &models[l];
            let mut d = Data::new(m);
            let pick = |v: &[F64x4; 5]| -> [f64; 5] { std::array::from_fn(|i| v[i].0[l]) };
            let (mut ps, mut cs, mut gs) = ([0.0; 5], [0.0; 5], [0.0; 5]);
            momentum_terms(m, &mut d, &pick(&q), &pick(&qd), &mut ps, &mut cs, &mut gs);
            let bits = |v: [f64; 5]| v.map(f64::to_bits);
            assert_eq!(bits(pick(&p)), bits(ps), "lane {l}, momentum");
            assert_eq!(bits(pick(&ct)), bits(cs), "lane {l}, Cᵀq̇");
            assert_eq!(bits(pick(&g)), bits(gs), "lane {l}, gravity");
            assert!(ps.iter().chain(&cs).chain(&gs).all(|x| x.is_finite()));
            assert!(cs.iter().any(|&x| x != 0.0), "Cᵀq̇ exercised");
        }
    }

    /// Rotations near a known angle (the later RK4 stages) match `sin_cos` of the angle.
    #[test]
    fn rotations_near_a_known_angle_match_sin_cos() {
        let m = paper5();
        let js = m.kernel().joints::<5>();
        let mut d = Data::new(&m);
        let mut worst: f64 = 0.0;
        for k in 0..2000 {
            let x = k as f64;
            let q0: [f64; 5] = std::array::from_fn(|i| 6.0 * ((x * 0.37 + i as f64) * 1.3).sin());
            // offsets in the short series' range, the long one's, and beyond both
            let scale = [1e-4, 3e-3, 0.03][k % 3];
            let dq: [f64; 5] = std::array::from_fn(|i| scale * ((x * 0.11 + i as f64) * 2.1).cos());
            let q: [f64; 5] = std::array::from_fn(|i| q0[i] + dq[i]);
            d.update_rotations(js, &q0);
            let base = d.sin_cos::<5>();
            d.update_rotations_near(js, &base, &q0, &q);
            for i in 0..5 {
                let (s, c) = (js[i].theta + q[i]).sin_cos();
                worst = worst
                    .max((d.rot[i].st - s).abs())
                    .max((d.rot[i].ct - c).abs());
            }
        }
        assert!(worst < 1e-15, "worst {worst:e}");
    }

    #[test]
    fn crba_matches_rnea_columns() {
        let m = paper5();
        let mut d = Data::new(&m);
        crba(&m, &mut d, &Q);
        let hm = d.mass_matrix();
        for k in 0..5 {
            let mut e = [0.0; 5];
            e[k] = 1.0;
            rnea(&m, &mut d, &Q, &[0.0; 5], &e, 0.0);
            for i in 0..5 {
                assert!((d.tau[i] - hm[(i, k)]).abs() < 1e-12);
            }
        }
        assert!((hm.clone() - hm.transpose()).abs().max() < 1e-14);
    }

    #[test]
    fn coriolis_terms_agree() {
        let m = paper5();
        let mut d = Data::new(&m);
        rnea(&m, &mut d, &Q, &QD, &[0.0; 5], 0.0);
        let cqd_rnea = d.torque();
        let c = coriolis_matrix(&m, &Q, &QD);
        let cqd = &c * DVector::from_row_slice(&QD);
        assert!((cqd - cqd_rnea).abs().max() < 1e-10);
        // Cᵀ q̇ from the O(n) formula against the full matrix
        let ct = c.transpose() * DVector::from_row_slice(&QD);
        let fast = coriolis_transpose_qd(&m, &Q, &QD);
        assert!((ct - fast).abs().max() < 1e-10);
    }

    #[test]
    fn momentum_terms_match_the_matrix_forms() {
        let m = paper5();
        let mut d = Data::new(&m);
        let (mut p, mut ct, mut g) = ([0.0; 5], [0.0; 5], [0.0; 5]);
        momentum_terms(&m, &mut d, &Q, &QD, &mut p, &mut ct, &mut g);
        crba(&m, &mut d, &Q);
        let mut h = d.mass_matrix();
        for i in 0..5 {
            h[(i, i)] += m.joints[i].armature();
        }
        let p_ref = h * DVector::from_row_slice(&QD);
        let ct_ref = coriolis_matrix(&m, &Q, &QD).transpose() * DVector::from_row_slice(&QD);
        rnea(&m, &mut d, &Q, &[0.0; 5], &[0.0; 5], 1.0);
        for i in 0..5 {
            assert!((p[i] - p_ref[i]).abs() < 1e-12, "p {i}");
            assert!((ct[i] - ct_ref[i]).abs() < 1e-10, "ct {i}");
            assert!((g[i] - d.tau[i]).abs() < 1e-12, "g {i}");
        }
    }

    #[test]
    fn gravity_jacobian_matches_finite_differences() {
        let m = paper5();
        let mut d = Data::new(&m);
        let dg = gravity_jacobian(&m, &Q);
        let h = 1e-6;
        for k in 0..5 {
            let mut qp = Q;
            let mut qm = Q;
            qp[k] += h;
            qm[k] -= h;
            rnea(&m, &mut d, &qp, &[0.0; 5], &[0.0; 5], 1.0);
            let gp = d.torque();
            rnea(&m, &mut d, &qm, &[0.0; 5], &[0.0; 5], 1.0);
            let gm = d.torque();
            for i in 0..5 {
                let fd = (gp[i] - gm[i]) / (2.0 * h);
                assert!(
                    (fd - dg[(i, k)]).abs() < 1e-6,
                    "({i},{k}) {fd} vs {}",
                    dg[(i, k)]
                );
            }
        }
    }

    #[test]
    fn forward_dynamics_inverts_inverse_dynamics() {
        let m = paper5();
        let mut d = Data::new(&m);
        let tau = [1.0, -2.0, 0.5, 0.3, -0.1];
        let mut qdd = [0.0; 5];
        forward_dynamics(&m, &mut d, &Q, &QD, &tau, None, &mut qdd).unwrap();
        rnea(&m, &mut d, &Q, &QD, &qdd, 1.0);
        for i in 0..5 {
            let j = &m.joints[i];
            let back = d.tau[i] + j.armature() * qdd[i] + j.damping() * QD[i];
            assert!((back - tau[i]).abs() < 1e-10);
        }
    }
}
