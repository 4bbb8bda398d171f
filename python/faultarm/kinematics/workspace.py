"""The reachable workspace in the arm plane, healthy and with a joint locked (pitch free, within
the limits): exact membership by the planar closed forms, and its area on a grid.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from faultarm.kinematics.closed_form import _planar_solutions
from faultarm.kinematics.geometry import (
    DEG,
    LIMIT_TOL,
    _into_limits,
    _structure_problem,
    arm_geometry,
)
from faultarm.kinematics.task import _check_locked
from faultarm.robot import Robot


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
