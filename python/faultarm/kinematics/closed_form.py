"""The paper's closed-form inverse kinematics (section 3.1), generalised to the MDH parameters of
any robot with the paper5 structure, and the exact planar solutions it is built from.

Joint 1 turns the arm plane towards the target (front and back reach); in the plane the task is
a two-link chain to the wrist point (two branches), or, with one of joints 2, 3, 4 locked and the
pitch free, the intersection of two circles (:func:`_planar_solutions`, also used by
:mod:`~faultarm.kinematics.locked` and :mod:`~faultarm.kinematics.workspace`).
"""

from __future__ import annotations

import math

import numpy as np

from faultarm.kinematics.geometry import (
    ArmGeometry,
    _deg,
    _into_limits,
    _violation_text,
    _wrapf,
    limit_violations,
)
from faultarm.kinematics.solution import IKSolution, _finish
from faultarm.robot import Robot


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
