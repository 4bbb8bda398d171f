"""Controller and observer design at an operating point (sections 3.2 and 3.3 of the paper).

* :func:`linearize`: the 2n-state model of eq. 3 linearized at the equilibrium E = (x_e, v_e),
  eq. 5, from the analytic derivatives of the dynamics. At rest the Coriolis term and its
  derivatives vanish and τ_e = g(q_e), so with M = H(q_e) + Ia N² and D = N² Fv:

  A = [[0, I], [−M⁻¹ ∂g/∂q, −M⁻¹ D]],  B = [[0], [M⁻¹ N Kc K]],  C = [I, 0].

  With joints locked, the same on the free joints only (the reduced arm).
* :func:`controllability_form`: Luenberger's controllability canonical form and T_c.
* :func:`design`: state feedback v = v_e − Kv x̃2 − Kp x̃1 by pole placement, and the full-order
  Luenberger observer gain L by pole placement on the dual pair, both with python-control,
  and the observer's exact (zero-order-hold) discretization at the simulation step.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg

from faultarm.errors import DesignError
from faultarm.robot import Robot

#: Default closed-loop poles (1/s) of the state feedback: ten distinct real poles from −7 to
#: −16. They settle the paper's motion from the home configuration to the operating point of
#: paper5 in about 0.69 s (2 % band; the paper: "about 0.75 s"), with the amplifiers of joints
#: 1-3 at their 10 V limit during less than 0.5 % of the motion.
DEFAULT_CONTROLLER_POLES = (-7.0, -8.0, -9.0, -10.0, -11.0, -12.0, -13.0, -14.0, -15.0, -16.0)
#: Default observer poles (1/s): five times faster than the controller's.
DEFAULT_OBSERVER_POLES = tuple(5.0 * p for p in DEFAULT_CONTROLLER_POLES)


@dataclass(frozen=True)
class Linearization:
    """The linear model (eq. 5) of the free joints at an equilibrium.

    Attributes
    ----------
    A : (2m, 2m), B : (2m, m), C : (m, 2m) for the m free joints, states x̃ = (q̃_f, q̃̇_f).
    q_e : (n,) equilibrium configuration (rad), all joints.
    v_e : (n,) equilibrium voltages (V), zero on locked joints.
    free : (m,) indices (0-based) of the free joints.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    q_e: np.ndarray
    v_e: np.ndarray
    free: np.ndarray

    @property
    def n_free(self) -> int:
        return len(self.free)

    def state_space(self) -> control.StateSpace:
        """The same model as a python-control ``StateSpace``."""
        return control.ss(self.A, self.B, self.C, np.zeros((self.C.shape[0], self.B.shape[1])))


def _free_indices(n: int, locked: Iterable[int] | None) -> np.ndarray:
    lk = set() if locked is None else {int(j) for j in locked}
    for j in lk:
        if not 0 <= j < n:
            raise DesignError(f"locked joint {j + 1} does not exist on a {n}-joint arm")
    free = np.array([i for i in range(n) if i not in lk], dtype=int)
    if free.size == 0:
        raise DesignError("every joint is locked: nothing left to control")
    return free


def linearize(robot: Robot, q_e, locked: Iterable[int] | None = None) -> Linearization:
    """Linearize the motorised model at rest at ``q_e`` (rad), joints in ``locked`` (0-based) held.

    Returns the analytic A, B, C of eq. 5 on the free joints (see the module docstring).
    """
    q_e = np.asarray(q_e, dtype=float)
    free = _free_indices(robot.n, locked)
    M = robot.motor_mass_matrix(q_e)[np.ix_(free, free)]
    dg = robot.gravity_jacobian(q_e)[np.ix_(free, free)]
    D = np.diag(robot.motors.damping[free])
    Bv = np.diag(robot.motors.torque_per_volt[free])
    Minv = np.linalg.inv(M)
    m = len(free)
    A = np.block([[np.zeros((m, m)), np.eye(m)], [-Minv @ dg, -Minv @ D]])
    B = np.vstack([np.zeros((m, m)), Minv @ Bv])
    C = np.hstack([np.eye(m), np.zeros((m, m))])
    v_e = robot.equilibrium_voltage(q_e)
    v_e[np.setdiff1d(np.arange(robot.n), free)] = 0.0
    return Linearization(A=A, B=B, C=C, q_e=q_e, v_e=v_e, free=free)


@dataclass(frozen=True)
class CanonicalForm:
    """Luenberger controllability canonical form: A_c = T A T⁻¹, B_c = T B, C_c = C T⁻¹.

    ``indices`` are the controllability indices μ_i (one block of size μ_i per input); in
    block i every row but the last is a shift (a unit vector), and B_c is zero outside the
    last row of each block.
    """

    T: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    indices: tuple[int, ...]


def controllability_form(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, tol: float = 1e-10
) -> CanonicalForm:
    """Luenberger's controllability canonical form of (A, B) and its transformation T_c.

    Raises
    ------
    DesignError
        if (A, B) is not controllable.
    """
    nx, nu = B.shape
    # Luenberger's column selection: b1, b2, ..., A b1, A b2, ... keeping independent ones
    chosen: list[tuple[int, int]] = []
    cols: list[np.ndarray] = []
    blocked = [False] * nu
    power = 0
    Ak_B = B.copy()
    while len(cols) < nx and power <= nx:
        for i in range(nu):
            if blocked[i]:
                continue
            cand = np.column_stack([*cols, Ak_B[:, i]])
            if np.linalg.matrix_rank(cand, tol=tol * max(1.0, np.abs(cand).max())) > len(cols):
                cols.append(Ak_B[:, i])
                chosen.append((i, power))
            else:
                blocked[i] = True
            if len(cols) == nx:
                break
        Ak_B = A @ Ak_B
        power += 1
    if len(cols) < nx:
        raise DesignError(
            f"(A, B) is not controllable: the controllability matrix has rank {len(cols)} < {nx}"
        )
    mu = [sum(1 for (i, _) in chosen if i == k) for k in range(nu)]
    # reorder: block per input, powers ascending
    P = np.column_stack(
        [np.linalg.matrix_power(A, p) @ B[:, i] for i in range(nu) for p in range(mu[i])]
    )
    Pinv = np.linalg.inv(P)
    rows = []
    sigma = 0
    for i in range(nu):
        if mu[i] == 0:
            continue
        sigma += mu[i]
        qi = Pinv[sigma - 1]
        for p in range(mu[i]):
            rows.append(qi @ np.linalg.matrix_power(A, p))
    T = np.array(rows)
    Tinv = np.linalg.inv(T)
    return CanonicalForm(
        T=T, A=T @ A @ Tinv, B=T @ B, C=C @ Tinv, indices=tuple(m for m in mu if m)
    )


def _check_poles(poles: Sequence[complex], count: int, what: str, rank: int) -> np.ndarray:
    p = np.asarray(poles, dtype=complex)
    if p.shape != (count,):
        raise DesignError(f"{what}: {count} poles are needed, got {p.size}")
    if not np.all(np.isfinite(p)):
        raise DesignError(f"{what}: poles must be finite")
    if np.any(p.real >= 0):
        raise DesignError(f"{what}: every pole must have a negative real part, got {p}")
    for val in np.unique(p):
        mult = int(np.sum(np.isclose(p, val)))
        if mult > rank:
            raise DesignError(
                f"{what}: pole {val.real:g}{val.imag:+g}j is repeated {mult} times, more than the "
                f"input rank {rank} allows"
            )
    for val in p:
        if val.imag != 0 and not np.any(np.isclose(p, np.conj(val))):
            raise DesignError(f"{what}: complex pole {val} needs its conjugate")
    return p


def rk4_amplification(z: np.ndarray) -> np.ndarray:
    """|R(z)| of the classical RK4 method, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24."""
    return np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)


def place(
    A: np.ndarray, B: np.ndarray, poles: Sequence[complex], what: str = "controller"
) -> np.ndarray:
    """Gain K with eig(A − B K) = poles (python-control ``place``); clear errors otherwise.

    python-control's ``place`` (scipy's YT method) may warn that its robustness iteration did
    not converge; the poles are placed all the same, so the warning is silenced and the
    eigenvalues are checked instead.
    """
    p = _check_poles(poles, A.shape[0], what, np.linalg.matrix_rank(B))
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Convergence was not reached")
            K = np.asarray(control.place(A, B, p))
    except ValueError as e:
        raise DesignError(f"{what}: pole placement failed: {e}") from None
    got = np.sort_complex(np.linalg.eigvals(A - B @ K))
    want = np.sort_complex(p)
    if not np.allclose(got, want, rtol=1e-6, atol=1e-8 * max(1.0, np.abs(want).max())):
        raise DesignError(f"{what}: pole placement missed the poles: asked {want}, got {got}")
    return K


def zoh(F: np.ndarray, G: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretization of ż = F z + G u with u held over dt: (Φ, Γ)."""
    nx, nu = G.shape
    aug = np.zeros((nx + nu, nx + nu))
    aug[:nx, :nx] = F
    aug[:nx, nx:] = G
    E = scipy.linalg.expm(aug * dt)
    return E[:nx, :nx], E[:nx, nx:]


@dataclass(frozen=True)
class Design:
    """A controller and observer designed at one equilibrium, for the free joints.

    Attributes
    ----------
    lin : the linearization.
    K : (m, 2m) state-feedback gain, K = [Kp, Kv] on the free joints.
    L : (2m, p) observer gain for the p sensors used.
    controller_poles, observer_poles : the requested poles.
    sensors : (p,) joints (0-based) whose measurements the observer uses.
    dt : the step of the observer's discretization (s).
    """

    lin: Linearization
    K: np.ndarray
    L: np.ndarray
    controller_poles: np.ndarray
    observer_poles: np.ndarray
    sensors: np.ndarray
    dt: float
    observer_phi: np.ndarray = field(repr=False)
    observer_gamma: np.ndarray = field(repr=False)

    @property
    def n(self) -> int:
        return len(self.lin.q_e)

    def Kp(self) -> np.ndarray:
        """(n, n) position gain on all joints (zero rows and columns for locked joints)."""
        return self._embed(self.K[:, : self.lin.n_free])

    def Kv(self) -> np.ndarray:
        """(n, n) velocity gain on all joints (zero rows and columns for locked joints)."""
        return self._embed(self.K[:, self.lin.n_free :])

    def _embed(self, k: np.ndarray) -> np.ndarray:
        out = np.zeros((self.n, self.n))
        out[np.ix_(self.lin.free, self.lin.free)] = k
        return out

    def closed_loop_eigenvalues(self) -> np.ndarray:
        """eig(A − B K) of the free joints (1/s)."""
        return np.linalg.eigvals(self.lin.A - self.lin.B @ self.K)

    def observer_eigenvalues(self) -> np.ndarray:
        """eig(A − L C) of the free joints, with C on the sensors used (1/s)."""
        Cs = self.lin.C[np.searchsorted(self.lin.free, self.sensors)]
        return np.linalg.eigvals(self.lin.A - self.L @ Cs)

    def controller_dict(self, position_from_estimate: Sequence[bool] | None = None) -> dict:
        """The controller as the Rust core takes it (all n joints)."""
        pfe = [False] * self.n if position_from_estimate is None else list(position_from_estimate)
        return {
            "q_ref": self.lin.q_e.copy(),
            "v_e": self.lin.v_e.copy(),
            "kp": self.Kp(),
            "kv": self.Kv(),
            "position_from_estimate": [bool(x) for x in pfe],
        }

    def observer_dict(self) -> dict:
        """The observer as the Rust core takes it: z⁺ = Φ z + Γv ṽ + Γy ỹ, on n-vectors."""
        n, free, m = self.n, self.lin.free, self.lin.n_free
        gv = np.zeros((2 * m, n))
        gy = np.zeros((2 * m, n))
        gv[:, free] = self.observer_gamma[:, :m]
        gy[:, self.sensors] = self.observer_gamma[:, m:]
        c = np.zeros((n, 2 * m))
        d = np.zeros((n, 2 * m))
        c[free, np.arange(m)] = 1.0
        d[free, m + np.arange(m)] = 1.0
        return {
            "phi": self.observer_phi,
            "gamma_v": gv,
            "gamma_y": gy,
            "c": c,
            "d": d,
            "q_e": self.lin.q_e.copy(),
            "v_e": self.lin.v_e.copy(),
        }

    def observer_state(self, q, qd) -> np.ndarray:
        """Observer state z (2m,) that estimates the full state (q, qd) exactly."""
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        f = self.lin.free
        return np.concatenate([q[f] - self.lin.q_e[f], qd[f]])


def design(
    robot: Robot,
    q_e,
    *,
    dt: float = 1e-4,
    controller_poles: Sequence[complex] = DEFAULT_CONTROLLER_POLES,
    observer_poles: Sequence[complex] = DEFAULT_OBSERVER_POLES,
    locked: Iterable[int] | None = None,
    sensors: Iterable[int] | None = None,
) -> Design:
    """Pole-placement controller and Luenberger observer at the equilibrium ``q_e``.

    Parameters
    ----------
    robot : the arm.
    q_e : (n,) operating point (rad).
    dt : simulation step (s); the observer is discretized exactly at this step and the
        design is refused if an RK4 step of the closed loop would be unstable.
    controller_poles, observer_poles : 2m poles each (1/s), m the number of free joints.
        With fewer free joints, the slowest 2m of the defaults are used.
    locked : joints (0-based) held by brakes; the design is for the reduced arm.
    sensors : joints (0-based) whose measurements the observer uses (default: every free
        joint); the pair (A, C_sensors) must be observable.

    Raises
    ------
    DesignError
        uncontrollable or unobservable pair, bad or repeated poles, unstable step.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise DesignError(f"dt: must be a positive step size (s), got {dt}")
    lin = linearize(robot, q_e, locked)
    m = lin.n_free
    if len(controller_poles) != 2 * m and controller_poles is DEFAULT_CONTROLLER_POLES:
        controller_poles = DEFAULT_CONTROLLER_POLES[: 2 * m]
    if len(observer_poles) != 2 * m and observer_poles is DEFAULT_OBSERVER_POLES:
        observer_poles = DEFAULT_OBSERVER_POLES[: 2 * m]
    ctrb_rank = np.linalg.matrix_rank(control.ctrb(lin.A, lin.B))
    if ctrb_rank < 2 * m:
        raise DesignError(f"(A, B) is not controllable: rank {ctrb_rank} < {2 * m}")
    K = place(lin.A, lin.B, controller_poles, "controller")
    sens = lin.free if sensors is None else np.array(sorted({int(s) for s in sensors}), dtype=int)
    if not np.all(np.isin(sens, lin.free)):
        raise DesignError("sensors: every sensor must belong to a free joint")
    rows = np.searchsorted(lin.free, sens)
    Cs = lin.C[rows]
    obsv_rank = np.linalg.matrix_rank(control.obsv(lin.A, Cs))
    if obsv_rank < 2 * m:
        raise DesignError(
            f"(A, C) is not observable with sensors on joints {[int(s) + 1 for s in sens]}: "
            f"rank {obsv_rank} < {2 * m}"
        )
    p_obs = _check_poles(observer_poles, 2 * m, "observer", len(sens))
    L = place(lin.A.T, Cs.T, p_obs, "observer").T
    for what, eig in (
        ("controller", np.linalg.eigvals(lin.A - lin.B @ K)),
        ("observer", np.linalg.eigvals(lin.A - L @ Cs)),
    ):
        amp = rk4_amplification(eig * dt)
        if np.any(amp > 1.0):
            worst = eig[np.argmax(amp)]
            raise DesignError(
                f"dt = {dt:g} s is too large for the {what} pole {worst:.4g}: an RK4 step would be "
                f"unstable (|R(h λ)| = {amp.max():.3f} > 1); reduce dt below {2.78 / abs(worst):.3g} s"
            )
    F = lin.A - L @ Cs
    G = np.hstack([lin.B, L])
    phi, gamma = zoh(F, G, dt)
    return Design(
        lin=lin,
        K=K,
        L=L,
        controller_poles=np.asarray(controller_poles, dtype=complex),
        observer_poles=p_obs,
        sensors=sens,
        dt=float(dt),
        observer_phi=phi,
        observer_gamma=gamma,
    )


def settling_time(t: np.ndarray, q: np.ndarray, q_final: np.ndarray, tol: float = 0.02) -> float:
    """First time after which every joint stays within ``tol`` (2 % by default) of its own step;
    a joint whose step is below ``tol`` of the largest one is held to ``tol`` of the largest."""
    err = np.abs(q - q_final)
    step = np.abs(q[0] - q_final)
    # a joint with (almost) no step of its own is held to the band of the largest step
    band = tol * np.where(step > tol * step.max(), step, step.max())
    inside = np.all(err <= band, axis=1)
    if not inside[-1]:
        return float("inf")
    outside = np.flatnonzero(~inside)
    return float(t[outside[-1] + 1]) if outside.size else float(t[0])


def design_summary(d: Design) -> Mapping[str, object]:
    """Gains and poles as plain lists (for reports and summary.json)."""
    return {
        "Kp": d.Kp().tolist(),
        "Kv": d.Kv().tolist(),
        "L": d.L.tolist(),
        "controller_poles": [complex(p).real for p in d.controller_poles],
        "observer_poles": [complex(p).real for p in d.observer_poles],
        "dt_s": d.dt,
    }
