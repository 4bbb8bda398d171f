"""Kinematic redundancy after a joint failure: the post-failure Jacobian (the locked joint's
column removed) of every joint, its rank and manipulability, for several tasks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from faultarm.kinematics.geometry import arm_geometry
from faultarm.robot import Robot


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
