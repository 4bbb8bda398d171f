"""The inverse-kinematics task: the user's input checked and named, and the residual blocks
and orientation cost the solvers work on.

Every check raises a ``ValueError`` naming the argument (``position``, ``pitch``, ``locked[3]``,
...), so a bad input never reaches a solver.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from faultarm.kinematics.geometry import (
    LIMIT_TOL,
    _deg,
    _into_limits,
    _structure_problem,
    _wrapf,
    arm_geometry,
)
from faultarm.robot import Robot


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


def _hint(robot: Robot, q0) -> np.ndarray:
    lo, hi = robot.lower_limits, robot.upper_limits
    if q0 is None:
        return np.clip(np.zeros(robot.n), lo, hi)
    q = np.asarray(q0, dtype=float)
    if q.shape != (robot.n,) or not np.all(np.isfinite(q)):
        raise ValueError(f"q0: expected finite shape ({robot.n},), got {q.shape}")
    return q.copy()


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
            # imported here: scipy.spatial takes about 0.25 s to import and only a full-rotation
            # task needs it
            from scipy.spatial.transform import Rotation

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
