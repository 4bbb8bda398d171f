"""Kinematics: inverse kinematics, the operating point, locked-joint configurations, workspace.

Sections 3.1 and 4 of the paper (Noureddine 2004), generalised to any locked joint at any angle.
Everything here is pure Python on top of :class:`faultarm.Robot` (``fk``, ``frames``,
``jacobian`` of the Rust core); every solution is checked with the forward kinematics before it
is returned, so the errors an :class:`IKSolution` reports are measured, not assumed.

Conventions
-----------
Angles are radians, lengths metres, arrays float64. Joint numbers are 1-based wherever a user
sees them (``locked={3: 0.0}``, messages such as "joint 3"); array indices are 0-based.

The *paper5 structure* is the structure of the paper's arm: five revolute joints, joint 1 about
the base z axis (``alpha1 = 0``), joint 2 perpendicular to it (``alpha2 = ±90°``), joints 2, 3
and 4 parallel (``alpha3 = alpha4 = 0``), joint 5 perpendicular to joint 4 (``alpha5 = ±90°``),
the end effector at the origin of frame 5. Link lengths, shoulder/wrist offsets, lateral offsets
(``r2 + r3 + r4``) and theta offsets are read from the robot's MDH parameters, see
:class:`ArmGeometry`. For such a robot the task is (position, pitch, yaw) with

* ``pitch = q2 + q3 + q4`` and ``yaw = q5`` (the paper's q234 and q5), joint-space sums as in
  the paper; orientation errors are nevertheless measured on the rotation matrix from the
  forward kinematics (angles equal modulo 2π are the same orientation);
* the *arm plane*: the vertical plane through the joint-1 axis that contains the links 2-4;
  coordinates (u, w) = (signed radial distance from the joint-1 axis along frame 1's x axis,
  height above the shoulder frame 1);
* the *tool axis* (z of frame 5). For ``paper5`` (all offsets zero, ``alpha2 = alpha5 = +90°``)
  the forward kinematics gives ``z5 = (sin(pitch) cos q1, sin(pitch) sin q1, -cos(pitch))``:
  pitch 0 points the tool straight down, positive pitch tilts it outwards (away from the base
  axis), pitch 90° is horizontal outwards; the last link (x of frame 4) is at elevation
  ``pitch`` above the horizontal. The paper's operating point (pitch 10°) has the tool pointing
  down, 10° outwards. In general ``z5 = s (sin φ x1 - cos φ z0)`` with
  ``φ = s2 (pitch + θ2 + θ3 + θ4)`` (θ the MDH theta offsets, s2, s5 the signs of alpha2 and
  alpha5, s = s2 s5).
* the *branch* of the closed form: ``+1`` keeps ``q3 + θ3 ≥ 0`` (the paper's "positive value",
  the default), ``-1`` the negative one. ``"down"``/``"up"`` select the elbow below/above the
  straight line from the shoulder (joint 2) to the wrist (joint 4) in the arm plane; for paper5
  reaching in front of the base, ``"down"`` is ``+1`` (the paper's operating point is
  elbow-down). ``"any"`` takes the first branch (``+1`` first) that is within the limits.

The joint limits (``robot.lower_limits``, ``robot.upper_limits``) are the workspace of the
paper's eq. 6, treated as closed intervals (the paper writes strict inequalities; at a bound
the joint sits at its end stop). An angle outside its limits is shifted by ±2π when that brings
it inside (same pose).

For any other robot the numerical solver (damped least squares, several deterministic starts)
serves a task of position only or position and a full orientation (``orientation=R``).
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from faultarm.errors import IKError
from faultarm.robot import Robot

TAU = 2.0 * math.pi
DEG = math.pi / 180.0
LIMIT_TOL = 1e-10  # rad: slack on the joint limits for round-off
DEFAULT_TOL = 1e-9  # m and rad: success tolerance on the measured errors

#: The paper's stated operating-point position (section 3.1), m.
PAPER_STATED_POSITION = np.array([0.30, 0.0, 0.80])
#: The paper's pitch q234 and yaw q5 at the operating point (section 3.1), rad.
PAPER_PITCH = 10.0 * DEG
PAPER_YAW = 0.0

__all__ = [
    "ArmGeometry",
    "IKSolution",
    "OperatingPoint",
    "JointFailureCapability",
    "RedundancyReport",
    "WorkspaceSlice",
    "PaperLockedJoint3Case",
    "arm_geometry",
    "inverse_kinematics",
    "solve_or_raise",
    "locked_configuration",
    "paper_formula_locked_q3",
    "paper_locked_joint3_case",
    "paper_operating_point",
    "limit_violations",
    "redundancy_analysis",
    "reduced_workspace",
    "planar_reachable",
    "arm_plane_coordinates",
    "tool_pitch_yaw",
]


# ============================================================================ small helpers
def _wrap(a):
    """Angle(s) wrapped into (-π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), TAU)


def _wrapf(a: float) -> float:
    """Scalar angle wrapped into [-π, π] (IEEE remainder)."""
    return math.remainder(float(a), TAU)


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rotation_angle(ra: np.ndarray, rb: np.ndarray) -> float:
    """Geodesic angle (rad) between two rotation matrices, accurate near 0 and π."""
    m = ra.T @ rb
    a = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
    return float(math.atan2(0.5 * np.linalg.norm(a), 0.5 * (np.trace(m) - 1.0)))


def _deg(a: float) -> str:
    return f"{math.degrees(a):.3f}°"


def _into_limits(x, lo, hi):
    """Shift angles by multiples of 2π into [lo, hi] when possible (elementwise).

    Values already inside are kept; otherwise the smallest shift that lands inside is used;
    when no shift fits the value is returned unchanged (and violates the limits).
    """
    x = np.asarray(x, dtype=float)
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    up = x + TAU * np.ceil((lo - LIMIT_TOL - x) / TAU)
    down = x - TAU * np.ceil((x - hi - LIMIT_TOL) / TAU)
    inside = (x >= lo - LIMIT_TOL) & (x <= hi + LIMIT_TOL)
    out = np.where(~inside & (x < lo) & (up <= hi + LIMIT_TOL), up, x)
    return np.where(~inside & (x > hi) & (down >= lo - LIMIT_TOL), down, out)


def limit_violations(robot: Robot, q) -> list[tuple[int, float, str, float]]:
    """Joints of ``q`` outside the workspace of eq. 6 (the robot's joint limits).

    Parameters
    ----------
    robot : Robot
    q : array_like, shape (n,)
        Joint angles (rad).

    Returns
    -------
    list of (joint, value, bound, limit)
        ``joint`` 1-based, ``value`` the angle (rad), ``bound`` ``"lower"`` or ``"upper"``,
        ``limit`` the violated bound (rad). Empty when ``q`` is within the limits (with a
        round-off slack of 1e-10 rad).
    """
    q = np.asarray(q, dtype=float)
    out = []
    for k in range(robot.n):
        if q[k] < robot.lower_limits[k] - LIMIT_TOL:
            out.append((k + 1, float(q[k]), "lower", float(robot.lower_limits[k])))
        elif q[k] > robot.upper_limits[k] + LIMIT_TOL:
            out.append((k + 1, float(q[k]), "upper", float(robot.upper_limits[k])))
    return out


def _violation_text(viol: list[tuple[int, float, str, float]]) -> str:
    parts = []
    for j, v, bound, lim in viol:
        rel = "below its lower" if bound == "lower" else "above its upper"
        parts.append(f"joint {j}: q{j} = {_deg(v)} is {rel} limit {_deg(lim)}")
    return "; ".join(parts) + " (workspace of eq. 6)"


def _finite_scalar(x, name: str) -> float | None:
    if x is None:
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number (rad), got {x!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {v}")
    return v


def _check_position(position) -> np.ndarray:
    p = np.asarray(position, dtype=float)
    if p.shape != (3,):
        raise ValueError(f"position: expected shape (3,), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"position: must be finite, got {p.tolist()}")
    return p.copy()


def _check_orientation(orientation) -> np.ndarray | None:
    if orientation is None:
        return None
    r = np.asarray(orientation, dtype=float)
    if r.shape != (3, 3):
        raise ValueError(f"orientation: expected a (3, 3) rotation matrix, got shape {r.shape}")
    if not np.all(np.isfinite(r)):
        raise ValueError("orientation: must be finite")
    if np.abs(r.T @ r - np.eye(3)).max() > 1e-6 or np.linalg.det(r) < 0:
        raise ValueError("orientation: not a rotation matrix (RᵀR ≠ I or det R < 0)")
    return r.copy()


def _check_locked(robot: Robot, locked) -> dict[int, float]:
    if locked is None:
        return {}
    if not isinstance(locked, Mapping):
        raise ValueError(
            f"locked: expected a mapping {{joint (1-based): angle (rad)}}, got {locked!r}"
        )
    out: dict[int, float] = {}
    for j, a in locked.items():
        if isinstance(j, bool) or not isinstance(j, int | np.integer) or not 1 <= j <= robot.n:
            raise ValueError(f"locked: joint numbers are 1..{robot.n}, got {j!r}")
        v = _finite_scalar(a, f"locked[{j}]")
        assert v is not None
        lo, hi = robot.lower_limits[j - 1], robot.upper_limits[j - 1]
        v2 = float(_into_limits(v, lo, hi))
        if not lo - LIMIT_TOL <= v2 <= hi + LIMIT_TOL:
            raise ValueError(
                f"locked[{j}]: {_deg(v)} is outside joint {j}'s limits [{_deg(lo)}, {_deg(hi)}]"
            )
        out[int(j)] = v2
    return out


def _check_branch(branch) -> int | str:
    if isinstance(branch, str):
        b = branch.lower()
        if b in ("up", "down", "any"):
            return b
        raise ValueError(f"branch: expected +1, -1, 'up', 'down' or 'any', got {branch!r}")
    if branch in (1, -1):
        return int(branch)
    raise ValueError(f"branch: expected +1, -1, 'up', 'down' or 'any', got {branch!r}")


# ============================================================================ geometry
@dataclass(frozen=True)
class ArmGeometry:
    """The planar geometry of a robot with the paper5 structure, read from its MDH parameters.

    MDH (Khalil-Kleinfinger): frame i from frame i-1 is
    ``Rot_x(alpha_i) Trans_x(d_i) Rot_z(theta_i + q_i) Trans_z(r_i)``. With joint 1 about the
    base z axis and joints 2-4 parallel, the end effector in the arm plane is, as a complex
    number ``u + i w`` relative to the origin of frame 1 (the shoulder frame):

    ``P = d2 + d3 e^{iφ2} + d4 e^{iφ3} + τ e^{iφ}``, ``τ = d5 - i s r5``,

    with ``φ2 = s2 θ2'``, ``φ3 = φ2 + s2 θ3'``, ``φ = φ3 + s2 θ4'`` (``θk' = qk + θk``), and a
    constant lateral offset ``L = -s2 (r2 + r3 + r4)`` perpendicular to the plane.

    Attributes
    ----------
    base_offset : float
        d1 (m): distance of the joint-1 axis from the base origin along x0.
    shoulder_height : float
        r1 (m): height of frame 1 (paper: R1).
    shoulder_offset : float
        d2 (m): offset of joint 2 from the joint-1 axis, in the arm plane.
    upper_arm, forearm : float
        d3, d4 (m) (paper: D3, D4).
    wrist_offset : float
        d5 (m), along the last link.
    hand : float
        r5 (m): the tool length along z5 (paper: R5).
    lateral_offset : float
        L (m), perpendicular to the arm plane.
    plane_sign, tool_sign : int
        s2 = sign(sin alpha2), s5 = sign(sin alpha5).
    theta_offsets : tuple of float
        θ1..θ5 (rad).
    """

    base_offset: float
    shoulder_height: float
    shoulder_offset: float
    upper_arm: float
    forearm: float
    wrist_offset: float
    hand: float
    lateral_offset: float
    plane_sign: int
    tool_sign: int
    theta_offsets: tuple[float, ...]

    @property
    def tau(self) -> complex:
        """τ = d5 - i s r5: the tool vector in the arm plane at φ = 0."""
        return complex(self.wrist_offset, -self.plane_sign * self.tool_sign * self.hand)

    @property
    def shoulder(self) -> complex:
        """Joint 2 in the arm plane (u + i w relative to frame 1)."""
        return complex(self.shoulder_offset, 0.0)

    @property
    def pitch_offset(self) -> float:
        return float(sum(self.theta_offsets[1:4]))

    @property
    def reach(self) -> float:
        """Largest distance of the end effector from joint 2 (m), ignoring limits."""
        return self.upper_arm + self.forearm + abs(self.tau)

    @property
    def is_plain(self) -> bool:
        """True when the geometry is the paper's literal one (no offsets, alpha2 = alpha5 = +90°)."""
        return (
            self.base_offset == 0.0
            and self.shoulder_offset == 0.0
            and self.wrist_offset == 0.0
            and self.lateral_offset == 0.0
            and self.plane_sign == 1
            and self.tool_sign == 1
            and all(t == 0.0 for t in self.theta_offsets)
        )

    def phi(self, pitch):
        """Planar angle φ of the last link for a pitch q2+q3+q4 (rad)."""
        return self.plane_sign * (np.asarray(pitch) + self.pitch_offset)

    def pitch_from_phi(self, phi):
        """The tool pitch (rad) of the planar tool angle ``phi`` (rad)."""
        return self.plane_sign * np.asarray(phi) - self.pitch_offset

    def planar_chain(self, q2, q3, q4):
        """Joint 2, joint 3, joint 4 and end-effector points (complex u + i w, m), vectorised."""
        s2 = self.plane_sign
        t = self.theta_offsets
        phi2 = s2 * (np.asarray(q2) + t[1])
        phi3 = phi2 + s2 * (np.asarray(q3) + t[2])
        phi = phi3 + s2 * (np.asarray(q4) + t[3])
        j2 = self.shoulder + 0.0 * phi2
        j3 = j2 + self.upper_arm * np.exp(1j * phi2)
        j4 = j3 + self.forearm * np.exp(1j * phi3)
        ee = j4 + self.tau * np.exp(1j * phi)
        return j2, j3, j4, ee


def _structure_problem(robot: Robot) -> str | None:
    """Why ``robot`` does not have the paper5 structure (None when it has it)."""
    if robot.n != 5:
        return f"{robot.n} joints (the closed form is for 5)"
    joints = robot.to_dict()["joints"]

    def is_angle(a: float, target: float) -> bool:
        return abs((a - target + 180.0) % 360.0 - 180.0) < 1e-9

    a = [float(j["alpha_deg"]) for j in joints]
    if not is_angle(a[0], 0.0):
        return "joint 1 is not about the base z axis (alpha1 ≠ 0)"
    if not (is_angle(a[1], 90.0) or is_angle(a[1], -90.0)):
        return "joint 2 is not perpendicular to joint 1 (alpha2 ≠ ±90°)"
    if not (is_angle(a[2], 0.0) and is_angle(a[3], 0.0)):
        return "joints 2, 3, 4 are not parallel (alpha3, alpha4 ≠ 0)"
    if not (is_angle(a[4], 90.0) or is_angle(a[4], -90.0)):
        return "joint 5 is not perpendicular to joint 4 (alpha5 ≠ ±90°)"
    if not (joints[2]["d"] > 0 and joints[3]["d"] > 0):
        return "zero-length upper arm or forearm (d3, d4)"
    return None


_GEOMETRY_CACHE: weakref.WeakKeyDictionary[Robot, ArmGeometry | None] = weakref.WeakKeyDictionary()


def arm_geometry(robot: Robot) -> ArmGeometry | None:
    """The :class:`ArmGeometry` of ``robot``, or None when it lacks the paper5 structure.

    The structure is: 5 revolute joints, ``alpha = (0, ±90°, 0, 0, ±90°)``, ``d3, d4 > 0``;
    all other MDH parameters are free. Robots without it are solved numerically.
    """
    if robot in _GEOMETRY_CACHE:
        return _GEOMETRY_CACHE[robot]
    geo = None
    if _structure_problem(robot) is None:
        j = robot.to_dict()["joints"]
        s2 = 1 if math.sin(math.radians(j[1]["alpha_deg"])) > 0 else -1
        s5 = 1 if math.sin(math.radians(j[4]["alpha_deg"])) > 0 else -1
        geo = ArmGeometry(
            base_offset=float(j[0]["d"]),
            shoulder_height=float(j[0]["r"]),
            shoulder_offset=float(j[1]["d"]),
            upper_arm=float(j[2]["d"]),
            forearm=float(j[3]["d"]),
            wrist_offset=float(j[4]["d"]),
            hand=float(j[4]["r"]),
            lateral_offset=float(-s2 * (j[1]["r"] + j[2]["r"] + j[3]["r"])),
            plane_sign=s2,
            tool_sign=s5,
            theta_offsets=tuple(math.radians(float(x["theta_deg"])) for x in j),
        )
    _GEOMETRY_CACHE[robot] = geo
    return geo


def tool_pitch_yaw(robot: Robot, q) -> tuple[float, float]:
    """Pitch and yaw (rad, wrapped into (-π, π]) measured on the forward kinematics.

    For the paper5 structure: with R1 the rotation of frame 1 and R that of frame 5,
    ``Rx(alpha2)ᵀ R1ᵀ R = Rz(Θ) Rx(alpha5) Rz(ψ)``; pitch = Θ - (θ2+θ3+θ4), yaw = ψ - θ5.
    This equals (q2+q3+q4, q5) modulo 2π; it is computed from the frames, not the joints.
    """
    geo = arm_geometry(robot)
    if geo is None:
        raise ValueError(
            f"pitch/yaw are defined for the paper5 structure: {_structure_problem(robot)}"
        )
    f = robot.frames(q)
    a2 = geo.plane_sign * math.pi / 2
    m = _rot_x(a2).T @ f[0, :3, :3].T @ f[-1, :3, :3]
    s5 = geo.tool_sign
    theta = math.atan2(s5 * m[0, 2], -s5 * m[1, 2])
    psi = math.atan2(s5 * m[2, 0], s5 * m[2, 1])
    return _wrapf(theta - geo.pitch_offset), _wrapf(psi - geo.theta_offsets[4])


def _target_rotation(robot: Robot, geo: ArmGeometry, q1: float, pitch: float, yaw: float):
    """Rotation (3, 3) of frame 5 for joint 1 at q1, pitch and yaw (any q2, q3, q4 with the sum)."""
    t = geo.theta_offsets
    return (
        _rot_z(q1 + t[0])
        @ _rot_x(geo.plane_sign * math.pi / 2)
        @ _rot_z(pitch + geo.pitch_offset)
        @ _rot_x(geo.tool_sign * math.pi / 2)
        @ _rot_z(yaw + t[4])
    )


def arm_plane_coordinates(robot: Robot, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The arm drawn in its vertical plane (the plane of joints 2-4 for the paper5 structure).

    Parameters
    ----------
    robot : Robot
    q : array_like, shape (n,)
        Joint angles (rad).

    Returns
    -------
    points : ndarray, shape (n + 1, 2)
        (u, z) of the base origin and of every frame origin 1..n (m): u is the signed distance
        from the joint-1 axis along the plane's horizontal direction, z the height.
    origin : ndarray, shape (3,)
        The point of the joint-1 axis at z = 0 (m).
    direction : ndarray, shape (3,)
        The plane's horizontal unit direction (frame 1's x axis for the paper5 structure,
        otherwise the horizontal direction of the end effector from the joint-1 axis).
    """
    q = np.asarray(q, dtype=float)
    f = robot.frames(q)
    origin = np.array([f[0, 0, 3], f[0, 1, 3], 0.0])
    if arm_geometry(robot) is not None:
        d = f[0, :3, 0].copy()
    else:
        d = f[-1, :3, 3] - origin
    d[2] = 0.0
    nd = np.linalg.norm(d)
    d = np.array([1.0, 0.0, 0.0]) if nd < 1e-12 else d / nd
    pts = np.vstack([np.zeros(3), f[:, :3, 3]])
    uv = np.column_stack([(pts - origin) @ d, pts[:, 2]])
    return uv, origin, d


# ============================================================================ result types
@dataclass(frozen=True)
class IKSolution:
    """The result of an inverse-kinematics or accommodation solve, verified by FK.

    Attributes
    ----------
    q : ndarray, shape (n,)
        Joint angles (rad). On failure, the closest candidate the solver found (it may violate
        the limits: see ``within_limits`` and ``reason``).
    success : bool
        Every requested task component is met to ``tol`` (position in m, angles in rad) by the
        measured errors, and ``q`` is within the limits. With locked joints: level 1.
    position_error : float
        ``|P(q) - P*|`` (m), from the forward kinematics.
    orientation_error : float
        Geodesic angle (rad) between the end-effector rotation and the requested one (for the
        paper5 structure the rotation with the requested pitch and yaw in the solution's arm
        plane; components left free are not counted). 0 when no orientation was requested.
    iterations : int
        Solver iterations of the returned solution (0 for a closed form).
    reason : str
        How the solution was obtained, or why it fails (violated joint and bound in degrees,
        or the distance by which the target is out of reach, in m).
    method : str
        ``"closed-form"``, ``"closed-form (joint j locked)"``, ``"numeric"``,
        ``"paper section 4 formula"``.
    pitch_error, yaw_error : float or None
        Measured pitch and yaw minus the targets (rad, wrapped into (-π, π]); None when not
        requested or not the paper5 structure.
    branch : int or None
        Sign of ``q3 + θ3`` of the solution (paper5 structure).
    level : int
        Of the pose ``q`` (whether or not it is within the limits, see ``within_limits``):
        1: position and orientation met; 2: position met, orientation given up (see
        ``given_up``); 3: position not met (for a locked joint: the nearest reachable
        position).
    given_up : dict
        What was not achieved, in numbers: ``"position"`` (m), ``"pitch"``, ``"yaw"``,
        ``"orientation"`` (rad, signed where it has a sign). Empty at level 1.
    locked : dict
        ``{joint (1-based): angle (rad)}`` held fixed.
    within_limits : bool
    position : ndarray, shape (3,)
        The achieved end-effector position (m).
    target_position : ndarray, shape (3,)
    target_pitch, target_yaw : float or None
    starts : int
        Number of starting points tried by the numerical solver (0 for a closed form).
    details : dict
        Method-specific numbers (for the paper's formula: S2, C2, S2² + C2², B2, B3, B4).
    """

    q: np.ndarray
    success: bool
    position_error: float
    orientation_error: float
    iterations: int
    reason: str
    method: str = "closed-form"
    pitch_error: float | None = None
    yaw_error: float | None = None
    branch: int | None = None
    level: int = 1
    given_up: dict[str, float] = field(default_factory=dict)
    locked: dict[int, float] = field(default_factory=dict)
    within_limits: bool = True
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    target_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    target_pitch: float | None = None
    target_yaw: float | None = None
    starts: int = 0
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def position_reached(self) -> bool:
        """True at levels 1 and 2."""
        return self.level <= 2

    @property
    def q_deg(self) -> np.ndarray:
        """``q`` in degrees."""
        return np.degrees(self.q)

    def summary(self) -> str:
        """One line: q in degrees, the measured errors, level and reason."""
        qs = ", ".join(f"{v:.3f}" for v in self.q_deg)
        s = (
            f"q = ({qs}) deg; |ΔP| = {self.position_error:.3e} m; "
            f"orientation error {math.degrees(self.orientation_error):.4f}°"
        )
        if self.pitch_error is not None:
            s += f"; pitch error {math.degrees(self.pitch_error):.4f}°"
        s += f"; level {self.level}; {self.reason}"
        return s


class _Task:
    """A task (position and optional orientation) and its residual/Jacobian for the solvers."""

    def __init__(self, robot, geo, position, pitch, yaw, orientation, tol):
        self.robot = robot
        self.geo = geo
        self.position = position
        self.pitch = pitch
        self.yaw = yaw
        self.orientation = orientation
        self.tol = tol
        n = robot.n
        self.pitch_row = np.zeros((1, n))
        self.yaw_row = np.zeros((1, n))
        if geo is not None:
            self.pitch_row[0, 1:4] = 1.0
            self.yaw_row[0, 4] = 1.0

    # residual blocks in priority order: (name, e = target - actual, J = d actual / dq)
    def blocks(self, q: np.ndarray, fk: np.ndarray | None = None):
        T = self.robot.fk(q) if fk is None else fk
        J = self.robot.jacobian(q)
        out = [("position", self.position - T[:3, 3], J[:3])]
        if self.pitch is not None:
            out.append(("pitch", np.array([_wrapf(self.pitch - q[1:4].sum())]), self.pitch_row))
        if self.yaw is not None:
            out.append(("yaw", np.array([_wrapf(self.yaw - q[4])]), self.yaw_row))
        if self.orientation is not None:
            from scipy.spatial.transform import Rotation  # lazy: keeps `import faultarm` light

            rv = Rotation.from_matrix(self.orientation @ T[:3, :3].T).as_rotvec()
            out.append(("orientation", rv, J[3:]))
        return out

    @property
    def has_orientation(self) -> bool:
        return self.pitch is not None or self.yaw is not None or self.orientation is not None

    def orientation_cost(self, q: np.ndarray):
        """Smooth orientation cost (≈ squared error) and gradient (n,): pitch first, yaw 1e-6."""
        g = np.zeros(self.robot.n)
        c = 0.0
        if self.pitch is not None:
            e = q[1:4].sum() - self.pitch
            c += 2.0 * (1.0 - math.cos(e))
            g[1:4] += 2.0 * math.sin(e)
        if self.yaw is not None:
            e = q[4] - self.yaw
            c += 1e-6 * 2.0 * (1.0 - math.cos(e))
            g[4] += 1e-6 * 2.0 * math.sin(e)
        if self.orientation is not None:
            T = self.robot.fk(q)
            A = T[:3, :3] @ self.orientation.T
            c += 3.0 - float(np.trace(A))
            a = np.array([A[1, 2] - A[2, 1], A[2, 0] - A[0, 2], A[0, 1] - A[1, 0]])
            g += -(self.robot.jacobian(q)[3:].T @ a)
        return c, g


# ============================================================================ measurement
def _measure(robot: Robot, geo: ArmGeometry | None, q: np.ndarray, task: _Task) -> dict[str, Any]:
    """Errors of ``q`` against ``task``, all from the forward kinematics."""
    T = robot.fk(q)
    pos = T[:3, 3].copy()
    out: dict[str, Any] = {
        "position": pos,
        "position_error": float(np.linalg.norm(pos - task.position)),
        "pitch_error": None,
        "yaw_error": None,
        "orientation_error": 0.0,
    }
    if geo is not None and (task.pitch is not None or task.yaw is not None):
        pm, ym = tool_pitch_yaw(robot, q)
        pt = pm if task.pitch is None else task.pitch
        yt = ym if task.yaw is None else task.yaw
        if task.pitch is not None:
            out["pitch_error"] = _wrapf(pm - task.pitch)
        if task.yaw is not None:
            out["yaw_error"] = _wrapf(ym - task.yaw)
        f1 = robot.frames(q)[0]
        q1 = math.atan2(f1[1, 0], f1[0, 0]) - geo.theta_offsets[0]
        out["orientation_error"] = _rotation_angle(
            _target_rotation(robot, geo, q1, pt, yt), T[:3, :3]
        )
    if task.orientation is not None:
        out["orientation_error"] = _rotation_angle(task.orientation, T[:3, :3])
    return out


def _finish(
    robot,
    geo,
    task,
    q,
    *,
    method,
    reason_ok,
    reason_fail=None,
    iterations=0,
    starts=0,
    locked=None,
    details=None,
) -> IKSolution:
    """Measure ``q`` against ``task`` and build the IKSolution (level, given_up, success)."""
    q = np.asarray(q, dtype=float).copy()
    m = _measure(robot, geo, q, task)
    viol = limit_violations(robot, q)
    tol = task.tol
    pos_ok = m["position_error"] <= tol
    ori_ok = m["orientation_error"] <= tol
    if m["pitch_error"] is not None:
        ori_ok = ori_ok and abs(m["pitch_error"]) <= tol
    if m["yaw_error"] is not None:
        ori_ok = ori_ok and abs(m["yaw_error"]) <= tol
    level = 1 if (pos_ok and ori_ok) else (2 if pos_ok else 3)
    given: dict[str, float] = {}
    if level >= 3:
        given["position"] = m["position_error"]
    if level >= 2:
        if m["pitch_error"] is not None:
            given["pitch"] = m["pitch_error"]
        if m["yaw_error"] is not None:
            given["yaw"] = m["yaw_error"]
        if task.orientation is not None or (
            m["pitch_error"] is None and m["yaw_error"] is None and m["orientation_error"] > tol
        ):
            given["orientation"] = m["orientation_error"]
    success = level == 1 and not viol
    if success:
        reason = reason_ok
    elif reason_fail is not None:
        reason = reason_fail
    elif viol:
        reason = _violation_text(viol)
    else:
        reason = reason_ok
    branch = None
    if geo is not None:
        branch = 1 if q[2] + geo.theta_offsets[2] >= 0 else -1
    return IKSolution(
        q=q,
        success=success,
        position_error=m["position_error"],
        orientation_error=m["orientation_error"],
        iterations=iterations,
        reason=reason,
        method=method,
        pitch_error=m["pitch_error"],
        yaw_error=m["yaw_error"],
        branch=branch,
        level=level,
        given_up=given,
        locked=dict(locked or {}),
        within_limits=not viol,
        position=m["position"],
        target_position=task.position.copy(),
        target_pitch=task.pitch,
        target_yaw=task.yaw,
        starts=starts,
        details=dict(details or {}),
    )


# ============================================================================ closed form
def _q1_candidates(geo: ArmGeometry, robot: Robot, p: np.ndarray, q1_free: float):
    """Joint-1 candidates (q1, u, front) for end-effector position ``p``, front reach first.

    Returns (candidates, lateral_deficit): the deficit (m) > 0 when the point is closer to the
    joint-1 axis than the lateral offset allows (no candidate then).
    """
    hx, hy = p[0] - geo.base_offset, p[1]
    L = geo.lateral_offset
    rho2 = hx * hx + hy * hy
    if rho2 < L * L:
        return [], abs(L) - math.sqrt(rho2)
    u = math.sqrt(max(rho2 - L * L, 0.0))
    lo, hi = robot.lower_limits[0], robot.upper_limits[0]
    t1 = geo.theta_offsets[0]
    if u < 1e-12 and abs(L) < 1e-12:
        # on the joint-1 axis: q1 is free
        return [(float(q1_free), 0.0, True)], 0.0
    cands = []
    for front, uu in ((True, u), (False, -u)):
        th = math.atan2(hy, hx) - math.atan2(L, uu)
        q1 = float(_into_limits(_wrapf(th - t1), lo, hi))
        cands.append((q1, uu, front))
    return cands, 0.0


def _planar_target(geo: ArmGeometry, p: np.ndarray, u: float) -> complex:
    return complex(u, p[2] - geo.shoulder_height)


def _two_link(V, a: float, b: float):
    """Relative angle β (≥ 0) of a 2-link chain (lengths a, b) reaching V; and the deficit (m).

    Returns (beta, deficit): ``beta`` NaN where unreachable, ``deficit`` = distance outside the
    annulus [|a - b|, a + b] (0 inside).
    """
    r = np.abs(V)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = (r * r - a * a - b * b) / (2.0 * a * b)
    deficit = np.maximum(r - (a + b), 0.0) + np.maximum(abs(a - b) - r, 0.0)
    ok = np.abs(c) <= 1.0 + 1e-12
    beta = np.where(ok, np.arccos(np.clip(c, -1.0, 1.0)), np.nan)
    return beta, deficit


def _circle_phi(geo: ArmGeometry, V, radius, phi_free):
    """Angles φ with ``|V - τ e^{iφ}| = radius`` (two, NaN where none), vectorised over V.

    Where the condition does not depend on φ (|τ| |V| = 0) and holds, φ is free: ``phi_free``.
    """
    tau = geo.tau
    V = np.asarray(V, dtype=complex)
    K = 0.5 * (np.abs(V) ** 2 + abs(tau) ** 2 - np.asarray(radius) ** 2)
    mc = np.conj(V) * tau
    M = np.abs(mc)
    mu = np.angle(mc)
    degenerate = M < 1e-12
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(degenerate, 2.0, K / np.where(degenerate, 1.0, M))
    ok = np.abs(ratio) <= 1.0 + 1e-12
    ac = np.arccos(np.clip(ratio, -1.0, 1.0))
    pa = np.where(ok, -mu + ac, np.nan)
    pb = np.where(ok, -mu - ac, np.nan)
    free_ok = degenerate & (np.abs(K) < 1e-12)
    pa = np.where(free_ok, phi_free, pa)
    pb = np.where(free_ok, np.nan, pb)
    return pa, pb


def _planar_solutions(geo: ArmGeometry, p, *, pitch=None, lock=None, phi_free=0.0):
    """Exact planar solutions (q2, q3, q4) putting the end effector at ``p`` (complex, vectorised).

    ``pitch`` given and no lock: the two branches of the closed form (θ3' ≥ 0 first).
    ``lock = (j, angle)`` with j in 2, 3, 4 and pitch free: the (at most two) configurations
    with joint j at ``angle`` (the exact-position set is discrete: circle intersections).

    Returns (list of (q2, q3, q4) arrays, NaN where none; deficit array (m) for the healthy
    case, else None).
    """
    p = np.asarray(p, dtype=complex)
    s2 = geo.plane_sign
    t = geo.theta_offsets
    d3, d4 = geo.upper_arm, geo.forearm
    S = geo.shoulder
    sols = []
    deficit = None
    if lock is None:
        phi = geo.phi(pitch)
        V = p - geo.tau * np.exp(1j * phi) - S
        beta, deficit = _two_link(V, d3, d4)
        for sign in (1, -1):
            b = s2 * sign * beta  # θ3' = s2 b = sign * beta
            phi2 = np.angle(V) - np.angle(d3 + d4 * np.exp(1j * b))
            q2 = s2 * phi2 - t[1]
            q3 = s2 * b - t[2]
            q4 = pitch - q2 - q3
            sols.append((q2, q3, q4))
        return sols, deficit
    j, a = lock
    if j == 3:
        b = s2 * (a + t[2])
        c = d3 + d4 * np.exp(1j * b)
        V = p - S
        for phi in _circle_phi(geo, V, abs(c), phi_free):
            W = p - geo.tau * np.exp(1j * phi)
            phi2 = np.angle(W - S) - np.angle(c)
            q2 = s2 * phi2 - t[1]
            q3 = np.full_like(q2, a)
            q4 = geo.pitch_from_phi(phi) - q2 - q3
            sols.append((q2, q3, q4))
    elif j == 2:
        phi2 = s2 * (a + t[1])
        E = S + d3 * np.exp(1j * phi2)
        for phi in _circle_phi(geo, p - E, d4, phi_free):
            W = p - geo.tau * np.exp(1j * phi)
            phi3 = np.angle(W - E)
            q2 = np.full(np.shape(phi), a)
            q3 = s2 * (phi3 - phi2) - t[2]
            q4 = geo.pitch_from_phi(phi) - q2 - q3
            sols.append((q2, q3, q4))
    elif j == 4:
        th4 = s2 * (a + t[3])
        c4 = d4 + np.exp(1j * th4) * geo.tau
        V = p - S
        gamma, _ = _two_link(V, d3, abs(c4))
        for sign in (1, -1):
            g = sign * gamma
            phi2 = np.angle(V) - np.angle(d3 + abs(c4) * np.exp(1j * g))
            phi3 = phi2 + g - np.angle(c4)
            q2 = s2 * phi2 - t[1]
            q3 = s2 * (phi3 - phi2) - t[2]
            q4 = np.full_like(q2, a)
            sols.append((q2, q3, q4))
    else:  # pragma: no cover - guarded by callers
        raise ValueError(f"no planar closed form for joint {j} locked")
    return sols, deficit


def _elbow_up(geo: ArmGeometry, q2: float, q3: float, q4: float) -> bool | None:
    """Elbow above the shoulder-wrist line (None when the line is vertical)."""
    j2, j3, j4, _ = geo.planar_chain(q2, q3, q4)
    d = complex(j4 - j2)
    if abs(d.real) < 1e-12:
        return None
    cross = (d.conjugate() * complex(j3 - j2)).imag
    return bool(cross * math.copysign(1.0, d.real) > 0)


def _closed_form(robot, geo, task, branch, q_free_hint) -> IKSolution:
    """The paper's closed form, generalised to the robot's MDH geometry (no locked joint)."""
    p = task.position
    lo, hi = robot.lower_limits, robot.upper_limits
    yaw = task.yaw if task.yaw is not None else float(np.clip(q_free_hint[4], lo[4], hi[4]))
    cands, lat_def = _q1_candidates(geo, robot, p, q_free_hint[0])
    if not cands:
        q = np.array(q_free_hint, dtype=float)
        return _finish(
            robot,
            geo,
            task,
            q,
            method="closed-form",
            reason_ok="",
            reason_fail=(
                f"out of reach by {lat_def:.6g} m: the point is {lat_def:.6g} m closer to the "
                f"joint-1 axis than the lateral offset {abs(geo.lateral_offset):.6g} m"
            ),
        )
    tried = []  # one dict per (joint-1 candidate, branch)
    for q1, u, front in cands:
        pp = _planar_target(geo, p, u)
        sols, deficit = _planar_solutions(geo, np.array([pp]), pitch=task.pitch)
        for k, (q2, q3, q4) in enumerate(sols):
            sign = 1 if k == 0 else -1
            q = np.array([q1, q2[0], q3[0], q4[0], yaw])
            dfc = float(deficit[0])
            if dfc > 0:
                # stretch (or fold) towards the wrist point, for a meaningful q on failure
                V = pp - geo.tau * np.exp(1j * geo.phi(task.pitch)) - geo.shoulder
                b = 0.0 if abs(V) > geo.upper_arm + geo.forearm else math.pi
                phi2 = np.angle(V)
                q = np.array(
                    [
                        q1,
                        geo.plane_sign * phi2 - geo.theta_offsets[1],
                        geo.plane_sign * b - geo.theta_offsets[2],
                        0.0,
                        yaw,
                    ]
                )
                q[3] = task.pitch - q[1] - q[2]
            q = _into_limits(q, lo, hi)
            up = _elbow_up(geo, q[1], q[2], q[3]) if dfc == 0 else None
            tried.append(
                dict(
                    q=q, viol=limit_violations(robot, q), deficit=dfc, sign=sign, front=front, up=up
                )
            )

    def wanted(c) -> bool:
        if branch in (1, -1):
            return c["sign"] == branch
        if branch == "up":
            return c["up"] is True or (c["up"] is None and c["sign"] == -1)
        if branch == "down":
            return c["up"] is False or (c["up"] is None and c["sign"] == 1)
        return True  # "any"

    pool = [c for c in tried if wanted(c)] or tried
    good = [c for c in pool if c["deficit"] == 0 and not c["viol"]]
    bname = {1: "+1", -1: "-1"}
    if good:
        c = good[0]
        reason = (
            f"closed form, branch {bname[c['sign']]} (q3 {'≥' if c['sign'] > 0 else '<'} 0, "
            f"elbow {'up' if c['up'] else 'down'}), {'front' if c['front'] else 'back'} reach"
        )
        return _finish(robot, geo, task, c["q"], method="closed-form", reason_ok=reason)
    # report a pose that only the limits forbid before one that is out of reach
    reachable = [c for c in pool if c["deficit"] == 0]
    first = reachable[0] if reachable else min(pool, key=lambda c: c["deficit"])
    if first["deficit"] > 0:
        dist = geo.upper_arm + geo.forearm
        reason = (
            f"out of reach by {first['deficit']:.6g} m at pitch {_deg(task.pitch)}: the wrist "
            f"point is outside the annulus of the upper arm and forearm "
            f"[{abs(geo.upper_arm - geo.forearm):.4g}, {dist:.4g}] m around joint 2"
        )
    else:
        reason = _violation_text(first["viol"])
        others = [c for c in tried if c is not first and c["deficit"] == 0 and not c["viol"]]
        if others:
            o = others[0]
            reason += (
                f"; branch {bname[o['sign']]} ({'front' if o['front'] else 'back'} reach) is "
                "within the limits (branch='any' takes it)"
            )
    return _finish(
        robot, geo, task, first["q"], method="closed-form", reason_ok="", reason_fail=reason
    )


# ============================================================================ numerical solver
def _lm(task: _Task, q0, free, lo, hi, max_iter, use_limits=True, tol=None, position_only=False):
    """Levenberg-Marquardt (damped least squares) on the task, projected on the joint limits.

    Returns (q, iterations). Stops when every component is below tol/100, or on stagnation.
    """
    tol = task.tol if tol is None else tol
    q = np.array(q0, dtype=float)
    if use_limits:
        q = np.clip(q, lo, hi)

    def ev(qq):
        b = task.blocks(qq)
        if position_only:
            b = b[:1]
        e = np.concatenate([x[1] for x in b])
        J = np.vstack([x[2] for x in b])
        errs = max(float(np.linalg.norm(x[1])) for x in b)
        return e, J, errs

    e, J, err = ev(q)
    cost = float(e @ e)
    lam = 1e-3
    nf = len(free)
    it = 0
    stall = 0
    if nf == 0:
        return q, 0
    while it < max_iter and err > 1e-2 * tol:
        it += 1
        Jf = J[:, free]
        A = Jf.T @ Jf
        g = Jf.T @ e
        try:
            dq = np.linalg.solve(A + lam * np.eye(nf), g)
        except np.linalg.LinAlgError:
            lam *= 10.0
            continue
        qn = q.copy()
        qn[free] += dq
        if use_limits:
            qn = np.clip(qn, lo, hi)
        en, Jn, errn = ev(qn)
        cn = float(en @ en)
        if cn < cost:
            stall = stall + 1 if cost - cn <= 1e-10 * cost else 0
            q, e, J, err, cost = qn, en, Jn, errn, cn
            lam = max(lam * 0.1, 1e-12)
            if stall >= 3:  # a local minimum with a residual: no progress left
                break
        else:
            lam *= 10.0
            if lam > 1e10:
                break
    return q, it


def _starts(robot, free, q_fixed, seed, n_starts, first=()):
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower_limits, robot.upper_limits
    out = [np.array(s, dtype=float) for s in first if s is not None]
    for _ in range(n_starts):
        q = q_fixed.copy()
        q[free] = rng.uniform(lo[free], hi[free])
        out.append(q)
    return out


def _lex_key(m: IKSolution):
    return (
        m.position_error if m.position_error > 1e-12 else 0.0,
        m.orientation_error,
    )


def _numeric(robot, geo, task, *, locked, branch, seed, n_starts, max_iter, q0, extra_starts=()):
    """Healthy or locked numerical IK (level 1 only): LM from several starts."""
    n = robot.n
    lo, hi = robot.lower_limits, robot.upper_limits
    free = np.array([k for k in range(n) if (k + 1) not in locked], dtype=int)
    q_fixed = np.clip(np.zeros(n), lo, hi)
    for j, a in locked.items():
        q_fixed[j - 1] = a
    firsts = []
    for s in (q0, *extra_starts):
        if s is not None:
            s = np.array(s, dtype=float)
            for j, a in locked.items():
                s[j - 1] = a
            firsts.append(s)
    starts = _starts(robot, free, q_fixed, seed, n_starts, firsts)
    results = []
    first_ok = None
    for s in starts:
        q, it = _lm(task, s, free, lo, hi, max_iter)
        q = _canonical(robot, geo, task, q, free)
        sol = _finish(
            robot,
            geo,
            task,
            q,
            method="numeric",
            reason_ok="numeric (damped least squares)",
            iterations=it,
            locked=locked,
        )
        at_bound = np.any((q[free] <= lo[free] + 1e-9) | (q[free] >= hi[free] - 1e-9))
        if not sol.success and at_bound:
            # a bound may block the short way round: solve without the limits, shift by 2π
            qn, it2 = _lm(task, s, free, lo, hi, max_iter, use_limits=False)
            qn = _canonical(robot, geo, task, qn, free)
            if not limit_violations(robot, qn):
                sol2 = _finish(
                    robot,
                    geo,
                    task,
                    qn,
                    method="numeric",
                    reason_ok="numeric (damped least squares)",
                    iterations=it + it2,
                    locked=locked,
                )
                if sol2.success or _lex_key(sol2) < _lex_key(sol):
                    sol = sol2
        results.append(sol)
        if sol.success:
            first_ok = first_ok or sol
            if geo is None or branch not in (1, -1) or sol.branch == branch:
                return replace(sol, starts=len(results)), results
    if first_ok is not None:
        return replace(first_ok, starts=len(results)), results
    best = min(results, key=_lex_key)
    # why: reachable without the limits?
    q_nl, _ = _lm(task, best.q, free, lo, hi, max_iter, use_limits=False)
    q_nl = _into_limits(q_nl, lo, hi)
    m = _measure(robot, geo, q_nl, task)
    viol = limit_violations(robot, q_nl)
    ori_ok = m["orientation_error"] <= task.tol
    if m["position_error"] <= task.tol and ori_ok and viol:
        reason = (
            f"not reachable within the limits from {len(starts)} starts: the solution found "
            f"without limits has {_violation_text(viol)}"
        )
    else:
        reason = (
            f"out of reach: the closest configuration found from {len(starts)} starts has its "
            f"end effector {best.position_error:.6g} m from the target"
            + (
                f" and an orientation error of {_deg(best.orientation_error)}"
                if task.has_orientation
                else ""
            )
        )
    best = _finish(
        robot,
        geo,
        task,
        best.q,
        method="numeric",
        reason_ok="",
        reason_fail=reason,
        iterations=best.iterations,
        starts=len(starts),
        locked=locked,
    )
    return best, results


def _canonical(robot, geo, task, q, free):
    """Representative of q modulo 2π: wrapped into (-π, π], then shifted into the limits;
    q5 = the requested yaw itself when joint 5 is free (paper5 structure)."""
    q = _into_limits(_wrap(q), robot.lower_limits, robot.upper_limits)
    if geo is not None and task.yaw is not None and 4 in free:
        y = float(_into_limits(task.yaw, robot.lower_limits[4], robot.upper_limits[4]))
        if abs(_wrapf(y - q[4])) < 1e-6:
            q[4] = y
    return q


def _polish_position(task, q, free, lo, hi, max_iter=50):
    return _lm(task, q, free, lo, hi, max_iter, position_only=True, tol=task.tol * 1e-2)[0]


def _numeric_priority(robot, geo, task, *, locked, seed, n_starts, max_iter, q0, extra_starts=()):
    """Accommodation by priority, numerically: level 1, else 2 (SLSQP), else 3 (nearest)."""
    from scipy.optimize import minimize  # lazy: keeps `import faultarm` light

    n = robot.n
    lo, hi = robot.lower_limits, robot.upper_limits
    best1, results = _numeric(
        robot,
        geo,
        task,
        locked=locked,
        branch="any",
        seed=seed,
        n_starts=n_starts,
        max_iter=max_iter,
        q0=q0,
        extra_starts=extra_starts,
    )
    if best1.success:
        return _with_reason(robot, best1, best1.starts)
    free = np.array([k for k in range(n) if (k + 1) not in locked], dtype=int)
    nstarts = best1.starts
    # level 2: position exact, orientation cost minimal
    opt = free
    if geo is not None and task.yaw is not None and 4 in free:
        opt = free[free != 4]  # yaw is q5 alone: decoupled from position and pitch
    pos_starts: list[np.ndarray] = []
    for r in results:
        qp, _ = _lm(task, r.q, free, lo, hi, max_iter, position_only=True)
        qp = _canonical(robot, geo, task, qp, free)
        if all(np.abs(_wrap(qp - o)).max() > 1e-6 for o in pos_starts):
            pos_starts.append(qp)
    level2 = []
    for qs in pos_starts:
        if np.linalg.norm(robot.position(qs) - task.position) > 1e-6 or len(opt) == 0:
            if len(opt) == 0 and np.linalg.norm(robot.position(qs) - task.position) <= task.tol:
                level2.append((task.orientation_cost(qs)[0], 0, qs))
            continue

        def full(x, qs=qs):
            q = qs.copy()
            q[opt] = x
            return q

        def fun(x, full=full):
            c, g = task.orientation_cost(full(x))
            return c, g[opt]

        cons = {
            "type": "eq",
            "fun": lambda x, full=full: robot.position(full(x)) - task.position,
            "jac": lambda x, full=full: robot.jacobian(full(x))[:3][:, opt],
        }
        try:
            res = minimize(
                fun,
                qs[opt],
                jac=True,
                method="SLSQP",
                bounds=list(zip(lo[opt], hi[opt], strict=True)),
                constraints=[cons],
                options={"ftol": 1e-13, "maxiter": 100},
            )
            qx = full(np.clip(res.x, lo[opt], hi[opt]))
            nit = int(res.nit)
        except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - defensive
            qx, nit = qs, 0
        qx = _canonical(robot, geo, task, _polish_position(task, qx, free, lo, hi), free)
        if np.linalg.norm(robot.position(qx) - task.position) <= task.tol:
            level2.append((task.orientation_cost(qx)[0], nit, qx))
    if level2:
        c, nit, q = min(level2, key=lambda t: t[0])
        sol = _finish(
            robot,
            geo,
            task,
            q,
            method="numeric",
            reason_ok="",
            iterations=nit,
            starts=nstarts,
            locked=locked,
            reason_fail="",
        )
        return _with_reason(robot, sol, nstarts)

    # level 3: nearest reachable position; the bounds are active there, so the best few
    # damped-least-squares results are refined by a bounded quasi-Newton (L-BFGS-B)
    def dist2(x, qs):
        q = qs.copy()
        q[free] = x
        e = robot.position(q) - task.position
        return float(e @ e), 2.0 * robot.jacobian(q)[:3][:, free].T @ e

    ranked = sorted(pos_starts, key=lambda qs: dist2(qs[free], qs)[0])[:3]
    best = None
    for qs in ranked:
        res = minimize(
            dist2,
            qs[free],
            args=(qs,),
            jac=True,
            method="L-BFGS-B",
            bounds=list(zip(lo[free], hi[free], strict=True)),
            options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 200},
        )
        qx = qs.copy()
        qx[free] = np.clip(res.x, lo[free], hi[free])
        qx = _canonical(robot, geo, task, qx, free)
        for cand in (qs, qx):
            d = float(np.linalg.norm(robot.position(cand) - task.position))
            if best is None or d < best[0]:
                best = (d, cand)
    assert best is not None
    sol = _finish(
        robot,
        geo,
        task,
        best[1],
        method="numeric",
        reason_ok="",
        reason_fail="",
        starts=nstarts,
        locked=locked,
    )
    return _with_reason(robot, sol, nstarts)


def _level_text(sol: IKSolution) -> str:
    g = sol.given_up
    parts = []
    if "position" in g:
        parts.append(f"position missed by {g['position']:.6g} m")
    for k in ("pitch", "yaw", "orientation"):
        if k in g:
            parts.append(f"{k} error {_deg(g[k])}")
    return ", ".join(parts)


def _with_reason(
    robot: Robot, sol: IKSolution, nstarts: int | None = None, prefix: str = ""
) -> IKSolution:
    lvl = {
        1: "level 1: position and orientation both met",
        2: "level 2: position exact, orientation given up",
        3: "level 3: position out of the locked robot's reach, nearest reachable position",
    }[sol.level]
    txt = prefix + lvl
    if sol.level > 1:
        txt += f" ({_level_text(sol)})"
    if nstarts:
        txt += f"; numeric from {nstarts} starts"
    if not sol.within_limits:
        txt += "; " + _violation_text(limit_violations(robot, sol.q))
    return replace(sol, reason=txt)


# ============================================================================ public solvers
def _prepare(robot, position, pitch, yaw, orientation, locked, branch):
    if not isinstance(robot, Robot):
        raise ValueError(f"robot: expected a faultarm.Robot, got {type(robot).__name__}")
    p = _check_position(position)
    pitch = _finite_scalar(pitch, "pitch")
    yaw = _finite_scalar(yaw, "yaw")
    R = _check_orientation(orientation)
    lk = _check_locked(robot, locked)
    br = _check_branch(branch)
    geo = arm_geometry(robot)
    if geo is None and (pitch is not None or yaw is not None):
        raise ValueError(
            f"pitch/yaw: defined for the paper5 structure only ({robot.name}: "
            f"{_structure_problem(robot)}); give orientation=R (3, 3) or leave them None"
        )
    if R is not None and (pitch is not None or yaw is not None):
        raise ValueError("orientation: give either pitch/yaw or orientation, not both")
    return p, pitch, yaw, R, lk, br, geo


def inverse_kinematics(
    robot: Robot,
    position,
    pitch: float | None = None,
    yaw: float | None = None,
    *,
    locked: Mapping[int, float] | None = None,
    branch: int | str = 1,
    seed: int = 0,
    orientation=None,
    method: str = "auto",
    q0=None,
    n_starts: int = 8,
    max_iter: int = 200,
    tol: float = DEFAULT_TOL,
) -> IKSolution:
    """Joint angles that put the end effector at ``position`` with the given orientation.

    Parameters
    ----------
    robot : Robot
    position : array_like, shape (3,)
        End-effector point (origin of the last frame) in the base frame (m).
    pitch : float, optional
        q2 + q3 + q4 (rad), the paper's q234 (paper5 structure only; see the module docstring
        for how it orients the tool axis). None leaves it free (numerical solver).
    yaw : float, optional
        q5 (rad) (paper5 structure only). None leaves it free.
    locked : mapping {joint (1-based): angle (rad)}, optional
        Joints held at fixed angles. The task is then served by priority, see
        :func:`locked_configuration` (which this delegates to).
    branch : {+1, -1, "down", "up", "any"}
        Closed-form branch: +1 keeps q3 + θ3 ≥ 0 (the paper's choice, default). For the
        numerical solver a preference among the converged solutions.
    seed : int
        Seed of the numpy Generator drawing the numerical solver's random starts.
    orientation : array_like, shape (3, 3), optional
        Full target rotation of the last frame (any robot; numerical solver).
    method : {"auto", "closed-form", "numeric"}
        "auto": the closed form for the paper5 structure with pitch given and no locked joint,
        the numerical solver otherwise.
    q0 : array_like, shape (n,), optional
        First start of the numerical solver (random starts follow); on the joint-1 axis it
        also fixes the otherwise free q1 (and q5 when yaw is None).
    n_starts : int
        Random starts of the numerical solver (uniform within the limits).
    max_iter : int
        Iterations per start of the numerical solver.
    tol : float
        Success tolerance on the measured position error (m) and orientation errors (rad).

    Returns
    -------
    IKSolution
        ``success`` False with a ``reason`` naming the violated joint (1-based) and bound in
        degrees, or the distance (m) by which the target is out of reach.

    Raises
    ------
    ValueError
        For invalid input, naming the argument (NaN or infinite position, pitch, yaw, locked
        angle; wrong shapes; pitch/yaw for a robot without the paper5 structure).
    """
    p, pitch, yaw, R, lk, br, geo = _prepare(
        robot, position, pitch, yaw, orientation, locked, branch
    )
    if lk:
        return locked_configuration(
            robot,
            p,
            pitch,
            yaw,
            locked=lk,
            branch=br,
            seed=seed,
            orientation=R,
            method=method,
            q0=q0,
            n_starts=n_starts,
            max_iter=max_iter,
            tol=tol,
        )
    if method not in ("auto", "closed-form", "numeric"):
        raise ValueError(f"method: expected 'auto', 'closed-form' or 'numeric', got {method!r}")
    task = _Task(robot, geo, p, pitch, yaw, R, tol)
    hint = _hint(robot, q0)
    closed_ok = geo is not None and pitch is not None and R is None
    if method == "closed-form" and not closed_ok:
        raise ValueError(
            "method: no closed form for this task ("
            + (f"{_structure_problem(robot)}" if geo is None else "pitch not given")
            + ")"
        )
    if closed_ok and method != "numeric":
        return _closed_form(robot, geo, task, br, hint)
    extra = []
    if geo is not None and pitch is not None:
        cf = _closed_form(robot, geo, task, br, hint)
        extra.append(cf.q)
    best, _ = _numeric(
        robot,
        geo,
        task,
        locked={},
        branch=br,
        seed=seed,
        n_starts=n_starts,
        max_iter=max_iter,
        q0=q0 if q0 is None else np.asarray(q0, float),
        extra_starts=[] if method == "numeric" else extra,
    )
    return best


def _hint(robot: Robot, q0) -> np.ndarray:
    lo, hi = robot.lower_limits, robot.upper_limits
    if q0 is None:
        return np.clip(np.zeros(robot.n), lo, hi)
    q = np.asarray(q0, dtype=float)
    if q.shape != (robot.n,) or not np.all(np.isfinite(q)):
        raise ValueError(f"q0: expected finite shape ({robot.n},), got {q.shape}")
    return q.copy()


def solve_or_raise(
    robot: Robot, position, pitch=None, yaw=None, *, accept_level: int = 1, **kwargs
) -> IKSolution:
    """:func:`inverse_kinematics`, raising :class:`~faultarm.errors.IKError` on failure.

    Parameters
    ----------
    accept_level : int
        With locked joints, the worst accommodation level accepted (1: the full task; 2:
        position exact; 3: anything). Without locked joints only level 1 is a success.
    **kwargs
        As :func:`inverse_kinematics`.

    Raises
    ------
    IKError
        (a ``ValueError``) with the solution's reason.
    """
    sol = inverse_kinematics(robot, position, pitch, yaw, **kwargs)
    ok = sol.success or (sol.locked and sol.level <= accept_level and sol.within_limits)
    if not ok:
        raise IKError(f"inverse kinematics failed: {sol.reason}")
    return sol


def locked_configuration(
    robot: Robot,
    position,
    pitch: float | None = None,
    yaw: float | None = None,
    *,
    locked: Mapping[int, float],
    branch: int | str = 1,
    seed: int = 0,
    orientation=None,
    method: str = "auto",
    q0=None,
    n_starts: int = 8,
    max_iter: int = 200,
    tol: float = DEFAULT_TOL,
) -> IKSolution:
    """The alternative configuration with joints locked: the task served by priority.

    The levels, in order (the first one the locked robot can reach within its limits):

    1. position and orientation both (``success`` True);
    2. position exactly (to ``tol``), the orientation error as small as possible, pitch first
       then yaw (for the paper5 structure they are decoupled: yaw is q5 alone and position
       and pitch do not depend on q5, so "pitch, then yaw" is exact);
    3. the nearest reachable position (distance in ``given_up["position"]``).

    Methods. For the paper5 structure with one of joints 2, 3, 4 locked the exact-position set
    (pitch free) is discrete: the wrist point ``W(φ) = P - τ e^{iφ}`` moves on a circle of
    radius ``|τ|`` around the target as the pitch varies, and the locked chain puts it on a
    second circle (joint 3 locked: radius ``|d3 + d4 e^{iq3}|`` around joint 2; joint 2
    locked: radius d4 around the elbow; joint 4 locked: a 2-link chain with a rigid
    forearm-plus-hand). The intersections are solved exactly for both joint-1 candidates
    (front, back) and every candidate within the limits is compared; the one with the smallest
    pitch error is returned (ties: front reach, then ``branch``). Joint 5 locked: the healthy
    closed form with yaw = the locked angle. Everything else (joint 1 locked, several joints,
    other robots, or no exact-position solution within the limits) goes to the numerical
    solver: damped least squares for level 1, SLSQP (position as an equality constraint,
    joint bounds) for level 2, damped least squares on the position for level 3.

    Parameters
    ----------
    robot, position, pitch, yaw, branch, seed, orientation, q0, n_starts, max_iter, tol
        As :func:`inverse_kinematics`.
    locked : mapping {joint (1-based): angle (rad)}
        Angles within the joints' limits (a ValueError otherwise).
    method : {"auto", "numeric", "closed-form"}
        "numeric" skips the closed forms; "closed-form" raises a ValueError when the case has
        none.

    Returns
    -------
    IKSolution
        With ``level``, ``given_up`` (numbers) and a ``reason`` stating both.
    """
    p, pitch, yaw, R, lk, br, geo = _prepare(
        robot, position, pitch, yaw, orientation, locked, branch
    )
    if not lk:
        raise ValueError("locked: no joint locked (use inverse_kinematics)")
    if method not in ("auto", "numeric", "closed-form"):
        raise ValueError(f"method: expected 'auto' or 'numeric', got {method!r}")
    task = _Task(robot, geo, p, pitch, yaw, R, tol)
    hint = _hint(robot, q0)
    for j, a in lk.items():
        hint[j - 1] = a
    closed = geo is not None and R is None and len(lk) == 1 and method != "numeric"
    extra = []
    if closed:
        ((j, a),) = lk.items()
        sol = None
        if j in (2, 3, 4):
            sol = _locked_planar(robot, geo, task, j, a, br, hint)
        elif j == 5 and pitch is not None:
            t5 = _Task(robot, geo, p, pitch, a, None, tol)
            cf = _closed_form(robot, geo, t5, br, hint)
            if cf.success:
                sol = _finish(
                    robot,
                    geo,
                    task,
                    cf.q,
                    method="closed-form (joint 5 locked)",
                    reason_ok="",
                    locked=lk,
                )
            extra.append(cf.q)
        if sol is not None:
            return _with_reason(robot, sol, prefix=f"{sol.method}: ")
    if method == "closed-form":
        raise ValueError("method: no closed form for this locked-joint case")
    if geo is not None and pitch is not None:
        cf = _closed_form(robot, geo, _Task(robot, geo, p, pitch, yaw, None, tol), br, hint)
        extra.append(cf.q)
    return _numeric_priority(
        robot,
        geo,
        task,
        locked=lk,
        seed=seed,
        n_starts=n_starts,
        max_iter=max_iter,
        q0=hint,
        extra_starts=extra,
    )


def _locked_planar(robot, geo, task, j, a, branch, hint) -> IKSolution | None:
    """Exact-position candidates with joint j (2, 3 or 4) locked; None if none within limits."""
    lo, hi = robot.lower_limits, robot.upper_limits
    p = task.position
    yaw = task.yaw if task.yaw is not None else float(np.clip(hint[4], lo[4], hi[4]))
    cands, _ = _q1_candidates(geo, robot, p, hint[0])
    phi_free = geo.phi(task.pitch if task.pitch is not None else 0.0)
    found = []
    for q1, u, front in cands:
        pp = _planar_target(geo, p, u)
        sols, _ = _planar_solutions(geo, np.array([pp]), lock=(j, a), phi_free=phi_free)
        for q2, q3, q4 in sols:
            if not (np.isfinite(q2[0]) and np.isfinite(q3[0]) and np.isfinite(q4[0])):
                continue
            q = _into_limits(np.array([q1, q2[0], q3[0], q4[0], yaw]), lo, hi)
            q[j - 1] = a
            if limit_violations(robot, q):
                continue
            perr = 0.0 if task.pitch is None else abs(_wrapf(q[1:4].sum() - task.pitch))
            sign = 1 if q[2] + geo.theta_offsets[2] >= 0 else -1
            pref = 0 if branch not in (1, -1) or sign == branch else 1
            found.append((round(perr, 12), 0 if front else 1, pref, q))
    if not found:
        return None
    found.sort(key=lambda t: t[:3])
    q = found[0][3]
    sol = _finish(
        robot,
        geo,
        task,
        q,
        method=f"closed-form (joint {j} locked)",
        reason_ok="",
        locked={j: a},
        details={"candidates": len(found), "candidate_pitch_errors": [f[0] for f in found]},
    )
    return sol


# ============================================================================ the paper's cases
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


# ============================================================================ operating point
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


# ============================================================================ redundancy
@dataclass(frozen=True)
class JointFailureCapability:
    """What the arm can still do, locally, with one joint locked (its Jacobian column removed).

    Attributes
    ----------
    joint : int or None
        Locked joint (1-based); None for the healthy arm.
    task : str
        "position", "position+pitch" or "position+orientation".
    task_dim : int
        Rows of the task Jacobian.
    rank : int
        Rank of the (post-failure) task Jacobian (singular values > 1e-9 σ_max).
    sigma_min : float
        Its task_dim-th singular value (0 when it has fewer columns than rows).
    manipulability : float
        Product of its task_dim largest singular values, sqrt(det(J Jᵀ)) when defined (mixed
        units: m and rad).
    relative_manipulability : float
        manipulability / the healthy arm's (nan if the healthy one is 0).
    survives : bool
        rank == task_dim: every task velocity is still possible with the joint locked.
    """

    joint: int | None
    task: str
    task_dim: int
    rank: int
    sigma_min: float
    manipulability: float
    relative_manipulability: float
    survives: bool


@dataclass(frozen=True)
class RedundancyReport:
    """Post-failure Jacobians of every joint at a configuration, for several tasks.

    Attributes
    ----------
    q : ndarray, shape (n,)
    healthy : dict {task: JointFailureCapability}
    failures : tuple of JointFailureCapability
        One per (joint, task), joints in order.
    """

    q: np.ndarray
    healthy: dict[str, JointFailureCapability]
    failures: tuple[JointFailureCapability, ...]

    def survivors(self, task: str) -> list[int]:
        """Joints (1-based) whose failure the task survives (locally)."""
        return [f.joint for f in self.failures if f.task == task and f.survives]  # type: ignore[misc]

    def get(self, joint: int, task: str) -> JointFailureCapability:
        """The capability with ``joint`` (1-based) locked for ``task``."""
        for f in self.failures:
            if f.joint == joint and f.task == task:
                return f
        raise KeyError((joint, task))

    def table(self) -> str:
        """A plain-text table."""
        rows = ["joint  task                   rank/dim  sigma_min   w_rel     survives"]
        for t, h in self.healthy.items():
            rows.append(
                f"  -    {t:<22} {h.rank}/{h.task_dim}       {h.sigma_min:9.4g}   {1.0:7.4f}   yes"
            )
        for f in self.failures:
            rows.append(
                f"  {f.joint}    {f.task:<22} {f.rank}/{f.task_dim}       {f.sigma_min:9.4g}   "
                f"{f.relative_manipulability:7.4f}   {'yes' if f.survives else 'no'}"
            )
        return "\n".join(rows)


def _capability(J: np.ndarray, joint, task, healthy_w) -> JointFailureCapability:
    m = J.shape[0]
    s = np.linalg.svd(J, compute_uv=False) if J.size else np.zeros(0)
    smax = s[0] if s.size else 0.0
    rank = int(np.sum(s > 1e-9 * max(smax, 1e-300))) if s.size else 0
    if J.shape[1] >= m:
        sig = float(s[m - 1])
        w = float(np.prod(s[:m]))
    else:
        sig = 0.0
        w = 0.0
    rel = (
        w / healthy_w
        if healthy_w and healthy_w > 0
        else (1.0 if healthy_w is None else float("nan"))
    )
    return JointFailureCapability(joint, task, m, rank, sig, w, rel, rank == m)


def redundancy_analysis(robot: Robot, q, tasks=None) -> RedundancyReport:
    """For each joint, the post-failure Jacobian at ``q`` (its column removed).

    Parameters
    ----------
    robot : Robot
    q : array_like, shape (n,)
        Configuration (rad).
    tasks : sequence of str, optional
        Among "position" (J rows 0-2), "position+pitch" (paper5 structure: position rows and
        the pitch row d(q2+q3+q4)/dq = (0, 1, 1, 1, 0)) and "position+orientation" (all six
        rows). Default: position and position+pitch for the paper5 structure, position and
        position+orientation otherwise.

    Returns
    -------
    RedundancyReport
        For paper5 at the operating point: the position task survives a failure of joint 2, 3,
        4 or 5, not of joint 1; position+pitch survives only joint 5.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.n,) or not np.all(np.isfinite(q)):
        raise ValueError(f"q: expected finite shape ({robot.n},), got {q.shape}")
    geo = arm_geometry(robot)
    if tasks is None:
        tasks = (
            ("position", "position+pitch")
            if geo is not None
            else ("position", "position+orientation")
        )
    J6 = robot.jacobian(q)
    mats = {}
    for t in tasks:
        if t == "position":
            mats[t] = J6[:3]
        elif t == "position+pitch":
            if geo is None:
                raise ValueError("tasks: 'position+pitch' needs the paper5 structure")
            row = np.zeros((1, robot.n))
            row[0, 1:4] = 1.0
            mats[t] = np.vstack([J6[:3], row])
        elif t == "position+orientation":
            mats[t] = J6
        else:
            raise ValueError(f"tasks: unknown task {t!r}")
    healthy = {t: _capability(J, None, t, None) for t, J in mats.items()}
    fails = []
    for j in range(robot.n):
        for t, J in mats.items():
            Jr = np.delete(J, j, axis=1)
            fails.append(_capability(Jr, j + 1, t, healthy[t].manipulability))
    return RedundancyReport(q.copy(), healthy, tuple(fails))


# ============================================================================ workspace
def planar_reachable(
    robot: Robot,
    radial,
    height,
    *,
    locked: Mapping[int, float] | None = None,
    angle_step: float = 0.25 * DEG,
) -> np.ndarray:
    """Which points of the arm plane the end effector reaches (pitch free), within the limits.

    Parameters
    ----------
    robot : Robot
        paper5 structure.
    radial, height : array_like, same shape
        Signed distance u from the joint-1 axis in the arm plane (negative: behind it) and
        height z in the base frame (m).
    locked : mapping {joint: angle}, optional
        At most one joint. Joints 1 and 5 do not move the end effector in the arm plane, so
        locking them leaves the planar set unchanged (locking joint 1 fixes the plane itself).
    angle_step : float
        For the healthy arm: the set is the union over q4 of the (exact) joint-4-locked sets,
        with q4 on a grid of this step (rad) over its limits.

    Returns
    -------
    ndarray of bool, the shape of ``radial``
        Exact for a locked joint 2, 3 or 4 (circle intersections within the limits); for the
        healthy arm exact up to the q4 grid (it can only miss thin slivers at the boundary).
    """
    geo = arm_geometry(robot)
    if geo is None:
        raise ValueError(
            f"robot: planar workspace needs the paper5 structure ({_structure_problem(robot)})"
        )
    lk = _check_locked(robot, locked)
    if len(lk) > 1:
        raise ValueError("locked: at most one joint for the planar workspace")
    u = np.asarray(radial, dtype=float)
    z = np.asarray(height, dtype=float)
    p = (u + 1j * (z - geo.shoulder_height)).ravel()
    lo, hi = robot.lower_limits, robot.upper_limits
    planar = {j: a for j, a in lk.items() if j in (2, 3, 4)}

    def feasible(j, a):
        ok = np.zeros(p.shape, dtype=bool)
        sols, _ = _planar_solutions(geo, p, lock=(j, a), phi_free=0.0)
        for q2, q3, q4 in sols:
            good = np.isfinite(q2) & np.isfinite(q3) & np.isfinite(q4)
            for k, qk in ((1, q2), (2, q3), (3, q4)):
                qq = _into_limits(np.where(np.isfinite(qk), qk, 0.0), lo[k], hi[k])
                good &= (qq >= lo[k] - LIMIT_TOL) & (qq <= hi[k] + LIMIT_TOL)
            ok |= good
        return ok

    if planar:
        ((j, a),) = planar.items()
        out = feasible(j, a)
    else:
        nstep = max(2, int(math.ceil((hi[3] - lo[3]) / angle_step)) + 1)
        out = np.zeros(p.shape, dtype=bool)
        for a in np.linspace(lo[3], hi[3], nstep):
            out |= feasible(4, float(a))
    return out.reshape(u.shape)


@dataclass(frozen=True)
class WorkspaceSlice:
    """The reachable set of end-effector positions in the arm plane, healthy and locked.

    Attributes
    ----------
    radial : ndarray, shape (nu,)
        Cell centres: signed distance from the joint-1 axis (m).
    height : ndarray, shape (nz,)
        Cell centres: height (m).
    healthy, reduced : ndarray of bool, shape (nz, nu)
        Cell centre reachable by the healthy arm / with the joint locked (pitch free, within
        the limits).
    cell : float
        Cell size (m).
    healthy_area, reduced_area : float
        Areas (m²): reachable cells × cell².
    locked : dict {joint: angle (rad)}
    shoulder : tuple of float
        (u, z) of joint 2 (m).
    """

    radial: np.ndarray
    height: np.ndarray
    healthy: np.ndarray
    reduced: np.ndarray
    cell: float
    healthy_area: float
    reduced_area: float
    locked: dict[int, float]
    shoulder: tuple[float, float]

    @property
    def area_ratio(self) -> float:
        """reduced_area / healthy_area."""
        return self.reduced_area / self.healthy_area if self.healthy_area > 0 else float("nan")

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(u_min, u_max, z_min, z_max) of the grid's outer edges (m), for imshow."""
        h = self.cell / 2
        return (self.radial[0] - h, self.radial[-1] + h, self.height[0] - h, self.height[-1] + h)

    def points(self, which: str = "reduced") -> np.ndarray:
        """Reachable cell centres (k, 2): (u, z) (m)."""
        mask = self.reduced if which == "reduced" else self.healthy
        uu, zz = np.meshgrid(self.radial, self.height)
        return np.column_stack([uu[mask], zz[mask]])


def reduced_workspace(
    robot: Robot, locked: Mapping[int, float], *, cell: float = 0.02, angle_step: float = 0.5 * DEG
) -> WorkspaceSlice:
    """The reduced workspace in the arm plane with one joint locked, and the healthy one.

    Parameters
    ----------
    robot : Robot
        paper5 structure.
    locked : mapping {joint (1-based): angle (rad)}
        One joint.
    cell : float
        Grid cell (m); a cell counts as reachable when its centre is
        (:func:`planar_reachable`), so the areas converge as ``cell`` → 0.
    angle_step : float
        q4 grid step for the healthy set (rad).

    Returns
    -------
    WorkspaceSlice
    """
    geo = arm_geometry(robot)
    if geo is None:
        raise ValueError(
            f"robot: planar workspace needs the paper5 structure ({_structure_problem(robot)})"
        )
    if not (cell > 0 and math.isfinite(cell)):
        raise ValueError(f"cell: must be positive, got {cell}")
    lk = _check_locked(robot, locked)
    R = geo.reach + abs(geo.shoulder_offset) + cell
    nu = int(math.ceil(2 * R / cell))
    u = (np.arange(nu) - (nu - 1) / 2) * cell + geo.shoulder_offset
    z = (np.arange(nu) - (nu - 1) / 2) * cell + geo.shoulder_height
    uu, zz = np.meshgrid(u, z)
    healthy = planar_reachable(robot, uu, zz, angle_step=angle_step)
    reduced = (
        planar_reachable(robot, uu, zz, locked=lk, angle_step=angle_step)
        if any(j in (2, 3, 4) for j in lk)
        else healthy.copy()
    )
    # the locked set is a subset of the healthy one; the q4 grid of the healthy set can miss a
    # sliver that the exact locked set contains, so those cells are counted as healthy too
    healthy = healthy | reduced
    a = cell * cell
    return WorkspaceSlice(
        u,
        z,
        healthy,
        reduced,
        cell,
        float(healthy.sum() * a),
        float(reduced.sum() * a),
        lk,
        (geo.shoulder_offset, geo.shoulder_height),
    )
