"""The paper's operating point (section 3.1) and its section-4 case, joint 3 locked at 0: the
formula as printed, reproduced literally, against the position-priority configuration.

:class:`OperatingPoint` is the equilibrium E = (y_e, x_e, v_e) of any task;
:func:`paper_operating_point` builds the paper's from ``robot.configurations["operating_point"]``
and records why the paper's stated P does not match its own q_e (see ``docs/kinematics.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from faultarm.kinematics.geometry import (
    DEG,
    _deg,
    _violation_text,
    _wrapf,
    arm_geometry,
    limit_violations,
)
from faultarm.kinematics.ik import solve_or_raise
from faultarm.kinematics.locked import locked_configuration
from faultarm.kinematics.solution import DEFAULT_TOL, IKSolution, _finish
from faultarm.kinematics.task import _check_position, _finite_scalar, _Task
from faultarm.robot import Robot

#: The paper's stated operating-point position (section 3.1), m.
PAPER_STATED_POSITION = np.array([0.30, 0.0, 0.80])
#: The paper's pitch q234 and yaw q5 at the operating point (section 3.1), rad.
PAPER_PITCH = 10.0 * DEG
PAPER_YAW = 0.0


@dataclass(frozen=True)
class OperatingPoint:
    """An operating point E = (y_e, x_e, v_e) of the paper's section 3.

    Attributes
    ----------
    position : ndarray, shape (3,)
        Task position (m).
    pitch, yaw : float
        Task pitch and yaw (rad).
    q_e : ndarray, shape (n,)
        Joint angles from the inverse kinematics (rad); y_e = q_e.
    x_e : ndarray, shape (2n,)
        Equilibrium state (q_e, 0).
    v_e : ndarray, shape (n,)
        Equilibrium voltages (V), ``robot.equilibrium_voltage(q_e)`` = (N Kc K)⁻¹ g(q_e).
    within_limits : bool
        q_e inside the workspace of eq. 6.
    limit_report : str
        "within the limits" or the violated joints and bounds.
    ik : IKSolution
        The solve that gave q_e.
    notes : tuple of str
        Remarks (for the paper's point: the inconsistency of its stated P).
    reference_q : ndarray, shape (n,) or None
        The paper's q_e (rad) when built by :func:`paper_operating_point`.
    stated_position : ndarray, shape (3,) or None
        The paper's stated P (m).
    stated_position_distance : float or None
        ``|P_stated - P(q_e)|`` (m).
    stated_position_q1 : float or None
        atan2(Py, Px) of the stated P (rad): what the paper's q1 formula gives for it.
    """

    position: np.ndarray
    pitch: float
    yaw: float
    q_e: np.ndarray
    x_e: np.ndarray
    v_e: np.ndarray
    within_limits: bool
    limit_report: str
    ik: IKSolution
    notes: tuple[str, ...] = ()
    reference_q: np.ndarray | None = None
    stated_position: np.ndarray | None = None
    stated_position_distance: float | None = None
    stated_position_q1: float | None = None

    @property
    def y_e(self) -> np.ndarray:
        """Output at equilibrium (q_e; only positions are measured)."""
        return self.q_e.copy()

    @classmethod
    def from_task(
        cls,
        robot: Robot,
        position,
        pitch: float | None = None,
        yaw: float | None = None,
        *,
        branch: int | str = 1,
        **kwargs,
    ) -> OperatingPoint:
        """Solve the task by :func:`solve_or_raise` and build the equilibrium.

        Raises
        ------
        IKError
            When the task is unreachable or violates the limits.
        """
        sol = solve_or_raise(robot, position, pitch, yaw, branch=branch, **kwargs)
        q = sol.q.copy()
        viol = limit_violations(robot, q)
        return cls(
            position=np.asarray(position, dtype=float).copy(),
            pitch=float(pitch) if pitch is not None else float("nan"),
            yaw=float(yaw) if yaw is not None else float("nan"),
            q_e=q,
            x_e=np.concatenate([q, np.zeros(robot.n)]),
            v_e=robot.equilibrium_voltage(q),
            within_limits=not viol,
            limit_report="within the limits (eq. 6)" if not viol else _violation_text(viol),
            ik=sol,
        )


def paper_operating_point(robot: Robot) -> OperatingPoint:
    """The paper's operating point (section 3.1), with q_e as the truth.

    q_e is ``robot.configurations["operating_point"]`` (for paper5 the paper's
    (60°, -4°, 45°, -31°, 0°)); the task is (P(q_e), 10°, 0°), solved by the closed form
    (branch +1), which gives q_e back. The paper's stated P = (0.30, 0, 0.80) m is inconsistent
    with its own q1 = 60°: atan2(0, 0.30) = 0°, outside its 0 < q1 < 180°; the distance from
    the stated P to P(q_e) is in ``stated_position_distance`` and the notes.

    Raises
    ------
    ValueError
        When the robot has no ``operating_point`` configuration.
    """
    if "operating_point" not in robot.configurations:
        raise ValueError(f"robot: {robot.name} has no 'operating_point' configuration")
    q_ref = np.asarray(robot.configurations["operating_point"], dtype=float)
    P = robot.position(q_ref)
    op = OperatingPoint.from_task(robot, P, PAPER_PITCH, PAPER_YAW)
    dist = float(np.linalg.norm(PAPER_STATED_POSITION - P))
    q1_stated = math.atan2(PAPER_STATED_POSITION[1], PAPER_STATED_POSITION[0])
    dq = float(np.abs(op.q_e - q_ref).max())
    ref_pitch = float(q_ref[1:4].sum())
    notes = [
        f"q_e = ({', '.join(f'{v:.4f}' for v in np.degrees(op.q_e))}) deg solves the task "
        f"(P(q_e), {_deg(PAPER_PITCH)}, {_deg(PAPER_YAW)}); max |q_e - q_paper| = {dq:.3e} rad",
        f"P(q_e) = ({P[0]:.6f}, {P[1]:.6f}, {P[2]:.6f}) m",
        f"the paper states P = (0.30, 0, 0.80) m, {dist:.6f} m away from P(q_e): with Py = 0 "
        f"its formula q1 = atan(Py/Px) gives {math.degrees(q1_stated):.1f}°, not 60°, and 0° "
        "is outside its own 0 < q1 < 180°; Px and Pz agree with P(q_e), Py does not",
    ]
    if abs(_wrapf(ref_pitch - PAPER_PITCH)) > 1e-9:
        notes.append(f"the reference q_e has pitch {_deg(ref_pitch)}, not 10°")
    return replace(
        op,
        notes=tuple(notes),
        reference_q=q_ref.copy(),
        stated_position=PAPER_STATED_POSITION.copy(),
        stated_position_distance=dist,
        stated_position_q1=q1_stated,
    )


def paper_formula_locked_q3(
    robot: Robot,
    position,
    pitch: float,
    yaw: float = 0.0,
    *,
    q1: float | None = None,
    tol: float = DEFAULT_TOL,
) -> IKSolution:
    """The paper's section-4 closed form for joint 3 locked at 0, reproduced literally.

    ``q1 = atan2(Py, Px)``, ``S2 = B2 / (D3 + D4)``, ``C2 = B4 / B3`` with
    ``B2 = Pz - R1 + R5 cos(q24)``, ``B3 = (D3 + D4) cos(q1)``,
    ``B4 = Px - R5 cos(q1) sin(q24)``; ``q2 = atan2(S2, C2)``, ``q3 = 0``, ``q4 = q24 - q2``,
    ``q5 = yaw``. The pitch is kept by construction; sin and cos of q2 come from two separate
    equations that agree only when the target is reachable with q3 = 0 and that pitch
    (``details["S2^2+C2^2"]`` is 1 then), so in general the configuration misses the target.
    The returned errors are measured by the forward kinematics.

    Parameters
    ----------
    robot : Robot
        Must have the paper's literal geometry (paper5 structure without offsets).
    position : array_like, shape (3,)
        Target (m). pitch (q24) and yaw (q5) in rad.
    q1 : float, optional
        Override q1 (rad). The paper's own numbers mix P = (0.30, 0, 0.80) m with q1 = 60°;
        pass ``q1=radians(60)`` with that P to reproduce its q2 ≈ 18°.

    Returns
    -------
    IKSolution
        ``method = "paper section 4 formula"``; ``details`` holds B2, B3, B4, S2, C2 and
        S2² + C2².
    """
    p = _check_position(position)
    pitch = _finite_scalar(pitch, "pitch")
    yaw = _finite_scalar(yaw, "yaw")
    if pitch is None or yaw is None:
        raise ValueError("pitch/yaw: required by the paper's formula")
    q1v = _finite_scalar(q1, "q1")
    geo = arm_geometry(robot)
    if geo is None or not geo.is_plain:
        raise ValueError(
            "robot: the paper's section-4 formula is written for the paper5 geometry without "
            "offsets (alpha2 = alpha5 = +90°, d1 = d2 = d5 = 0, no lateral or theta offsets)"
        )
    R1, R5, D3, D4 = geo.shoulder_height, geo.hand, geo.upper_arm, geo.forearm
    if q1v is None:
        q1v = math.atan2(p[1], p[0])
    B2 = p[2] - R1 + R5 * math.cos(pitch)
    B3 = (D3 + D4) * math.cos(q1v)
    B4 = p[0] - R5 * math.cos(q1v) * math.sin(pitch)
    S2 = B2 / (D3 + D4)
    C2 = B4 / B3 if B3 != 0 else math.copysign(math.inf, B4)
    q2 = math.atan2(S2, C2)
    q = np.array([q1v, q2, 0.0, pitch - q2, yaw])
    task = _Task(robot, geo, p, pitch, yaw, None, tol)
    details = {"B2": B2, "B3": B3, "B4": B4, "S2": S2, "C2": C2, "S2^2+C2^2": S2 * S2 + C2 * C2}
    sol = _finish(
        robot,
        geo,
        task,
        q,
        method="paper section 4 formula",
        reason_ok="paper's formula: target met",
        locked={3: 0.0},
        details=details,
    )
    if not sol.success:
        txt = (
            f"paper's section-4 formula (q3 = 0): S2² + C2² = {S2 * S2 + C2 * C2:.6f} ≠ 1, the "
            f"end effector is {sol.position_error:.6g} m from the target"
        )
        if sol.pitch_error is not None:
            txt += f", pitch error {_deg(sol.pitch_error)}"
        if not sol.within_limits:
            txt += "; " + _violation_text(limit_violations(robot, q))
        sol = replace(sol, reason=txt)
    return sol


@dataclass(frozen=True)
class PaperLockedJoint3Case:
    """The paper's section-4 case: joint 3 locked at 0, the operating-point task.

    Attributes
    ----------
    position : ndarray, shape (3,)
        Target (m): P(q_e), the position of the paper's q_e.
    pitch, yaw : float
        Target pitch and yaw (rad): 10°, 0°.
    nominal : IKSolution
        The healthy solution (q_e).
    ours : IKSolution
        The position-priority configuration (:func:`locked_configuration`).
    paper : IKSolution
        The paper's formula (:func:`paper_formula_locked_q3`) on the same target.
    paper_as_printed : IKSolution
        The formula with the paper's own inputs, P = (0.30, 0, 0.80) m and q1 = 60°.
    """

    position: np.ndarray
    pitch: float
    yaw: float
    nominal: IKSolution
    ours: IKSolution
    paper: IKSolution
    paper_as_printed: IKSolution

    def summary(self) -> str:
        """A few lines: the target, ours, the paper's formula and their errors."""
        lines = [
            f"target P = {np.round(self.position, 6).tolist()} m, pitch {_deg(self.pitch)}, "
            f"yaw {_deg(self.yaw)}; joint 3 locked at 0",
            f"nominal   : {self.nominal.summary()}",
            f"ours      : {self.ours.summary()}",
            f"paper     : {self.paper.summary()}",
            f"as printed: {self.paper_as_printed.summary()}",
        ]
        return "\n".join(lines)


def paper_locked_joint3_case(robot: Robot, angle: float = 0.0) -> PaperLockedJoint3Case:
    """The paper's joint-3 failure (section 4.1): ours against the paper's formula.

    The target is the operating point's task (P(q_e), 10°, 0°) with q_e =
    ``robot.configurations["operating_point"]``; joint 3 is locked at ``angle`` (rad; the
    paper's 0). See :class:`PaperLockedJoint3Case`.
    """
    op = paper_operating_point(robot)
    ours = locked_configuration(robot, op.position, op.pitch, op.yaw, locked={3: angle})
    paper = paper_formula_locked_q3(robot, op.position, op.pitch, op.yaw)
    printed = paper_formula_locked_q3(
        robot, PAPER_STATED_POSITION, op.pitch, op.yaw, q1=math.radians(60.0)
    )
    return PaperLockedJoint3Case(op.position.copy(), op.pitch, op.yaw, op.ik, ours, paper, printed)
