"""Design at the operating point (sections 3.2 and 3.3 of the paper): the linearization against
finite differences of the nonlinear model, the controllability canonical form, pole placement
of the state feedback and of the Luenberger observer, and the designs that must be refused.
"""

from __future__ import annotations

import subprocess
import sys

import control
import numpy as np
import pytest

import faultarm
from faultarm.design import (
    DEFAULT_CONTROLLER_POLES,
    DEFAULT_OBSERVER_POLES,
    controllability,
    controllability_form,
    design,
    design_summary,
    linearize,
    observer_gain,
    place,
    rk4_amplification,
    settling_time,
    zoh,
)

FD_STEP = 1e-6  # central finite differences of forward_dynamics


@pytest.fixture(scope="module")
def robot() -> faultarm.Robot:
    return faultarm.Robot.load("paper5")


@pytest.fixture(scope="module")
def q_e(robot) -> np.ndarray:
    return robot.configurations["operating_point"]


@pytest.fixture(scope="module")
def d0(robot, q_e):
    return design(robot, q_e)


def assert_same_poles(got, want, rtol=1e-6):
    got = np.sort_complex(np.asarray(got, dtype=complex))
    want = np.sort_complex(np.asarray(want, dtype=complex))
    assert got.shape == want.shape
    scale = max(1.0, np.abs(want).max())
    np.testing.assert_allclose(got, want, rtol=rtol, atol=rtol * scale)


def random_poles(rng: np.random.Generator, count: int, low: float, high: float) -> np.ndarray:
    """count distinct stable poles in [-high, -low]: two conjugate pairs, the rest real."""
    re = -rng.uniform(low, high, 2)
    im = rng.uniform(0.5, 0.5 * high, 2)
    pairs = [complex(a, b) for a, b in zip(re, im, strict=True)]
    reals = -np.sort(rng.uniform(low, high, count - 4))
    return np.array([*pairs, *np.conj(pairs), *reals], dtype=complex)


# -------------------------------------------------------------------- linearization
def fd_linearization(robot, q_e, v_e, free):
    """A, B of eq. 5 on the free joints by central differences of robot.forward_dynamics at
    (q_e, 0, v_e), the other joints locked."""
    n = robot.n
    locked = [i not in set(free) for i in range(n)]
    lk = locked if any(locked) else None
    m = len(free)

    def qdd(q, qd, v):
        return robot.forward_dynamics(q, qd, v, locked=lk)[free]

    dq = np.zeros((m, m))
    dqd = np.zeros((m, m))
    dv = np.zeros((m, m))
    zero = np.zeros(n)
    for c, j in enumerate(free):
        e = np.zeros(n)
        e[j] = FD_STEP
        dq[:, c] = (qdd(q_e + e, zero, v_e) - qdd(q_e - e, zero, v_e)) / (2 * FD_STEP)
        dqd[:, c] = (qdd(q_e, e, v_e) - qdd(q_e, -e, v_e)) / (2 * FD_STEP)
        dv[:, c] = (qdd(q_e, zero, v_e + e) - qdd(q_e, zero, v_e - e)) / (2 * FD_STEP)
    A = np.block([[np.zeros((m, m)), np.eye(m)], [dq, dqd]])
    B = np.vstack([np.zeros((m, m)), dv])
    return A, B


@pytest.mark.parametrize(
    "locked", [None, [2], [1, 3]], ids=["all_free", "q3_locked", "q2_q4_locked"]
)
def test_linearization_matches_finite_differences(robot, q_e, locked):
    lin = linearize(robot, q_e, locked)
    free = [i for i in range(robot.n) if locked is None or i not in locked]
    np.testing.assert_array_equal(lin.free, free)
    m = len(free)
    assert lin.A.shape == (2 * m, 2 * m) and lin.B.shape == (2 * m, m) and lin.C.shape == (m, 2 * m)
    # the equilibrium really is one: no acceleration at (q_e, 0, v_e)
    lk = None if locked is None else [i in locked for i in range(robot.n)]
    acc = robot.forward_dynamics(q_e, np.zeros(robot.n), lin.v_e, locked=lk)
    assert np.abs(acc).max() < 1e-10
    if locked is not None:
        assert np.all(lin.v_e[locked] == 0.0)
    A_fd, B_fd = fd_linearization(robot, q_e, lin.v_e, free)
    np.testing.assert_allclose(lin.A, A_fd, rtol=1e-6, atol=1e-6 * np.abs(A_fd).max())
    np.testing.assert_allclose(lin.B, B_fd, rtol=1e-6, atol=1e-6 * np.abs(B_fd).max())
    np.testing.assert_array_equal(lin.C, np.hstack([np.eye(m), np.zeros((m, m))]))


def test_locked_linearization_is_not_the_full_one_restricted(robot, q_e):
    """Locking a joint removes its coupling: the reduced A is not a sub-block of the full A
    in general (the lower-left block M⁻¹ ∂g/∂q changes with the inverse of a smaller M)."""
    full = linearize(robot, q_e)
    red = linearize(robot, q_e, [2])
    free = [0, 1, 3, 4]
    sub = full.A[np.ix_([*free, *(5 + np.array(free))], [*free, *(5 + np.array(free))])]
    assert np.abs(sub - red.A).max() > 1e-3 * np.abs(red.A).max()


def test_state_space_has_the_same_matrices(robot, q_e):
    lin = linearize(robot, q_e)
    ss = lin.state_space()
    assert isinstance(ss, control.StateSpace)
    np.testing.assert_array_equal(ss.A, lin.A)
    np.testing.assert_array_equal(ss.B, lin.B)
    np.testing.assert_array_equal(ss.C, lin.C)
    np.testing.assert_array_equal(ss.D, np.zeros((5, 5)))


# -------------------------------------------------------------------- canonical form
def assert_luenberger_structure(A, B, cf, tol=1e-8):
    """T A T⁻¹: within each block, every row but the last is the unit shift row (a 1 just right
    of the diagonal, zeros elsewhere); T B: zero outside the last row of each block, 1 on that
    block's own input; C_c = C T⁻¹ (checked by the caller)."""
    T = cf.T
    Tinv = np.linalg.inv(T)
    Ac = T @ A @ Tinv
    Bc = T @ B
    scale = max(1.0, np.abs(Ac).max())
    np.testing.assert_allclose(cf.A, Ac, atol=tol * scale)
    np.testing.assert_allclose(cf.B, Bc, atol=tol * max(1.0, np.abs(Bc).max()))
    nx = A.shape[0]
    assert sum(cf.indices) == nx
    start = 0
    last_rows = []
    for mu in cf.indices:
        for r in range(start, start + mu - 1):
            want = np.zeros(nx)
            want[r + 1] = 1.0
            np.testing.assert_allclose(Ac[r], want, atol=tol * scale, err_msg=f"shift row {r}")
        last_rows.append(start + mu - 1)
        start += mu
    others = np.setdiff1d(np.arange(nx), last_rows)
    assert np.abs(Bc[others]).max(initial=0.0) < tol * max(1.0, np.abs(B).max())
    # the last row of block k has a unit entry on input k (every input here has μ_k > 0)
    for k, r in enumerate(last_rows):
        assert abs(Bc[r, k] - 1.0) < tol
    # eigenvalues are preserved by the similarity
    assert_same_poles(np.linalg.eigvals(Ac), np.linalg.eigvals(A), rtol=1e-7)


def test_canonical_form_of_the_arm(robot, q_e):
    lin = linearize(robot, q_e)
    cf = controllability_form(lin.A, lin.B, lin.C)
    assert cf.indices == (2, 2, 2, 2, 2)
    assert_luenberger_structure(lin.A, lin.B, cf)
    np.testing.assert_allclose(cf.C, lin.C @ np.linalg.inv(cf.T), atol=1e-10)


def test_canonical_form_of_the_reduced_arm(robot, q_e):
    lin = linearize(robot, q_e, [2])
    cf = controllability_form(lin.A, lin.B, lin.C)
    assert cf.indices == (2, 2, 2, 2)
    assert_luenberger_structure(lin.A, lin.B, cf)
    np.testing.assert_allclose(cf.C, lin.C @ np.linalg.inv(cf.T), atol=1e-10)


def test_canonical_form_with_unequal_indices():
    """A chain of 4 states on input 1 and a single state on input 2 (μ = (4, 1)), seen through
    a random similarity so that no entry is trivially zero."""
    rng = np.random.default_rng(7)
    A0 = np.zeros((5, 5))
    A0[1, 0] = A0[2, 1] = A0[3, 2] = 1.0
    A0[:, 3] = [0.3, -0.2, 0.5, -1.0, 0.4]
    A0[4, 4] = -2.0
    B0 = np.zeros((5, 2))
    B0[0, 0] = 1.0
    B0[4, 1] = 1.0
    S = rng.normal(size=(5, 5)) + 3 * np.eye(5)
    A = S @ A0 @ np.linalg.inv(S)
    B = S @ B0
    C = rng.normal(size=(2, 5))
    cf = controllability_form(A, B, C)
    assert cf.indices == (4, 1)
    assert_luenberger_structure(A, B, cf, tol=1e-7)
    np.testing.assert_allclose(cf.C, C @ np.linalg.inv(cf.T), atol=1e-8)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_canonical_form_of_random_systems(seed):
    rng = np.random.default_rng(seed)
    nx, nu = 7, 3
    A = rng.normal(size=(nx, nx))
    B = rng.normal(size=(nx, nu))
    C = rng.normal(size=(2, nx))
    cf = controllability_form(A, B, C)
    assert cf.indices == (3, 2, 2)
    assert_luenberger_structure(A, B, cf, tol=1e-7)
    np.testing.assert_allclose(cf.C, C @ np.linalg.inv(cf.T), atol=1e-8)


def test_canonical_form_refuses_an_uncontrollable_pair():
    A = np.diag([-1.0, -2.0, -3.0])
    B = np.array([[1.0], [1.0], [0.0]])  # the third mode is not reached
    with pytest.raises(faultarm.DesignError, match="not controllable"):
        controllability_form(A, B, np.eye(3))


# -------------------------------------------------------------------- pole placement
def test_default_poles_are_placed(d0):
    assert_same_poles(np.linalg.eigvals(d0.lin.A - d0.lin.B @ d0.K), DEFAULT_CONTROLLER_POLES)
    assert_same_poles(np.linalg.eigvals(d0.lin.A - d0.L @ d0.lin.C), DEFAULT_OBSERVER_POLES)
    assert_same_poles(d0.closed_loop_eigenvalues(), DEFAULT_CONTROLLER_POLES)
    assert_same_poles(d0.observer_eigenvalues(), DEFAULT_OBSERVER_POLES)
    # K = [Kp, Kv] and the embedded (n, n) gains
    np.testing.assert_array_equal(d0.Kp(), d0.K[:, :5])
    np.testing.assert_array_equal(d0.Kv(), d0.K[:, 5:])


def test_observer_discretization_is_exact(d0):
    """Φ = e^{(A − LC) h}: its eigenvalues are e^{λ h} for the requested observer poles."""
    assert_same_poles(
        np.linalg.eigvals(d0.observer_phi), np.exp(np.asarray(DEFAULT_OBSERVER_POLES) * d0.dt)
    )


@pytest.mark.parametrize("seed", [11, 12])
def test_random_poles_are_placed(robot, q_e, seed):
    rng = np.random.default_rng(seed)
    pc = random_poles(rng, 10, 3.0, 30.0)
    po = random_poles(rng, 10, 40.0, 150.0)
    d = design(robot, q_e, controller_poles=pc, observer_poles=po)
    assert_same_poles(np.linalg.eigvals(d.lin.A - d.lin.B @ d.K), pc)
    assert_same_poles(np.linalg.eigvals(d.lin.A - d.L @ d.lin.C), po)


def test_poles_repeated_up_to_the_input_rank_are_placed(robot, q_e):
    pc = [-10.0] * 5 + [-11.0, -12.0, -13.0, -14.0, -15.0]
    d = design(robot, q_e, controller_poles=pc)
    assert_same_poles(d.closed_loop_eigenvalues(), pc, rtol=1e-5)


def test_locked_design_places_the_slowest_default_poles(robot, q_e):
    d = design(robot, q_e, locked=[2])
    assert_same_poles(d.closed_loop_eigenvalues(), DEFAULT_CONTROLLER_POLES[:8])
    assert_same_poles(d.observer_eigenvalues(), DEFAULT_OBSERVER_POLES[:8])
    # the locked joint has no gain and no equilibrium voltage
    assert np.all(d.Kp()[2] == 0) and np.all(d.Kp()[:, 2] == 0) and np.all(d.Kv()[2] == 0)
    assert d.lin.v_e[2] == 0.0


def test_observer_on_a_subset_of_sensors(robot, q_e):
    """Four sensors (joint 3 unmeasured) still observe the arm (gravity couples q3 to the
    others); the observer poles are placed with C restricted to the sensors."""
    d = design(robot, q_e, sensors=[0, 1, 3, 4])
    np.testing.assert_array_equal(d.sensors, [0, 1, 3, 4])
    assert d.L.shape == (10, 4)
    assert_same_poles(d.observer_eigenvalues(), DEFAULT_OBSERVER_POLES)
    Cs = d.lin.C[[0, 1, 3, 4]]
    assert_same_poles(np.linalg.eigvals(d.lin.A - d.L @ Cs), DEFAULT_OBSERVER_POLES)
    obs = d.observer_dict()
    assert np.all(obs["gamma_y"][:, 2] == 0.0)
    # observer_gain is the same placement on its own
    L, sens, p = observer_gain(d.lin, DEFAULT_OBSERVER_POLES, [4, 0, 3, 1])
    np.testing.assert_array_equal(sens, [0, 1, 3, 4])
    np.testing.assert_array_equal(L, d.L)
    assert_same_poles(p, DEFAULT_OBSERVER_POLES)


def test_observer_dict_is_the_discretized_observer_on_n_vectors(robot, q_e):
    """z⁺ = Φ z + Γv ṽ + Γy ỹ with n-vectors equals Φ z + Γ [ṽ_free; ỹ_sensors]; c z and d z
    are the position and velocity estimates; observer_state(q, q̇) is the z they read back."""
    d = design(robot, q_e, locked=[2], sensors=[0, 1, 4])
    obs = d.observer_dict()
    rng = np.random.default_rng(5)
    z = rng.normal(size=8)
    v = rng.normal(size=5)
    y = rng.normal(size=5)
    free, sens = [0, 1, 3, 4], [0, 1, 4]
    want = d.observer_phi @ z + d.observer_gamma @ np.concatenate([v[free], y[sens]])
    got = obs["phi"] @ z + obs["gamma_v"] @ v + obs["gamma_y"] @ y
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14)
    q = q_e + rng.normal(scale=0.1, size=5)
    qd = rng.normal(size=5)
    z0 = d.observer_state(q, qd)
    np.testing.assert_allclose((obs["c"] @ z0)[free], (q - q_e)[free], atol=1e-15)
    np.testing.assert_allclose((obs["d"] @ z0)[free], qd[free], atol=1e-15)
    assert (obs["c"] @ z0)[2] == 0.0 and (obs["d"] @ z0)[2] == 0.0
    ctrl = d.controller_dict()
    np.testing.assert_array_equal(ctrl["kp"][np.ix_(free, free)], d.K[:, :4])
    np.testing.assert_array_equal(ctrl["kv"][np.ix_(free, free)], d.K[:, 4:])
    assert ctrl["position_from_estimate"] == [False] * 5


def test_zoh_is_the_exact_discretization():
    """Double integrator: Φ = [[1, h], [0, 1]], Γ = [h²/2, h]; a stable scalar: Φ = e^{f h},
    Γ = (e^{f h} - 1) g / f."""
    h = 0.01
    phi, gamma = zoh(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), h)
    np.testing.assert_allclose(phi, [[1.0, h], [0.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(gamma, [[h * h / 2], [h]], rtol=1e-12)
    f, g = -3.0, 2.0
    phi, gamma = zoh(np.array([[f]]), np.array([[g]]), h)
    assert phi[0, 0] == pytest.approx(np.exp(f * h), rel=1e-14)
    assert gamma[0, 0] == pytest.approx((np.exp(f * h) - 1) * g / f, rel=1e-12)


def test_rk4_amplification_is_one_rk4_step():
    """|R(hλ)| is the factor by which one RK4 step of x' = λx multiplies x; the real stability
    bound is hλ ≈ -2.785."""
    for z in (-0.5, -2.0 + 1.0j, -2.7, -3.0, 0.1j):
        lam, h, x = complex(z), 1.0, 1.0
        k1 = lam * x
        k2 = lam * (x + h / 2 * k1)
        k3 = lam * (x + h / 2 * k2)
        k4 = lam * (x + h * k3)
        step = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        assert rk4_amplification(np.array([z]))[0] == pytest.approx(abs(step), rel=1e-14)
    assert rk4_amplification(np.array([-2.78]))[0] < 1.0 < rk4_amplification(np.array([-2.79]))[0]


def test_settling_time_of_first_order_steps():
    """q = q_f (1 - e^{-t/τ}) stays within 2 % of its step from t = τ ln 50; a joint that does
    not move is held to the band of the largest step; no settling gives inf."""
    t = np.linspace(0.0, 10.0, 100001)
    tau = np.array([1.0, 0.5, 1.0])
    q_f = np.array([1.0, -2.0, 0.0])
    q = q_f * (1 - np.exp(-t[:, None] / tau))
    q[:, 2] = 0.01 * np.exp(-t)  # no step of its own: within 2 % of the largest (0.04) from 0
    ts = settling_time(t, q, q_f)
    assert ts == pytest.approx(np.log(50.0), abs=2 * (t[1] - t[0]))
    assert settling_time(t, q[:, :1], q_f[:1], tol=0.05) == pytest.approx(
        np.log(20.0), abs=2 * (t[1] - t[0])
    )
    assert settling_time(t[:1000], q[:1000], q_f) == float("inf")


def test_design_summary_is_the_design_in_plain_lists(d0):
    s = design_summary(d0)
    assert s["Kp"] == d0.Kp().tolist() and s["Kv"] == d0.Kv().tolist()
    assert s["L"] == d0.L.tolist() and s["dt_s"] == d0.dt
    assert s["controller_poles"] == list(DEFAULT_CONTROLLER_POLES)
    assert s["observer_poles"] == list(DEFAULT_OBSERVER_POLES)


def test_place_raises_for_poles_beyond_the_input_rank():
    """A single input places a pole once: asking it twice raises before python-control."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    K = place(A, B, [-1.0, -2.0])
    assert_same_poles(np.linalg.eigvals(A - B @ K), [-1.0, -2.0])
    with pytest.raises(faultarm.DesignError, match="repeated 2 times"):
        place(A, B, [-1.0, -1.0])


def test_importing_design_does_not_import_python_control():
    """python-control takes 1-2 s to import: it is loaded by the first design, not by import."""
    code = (
        "import sys, faultarm.design, faultarm.kinematics; "
        "print('control' in sys.modules, 'scipy.optimize' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


# -------------------------------------------------------------------- refused designs
def _others(k):
    return [-float(i) for i in range(2, 2 + k)]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(controller_poles=[-5.0] * 6 + [-6.0, -7.0, -8.0, -9.0]), "repeated 6 times"),
        (dict(observer_poles=[-50.0] * 6 + [-60.0, -70.0, -80.0, -90.0]), "repeated 6 times"),
        (dict(controller_poles=[0.5, *_others(9)]), "negative real part"),
        (dict(controller_poles=[0.0, *_others(9)]), "negative real part"),
        (dict(observer_poles=[-1.0 + 0.0j, 3.0, *_others(8)]), "negative real part"),
        (dict(controller_poles=_others(9)), "10 poles are needed"),
        (dict(observer_poles=_others(11)), "10 poles are needed"),
        (dict(dt=0.1), "too large"),
        (dict(dt=0.0), "dt"),
        (dict(dt=-1e-4), "dt"),
        (dict(dt=float("nan")), "dt"),
        (dict(sensors=[]), "not observable"),
        (dict(sensors=[0, 1, 2, 3]), "not observable"),  # joint 5 is decoupled at q_e
        (dict(controller_poles=[-7.0 + 1.0j, *_others(9)]), "conjugate"),
        (dict(controller_poles=[float("nan"), *_others(9)]), "finite"),
        (dict(locked=[0, 1, 2, 3, 4]), "every joint is locked"),
        (dict(locked=[7]), "does not exist"),
    ],
    ids=[
        "repeated_ctrl",
        "repeated_obs",
        "positive",
        "zero",
        "positive_obs",
        "too_few",
        "too_many",
        "dt_rk4_unstable",
        "dt_zero",
        "dt_negative",
        "dt_nan",
        "no_sensor",
        "sensor_5_missing",
        "no_conjugate",
        "nan_pole",
        "all_locked",
        "locked_7",
    ],
)
def test_impossible_designs_raise_design_error(robot, q_e, kwargs, match):
    with pytest.raises(faultarm.DesignError, match=match):
        design(robot, q_e, **kwargs)


def test_rk4_bound_is_the_observer_pole(robot, q_e):
    """dt = 0.1 s refuses the fastest default observer pole (|R(h λ)| > 1) and says which dt
    would do; that dt is accepted, and so is dt = 0.1 s with slow enough observer poles."""
    fastest = min(DEFAULT_OBSERVER_POLES)
    with pytest.raises(faultarm.DesignError, match=rf"observer pole {fastest:g}") as err:
        design(robot, q_e, dt=0.1)
    bound = float(str(err.value).rsplit("below", 1)[1].split()[0])
    assert bound < 2.79 / abs(fastest)
    d = design(robot, q_e, dt=0.99 * bound)
    assert d.dt == 0.99 * bound
    assert rk4_amplification(d.observer_eigenvalues() * d.dt).max() <= 1.0
    assert rk4_amplification(d.closed_loop_eigenvalues() * d.dt).max() <= 1.0
    assert rk4_amplification(np.array([fastest * 1.02 * bound])).max() > 1.0  # just beyond
    slow = [-(16.5 + i) for i in range(10)]  # h λ in [-2.55, -1.65]: |R| < 1 at dt = 0.1 s
    d = design(robot, q_e, dt=0.1, observer_poles=slow)
    assert d.dt == 0.1
    assert_same_poles(d.observer_eigenvalues(), slow)
    assert rk4_amplification(d.observer_eigenvalues() * 0.1).max() < 1.0
    assert_same_poles(np.linalg.eigvals(d.observer_phi), np.exp(np.asarray(slow) * 0.1))


def test_design_error_is_a_value_error():
    assert issubclass(faultarm.DesignError, ValueError)


# ------------------------------------------------------------------ controllability, soundly


def _with_rotor_inertia(robot, value):
    d = robot.to_dict()
    for jt in d["joints"]:
        jt["motor"]["rotor_inertia"] = value
    return faultarm.Robot.from_dict(d)


@pytest.mark.parametrize("rotor_inertia", [1e-6, 1e-9])
def test_a_stiff_arm_is_designed(robot, q_e, rotor_inertia):
    """With tiny rotor inertias the controllability matrix's columns span 16 orders of
    magnitude (its rank reads 5 < 10); the staircase test sees a controllable pair, and the
    poles are placed."""
    stiff = _with_rotor_inertia(robot, rotor_inertia)
    lin = linearize(stiff, q_e)
    krylov = np.hstack([np.linalg.matrix_power(lin.A, k) @ lin.B for k in range(10)])
    assert np.linalg.matrix_rank(krylov) < 10  # the old test's verdict
    d = design(stiff, q_e)
    assert_same_poles(d.closed_loop_eigenvalues(), DEFAULT_CONTROLLER_POLES)
    assert_same_poles(d.observer_eigenvalues(), DEFAULT_OBSERVER_POLES)


def _scaled(A, B, s):
    """The pair in other units: states x' = S x, S = diag(s)."""
    return A * (s[:, None] / s[None, :]), B * s[:, None]


@pytest.mark.parametrize("scale", [1e6, 1e-6])
@pytest.mark.parametrize("rotor_inertia", [None, 1e-6])
def test_a_badly_scaled_arm_is_controllable(robot, q_e, scale, rotor_inertia):
    arm = robot if rotor_inertia is None else _with_rotor_inertia(robot, rotor_inertia)
    lin = linearize(arm, q_e)
    s = np.ones(10)
    s[[0, 3, 6, 9]] = scale
    A, B = _scaled(lin.A, lin.B, s)
    c = controllability(A, B)
    assert c.controllable and c.dimension == 10 and c.uncontrollable_eigenvalues.size == 0


def test_an_uncontrollable_pair_is_refused_scaled_or_not():
    """Two identical modes driven by one input, and a random 8-state pair whose last two
    states no input reaches, also after an ill-conditioned change of units."""
    c = controllability(np.diag([-1.0, -1.0]), np.array([[1.0], [1.0]]))
    assert c.dimension == 1 and np.allclose(c.uncontrollable_eigenvalues, [-1.0])
    rng = np.random.default_rng(3)
    A = rng.normal(size=(8, 8))
    B = rng.normal(size=(8, 2))
    A[6:, :6] = 0.0
    B[6:] = 0.0
    hidden = np.sort_complex(np.linalg.eigvals(A[6:, 6:]))
    for s in (np.ones(8), 10.0 ** np.array([6, 0, -6, 0, 6, 0, 3, -3])):
        c = controllability(*_scaled(A, B, s))
        assert c.dimension == 6, s
        assert np.allclose(np.sort_complex(c.uncontrollable_eigenvalues), hidden)


def test_an_arm_whose_joint_no_sensor_sees_is_refused_with_the_mode(robot, q_e):
    """Joint 5 is decoupled at q_e: without its encoder, its angle cannot be seen (its
    velocity can, through joint 1's friction coupling)."""
    with pytest.raises(faultarm.DesignError) as e:
        design(robot, q_e, sensors=[0, 1, 2, 3])
    msg = str(e.value)
    assert "\n" not in msg
    assert msg.startswith("(A, C) is not observable with sensors on joints [1, 2, 3, 4]: ")
    assert "sees 9 of 10 states; the modes at 0 (1/s) cannot be seen" in msg


def test_the_uncontrollable_message_names_the_modes():
    from faultarm.design.controllability import uncontrollable_message

    c = controllability(np.diag([-1.0, -2.0, -3.0]), np.array([[1.0], [1.0], [0.0]]))
    assert uncontrollable_message(c) == (
        "(A, B) is not controllable: the staircase form reaches 2 of 3 states; the modes at "
        "-3 (1/s) cannot be moved"
    )


def test_designs_from_several_threads_leave_the_warning_filters_as_they_were(paper5):
    import threading
    import warnings

    q_e = paper5.configurations["operating_point"]
    before = list(warnings.filters)
    gains, errors = [], []

    def work():
        try:
            for _ in range(3):
                gains.append(design(paper5, q_e).K)
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert warnings.filters == before
    assert all(np.array_equal(k, gains[0]) for k in gains) and len(gains) == 18
