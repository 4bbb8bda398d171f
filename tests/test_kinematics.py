"""Inverse kinematics, operating point, locked-joint accommodation, redundancy and workspace.

Every check measures with the robot's own forward kinematics (``Robot.fk``, ``frames``,
``jacobian`` of the Rust core), never with the numbers the solver reports about itself. The
brute-force reference for the locked-joint cases uses only ``fk``/``jacobian`` and Newton's
method from a grid of starts, not the planar geometry of ``faultarm.kinematics``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

import faultarm
from faultarm import kinematics as K
from faultarm.errors import IKError

DEG = math.pi / 180.0


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def random_q(robot, rng, margin=1e-3):
    return rng.uniform(robot.lower_limits + margin, robot.upper_limits - margin)


def task_of(robot, q):
    """(position, pitch, yaw) of a configuration of the paper5 structure."""
    return robot.position(q), float(q[1:4].sum()), float(q[4])


def rotation_for(robot, q1, pitch, yaw):
    """Rotation of the last frame for joint 1 at q1, the pitch and the yaw (by FK)."""
    return robot.fk(np.array([q1, 0.0, 0.0, pitch, yaw]))[:3, :3]


def assert_task_met(robot, q, position, pitch, yaw, tol=1e-9):
    """Position to tol (m) and the full rotation of (q1, pitch, yaw) to tol, by FK."""
    T = robot.fk(q)
    assert np.linalg.norm(T[:3, 3] - position) < tol
    R = rotation_for(robot, q[0], pitch, yaw)
    assert np.abs(T[:3, :3] - R).max() < tol


def modified_robot(paper5, limits=(-170.0, 170.0)):
    """paper5 with every MDH parameter the structure allows changed (offsets, signs)."""
    d = paper5.to_dict()
    j = d["joints"]
    j[0].update(d=0.05, theta_deg=10.0)
    j[1].update(alpha_deg=-90.0, d=0.1, r=0.03, theta_deg=-20.0)
    j[2].update(r=-0.01, d=0.35, theta_deg=15.0)
    j[3].update(r=0.02, d=0.28, theta_deg=5.0)
    j[4].update(alpha_deg=-90.0, d=0.04, r=0.15, theta_deg=30.0)
    for jj in j:
        jj["limits_deg"] = list(limits)
    return faultarm.Robot.from_dict(d, "modified paper5")


def generic_robot(paper5):
    """A 5-joint arm without the paper5 structure (joint 3 not parallel to joint 2)."""
    d = paper5.to_dict()
    d["joints"][2]["alpha_deg"] = 90.0
    d["joints"][3]["r"] = 0.05
    return faultarm.Robot.from_dict(d, "generic")


# ------------------------------------------------------------------------ conventions
def test_paper5_structure_and_geometry(paper5):
    geo = K.arm_geometry(paper5)
    assert geo is not None and geo.is_plain
    assert (geo.shoulder_height, geo.upper_arm, geo.forearm, geo.hand) == (0.81, 0.32, 0.32, 0.2)
    assert K.arm_geometry(generic_robot(paper5)) is None


def test_pitch_convention_on_the_tool_axis(paper5):
    """z5 = (sin(pitch) cos q1, sin(pitch) sin q1, -cos(pitch)): pitch 0 points down."""
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = random_q(paper5, rng)
        p = q[1:4].sum()
        z5 = paper5.fk(q)[:3, 2]
        np.testing.assert_allclose(
            z5,
            [math.sin(p) * math.cos(q[0]), math.sin(p) * math.sin(q[0]), -math.cos(p)],
            atol=1e-12,
        )
        pm, ym = K.tool_pitch_yaw(paper5, q)
        assert abs(wrap(pm - p)) < 1e-12 and abs(wrap(ym - q[4])) < 1e-12
    # the operating point: tool down, tilted 10° outwards
    z5 = paper5.fk(paper5.configurations["operating_point"])[:3, 2]
    assert math.degrees(math.acos(-z5[2])) == pytest.approx(10.0, abs=1e-9)


def test_planar_geometry_matches_fk_on_offset_robot(paper5):
    rob = modified_robot(paper5)
    geo = K.arm_geometry(rob)
    assert geo is not None and geo.plane_sign == -1 and geo.lateral_offset != 0
    rng = np.random.default_rng(2)
    for _ in range(30):
        q = random_q(rob, rng)
        *_, ee = geo.planar_chain(q[1], q[2], q[3])
        uv, _, _ = K.arm_plane_coordinates(rob, q)
        assert abs(complex(uv[-1, 0], uv[-1, 1] - geo.shoulder_height) - ee) < 1e-12


def test_mdh_rotations_rebuild_the_frames(paper5):
    """Frame i = frame i-1 · Rot_x(alpha_i) Trans_x(d_i) Rot_z(theta_i + q_i) Trans_z(r_i), with
    the geometry's rot_x, rot_z, against the core's frames (also on the offset robot)."""
    assert K._rot_x is K.rot_x and K._rot_z is K.rot_z  # the old private names still work
    for rob in (paper5, modified_robot(paper5)):
        joints = rob.to_dict()["joints"]
        rng = np.random.default_rng(40)
        for _ in range(10):
            q = random_q(rob, rng)
            T = np.eye(4)
            frames = rob.frames(q)
            for i, j in enumerate(joints):
                step = np.eye(4)
                alpha, theta = math.radians(j["alpha_deg"]), math.radians(j["theta_deg"])
                step[:3, :3] = K.rot_x(alpha) @ K.rot_z(theta + q[i])
                along_x = K.rot_x(alpha) @ np.array([j["d"], 0.0, 0.0])
                step[:3, 3] = along_x + step[:3, :3] @ np.array([0.0, 0.0, j["r"]])
                T = T @ step
                np.testing.assert_allclose(T, frames[i], atol=1e-12)
    for a in (0.3, -2.0):
        for R in (K.rot_x(a), K.rot_z(a)):
            np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)
            assert np.linalg.det(R) == pytest.approx(1.0)
            assert np.trace(R) == pytest.approx(1 + 2 * math.cos(a))


def test_task_jacobian_and_orientation_gradient_match_finite_differences(paper5):
    """The solvers' residual blocks e = target - actual have d e/dq = -J, and the smooth
    orientation cost that SLSQP minimises has the gradient it reports (central differences,
    step 1e-6)."""
    from faultarm.kinematics.task import _Task

    h = 1e-6
    rng = np.random.default_rng(41)
    geo = K.arm_geometry(paper5)
    for _ in range(5):
        q = random_q(paper5, rng)
        target = random_q(paper5, rng)
        R = paper5.fk(target)[:3, :3]
        task = _Task(paper5, geo, paper5.position(target), 0.3, -0.2, None, 1e-9)
        full = _Task(paper5, geo, paper5.position(target), None, None, R, 1e-9)
        for name, e, J in task.blocks(q):
            fd = np.empty((len(e), paper5.n))
            for k in range(paper5.n):
                dq = np.zeros(paper5.n)
                dq[k] = h
                ep = dict((b[0], b[1]) for b in task.blocks(q + dq))[name]
                em = dict((b[0], b[1]) for b in task.blocks(q - dq))[name]
                fd[:, k] = (ep - em) / (2 * h)
            np.testing.assert_allclose(-fd, J, atol=1e-7, err_msg=name)
        for tk in (task, full):
            c, g = tk.orientation_cost(q)
            fd = np.array(
                [
                    (tk.orientation_cost(q + h * e)[0] - tk.orientation_cost(q - h * e)[0])
                    / (2 * h)
                    for e in np.eye(paper5.n)
                ]
            )
            assert c >= 0.0
            np.testing.assert_allclose(g, fd, atol=1e-7)


# ------------------------------------------------------------------------ closed form
def test_round_trip_both_branches(paper5):
    rng = np.random.default_rng(3)
    n_other_ok = 0
    for _ in range(150):
        q = random_q(paper5, rng)
        P, pitch, yaw = task_of(paper5, q)
        own = 1 if q[2] >= 0 else -1
        for br in (own, -own):
            s = K.inverse_kinematics(paper5, P, pitch, yaw, branch=br)
            if br == own:
                assert s.success, s.reason
            if s.success:
                assert s.branch == br and s.method == "closed-form"
                assert paper5.within_limits(s.q, 1e-10)
                assert_task_met(paper5, s.q, P, pitch, yaw)
                n_other_ok += br != own
            else:  # the other branch may leave the limits: the reason says where
                assert "joint" in s.reason and "limit" in s.reason and "°" in s.reason
                assert not s.within_limits
    assert n_other_ok > 20  # both branches really exercised


def test_ik_of_fk_returns_q(paper5):
    rng = np.random.default_rng(4)
    for _ in range(200):
        q = random_q(paper5, rng)
        if abs(q[2]) < 1 * DEG:  # acos is ill-conditioned at a stretched elbow
            continue
        s = K.inverse_kinematics(paper5, *task_of(paper5, q), branch=1 if q[2] > 0 else -1)
        assert s.success
        np.testing.assert_allclose(s.q, q, atol=1e-8)


def test_closed_form_for_the_robots_actual_geometry(paper5):
    """Offsets, theta offsets and alpha signs are read from the MDH parameters."""
    rob = modified_robot(paper5)
    rng = np.random.default_rng(5)
    for _ in range(100):
        q = random_q(rob, rng)
        P, pitch, yaw = task_of(rob, q)
        s = K.inverse_kinematics(rob, P, pitch, yaw, branch="any", method="closed-form")
        assert s.success, s.reason
        T = rob.fk(s.q)
        assert np.linalg.norm(T[:3, 3] - P) < 1e-9
        pm, ym = K.tool_pitch_yaw(rob, s.q)
        assert abs(wrap(pm - pitch)) < 1e-9 and abs(wrap(ym - yaw)) < 1e-9
        assert s.position_error == pytest.approx(np.linalg.norm(T[:3, 3] - P), abs=1e-15)


def test_branch_names(paper5):
    P, pitch, yaw = task_of(paper5, paper5.configurations["operating_point"])
    down = K.inverse_kinematics(paper5, P, pitch, yaw, branch="down")
    up = K.inverse_kinematics(paper5, P, pitch, yaw, branch="up")
    assert down.branch == 1 and down.q[2] > 0
    assert up.q[2] < 0
    # elbow (joint 3) below / above the line from joint 2 to joint 4, by the frames
    for s, below in ((down, True), (up, False)):
        f = paper5.frames(s.q)
        a, e, w = f[1, :3, 3], f[2, :3, 3], f[3, :3, 3]
        z_line = a[2] + (w[2] - a[2]) * np.linalg.norm(e[:2] - a[:2]) / np.linalg.norm(
            w[:2] - a[:2]
        )
        assert (e[2] < z_line) == below
    with pytest.raises(ValueError, match="branch"):
        K.inverse_kinematics(paper5, P, pitch, yaw, branch=2)


# ------------------------------------------------------------------------ numerical solver
def test_closed_form_and_numeric_agree(paper5):
    rng = np.random.default_rng(6)
    for i in range(12):
        q = random_q(paper5, rng)
        task = task_of(paper5, q)
        num = K.inverse_kinematics(paper5, *task, method="numeric", seed=i)
        assert num.success and num.method == "numeric", num.reason
        assert_task_met(paper5, num.q, *task)
        cf = K.inverse_kinematics(paper5, *task, branch=num.branch)
        assert cf.success
        np.testing.assert_allclose(wrap(num.q - cf.q), 0.0, atol=1e-7)


def test_numeric_is_deterministic_for_a_seed(paper5):
    q = random_q(paper5, np.random.default_rng(7))
    a = K.inverse_kinematics(paper5, paper5.position(q), seed=3)
    b = K.inverse_kinematics(paper5, paper5.position(q), seed=3)
    assert a.success and np.array_equal(a.q, b.q)
    assert a.method == "numeric" and a.starts == b.starts and a.iterations == b.iterations
    assert np.linalg.norm(paper5.position(a.q) - paper5.position(q)) < 1e-9  # FK(IK(x)) = x
    assert paper5.within_limits(a.q, 1e-10)


def test_numeric_generic_robot_position_and_orientation(paper5):
    rob = generic_robot(paper5)
    rng = np.random.default_rng(8)
    for i in range(4):
        q = random_q(rob, rng)
        T = rob.fk(q)
        s = K.inverse_kinematics(rob, T[:3, 3], seed=i)
        assert s.success and np.linalg.norm(rob.position(s.q) - T[:3, 3]) < 1e-9
        s = K.inverse_kinematics(rob, T[:3, 3], orientation=T[:3, :3], seed=i)
        assert s.success
        T2 = rob.fk(s.q)
        assert np.linalg.norm(T2[:3, 3] - T[:3, 3]) < 1e-9
        assert np.abs(T2[:3, :3] - T[:3, :3]).max() < 1e-9
        assert rob.within_limits(s.q, 1e-10)
    with pytest.raises(ValueError, match="pitch"):
        K.inverse_kinematics(rob, T[:3, 3], 0.1, 0.0)
    with pytest.raises(ValueError, match="method"):
        K.inverse_kinematics(rob, T[:3, 3], method="closed-form")


# ------------------------------------------------------------------------ failures
def test_unreachable_target_reports_the_distance(paper5):
    P = np.array([1.5, 0.4, 0.9])
    pitch = 20 * DEG
    s = K.inverse_kinematics(paper5, P, pitch, 0.0)
    assert not s.success and s.level == 3
    # wrist point of the task, its distance from joint 2 beyond D3 + D4
    u = math.hypot(P[0], P[1])
    wrist = np.array([u - 0.2 * math.sin(pitch), P[2] - 0.81 + 0.2 * math.cos(pitch)])
    expected = np.linalg.norm(wrist) - 0.64
    assert f"out of reach by {expected:.6g} m" in s.reason
    with pytest.raises(IKError, match="out of reach") as e:
        K.solve_or_raise(paper5, P, pitch, 0.0)
    assert isinstance(e.value, ValueError)
    num = K.inverse_kinematics(paper5, P, pitch, 0.0, method="numeric")
    assert not num.success and "out of reach" in num.reason


def test_limit_violation_names_joint_and_bound(paper5):
    # reachable only with the shoulder below its -15° bound (both branches)
    P, pitch = np.array([0.3, 0.3, 0.2]), 0.1
    for br in (1, -1):
        s = K.inverse_kinematics(paper5, P, pitch, 0.0, branch=br)
        assert not s.success and not s.within_limits
        assert "joint 2" in s.reason and "lower limit -15.000°" in s.reason
        assert s.position_error < 1e-9  # the pose itself is exact, only the limit fails
        assert s.q[1] < paper5.lower_limits[1]
    num = K.inverse_kinematics(paper5, P, pitch, 0.0, method="numeric")
    assert not num.success and "joint 2" in num.reason and "-15.000°" in num.reason
    assert paper5.within_limits(num.q, 1e-10)
    with pytest.raises(IKError, match="joint 2"):
        K.solve_or_raise(paper5, P, pitch, 0.0)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"position": [np.nan, 0.0, 0.8]}, "position"),
        ({"position": [0.3, 0.0]}, "position"),
        ({"pitch": float("nan")}, "pitch"),
        ({"yaw": float("inf")}, "yaw"),
        ({"locked": {3: float("nan")}}, r"locked\[3\]"),
        ({"locked": {0: 0.0}}, "locked"),
        ({"locked": {6: 0.0}}, "locked"),
        ({"locked": {2: math.radians(120)}}, r"locked\[2\]"),
        ({"orientation": np.full((3, 3), np.nan), "pitch": None, "yaw": None}, "orientation"),
    ],
)
def test_invalid_inputs_name_the_argument(paper5, kwargs, name):
    args = {"position": [0.3, 0.5, 0.8], "pitch": 0.1, "yaw": 0.0, **kwargs}
    with pytest.raises(ValueError, match=name):
        K.inverse_kinematics(
            paper5, args.pop("position"), args.pop("pitch"), args.pop("yaw"), **args
        )


# ------------------------------------------------------------------------ operating point
def test_paper_operating_point(paper5):
    op = K.paper_operating_point(paper5)
    np.testing.assert_allclose(np.degrees(op.q_e), [60, -4, 45, -31, 0], atol=1e-9)
    assert op.ik.success and op.ik.method == "closed-form" and op.within_limits
    np.testing.assert_allclose(op.position, paper5.position(op.q_e), atol=1e-15)
    assert (op.pitch, op.yaw) == (pytest.approx(10 * DEG), 0.0)
    np.testing.assert_array_equal(op.x_e, np.concatenate([op.q_e, np.zeros(5)]))
    np.testing.assert_allclose(op.v_e, paper5.equilibrium_voltage(op.q_e), rtol=1e-15)
    # the stated P is inconsistent with q1 = 60°
    assert op.stated_position_q1 == 0.0
    P = paper5.position(op.q_e)
    assert op.stated_position_distance == pytest.approx(np.linalg.norm(P - [0.30, 0, 0.80]))
    assert op.stated_position_distance > 0.5  # Py: 0 stated, 0.516 m by q_e
    assert any("inconsistent" in n or "not 60°" in n for n in op.notes)


def test_operating_point_from_task_raises_when_unreachable(paper5):
    with pytest.raises(IKError, match="out of reach by"):
        K.OperatingPoint.from_task(paper5, [2.0, 0.0, 0.8], 0.1, 0.0)
    # and a reachable task gives an equilibrium whose q_e meets it, by FK
    q = np.array([0.5, 0.3, 0.6, -0.4, 0.2])
    op = K.OperatingPoint.from_task(paper5, *task_of(paper5, q))
    assert_task_met(paper5, op.q_e, *task_of(paper5, q))
    np.testing.assert_allclose(op.v_e, paper5.equilibrium_voltage(op.q_e), rtol=1e-15)


# ------------------------------------------------------------------------ locked joints
def brute_force_locked(robot, P, pitch, j, angle, grid=36):
    """Every exact-position configuration with joint j locked, by Newton from a grid.

    Free unknowns: q1 and the two free joints among 2, 3, 4 (q5 does not move the point);
    starts on a grid over the free joints' limits, q1 towards the target. Returns the list of
    (|pitch error|, q) of converged configurations within the limits.
    """
    lo, hi = robot.lower_limits, robot.upper_limits
    free = [k for k in (1, 2, 3) if k != j - 1]
    cols = [0, *free]
    base = np.array([math.atan2(P[1], P[0]) % math.pi, 0, 0, 0, 0.0])
    base[j - 1] = angle
    g1 = np.linspace(lo[free[0]], hi[free[0]], grid)
    g2 = np.linspace(lo[free[1]], hi[free[1]], grid)
    dist = np.empty((grid, grid))
    for a, x in enumerate(g1):
        for b, y in enumerate(g2):
            q = base.copy()
            q[free[0]], q[free[1]] = x, y
            dist[a, b] = np.linalg.norm(robot.position(q) - P)
    out = []
    for a in range(grid):
        for b in range(grid):
            nb = dist[max(a - 1, 0) : a + 2, max(b - 1, 0) : b + 2]
            if dist[a, b] > nb.min() or dist[a, b] > 0.15:
                continue  # Newton from the local minima of the grid only
            q = base.copy()
            q[free[0]], q[free[1]] = g1[a], g2[b]
            for _ in range(40):
                e = P - robot.position(q)
                if np.linalg.norm(e) < 1e-13:
                    break
                Jc = robot.jacobian(q)[:3][:, cols]
                q[cols] += np.linalg.lstsq(Jc, e, rcond=None)[0]
            if np.linalg.norm(P - robot.position(q)) > 1e-11:
                continue
            qq = q.copy()
            for k in range(5):  # same pose modulo 2π, into the limits when possible
                for s in (0.0, -2 * np.pi, 2 * np.pi):
                    if lo[k] <= qq[k] + s <= hi[k]:
                        qq[k] += s
                        break
            if robot.within_limits(qq, 1e-9):
                out.append((abs(wrap(qq[1:4].sum() - pitch)), qq))
    return out


@pytest.mark.parametrize("j", [2, 3, 4])
def test_locked_joint_position_priority_against_brute_force(paper5, j):
    rng = np.random.default_rng(10 + j)
    for _ in range(4):
        q = random_q(paper5, rng, margin=0.05)
        P = paper5.position(q)  # reachable by the locked robot: q itself reaches it
        a = float(q[j - 1])
        pitch, yaw = rng.uniform(-np.pi, np.pi), rng.uniform(-1, 1)
        s = K.locked_configuration(paper5, P, pitch, yaw, locked={j: a})
        assert s.level <= 2 and np.linalg.norm(paper5.position(s.q) - P) < 1e-9
        assert s.q[j - 1] == a and paper5.within_limits(s.q, 1e-10)
        assert abs(wrap(s.q[4] - yaw)) < 1e-12  # yaw is free: kept exactly
        ours = abs(wrap(s.q[1:4].sum() - pitch))
        assert s.pitch_error == pytest.approx(wrap(s.q[1:4].sum() - pitch), abs=1e-12)
        assert ours <= abs(wrap(q[1:4].sum() - pitch)) + 1e-12  # at least as good as q
        found = brute_force_locked(paper5, P, pitch, j, a)
        assert found, "brute force found no solution (it must find q itself)"
        best = min(f[0] for f in found)
        assert ours == pytest.approx(best, abs=1e-8)  # smallest among all solutions found
        assert s.given_up["pitch"] == pytest.approx(s.pitch_error)
        assert f"{abs(math.degrees(s.pitch_error)):.3f}°" in s.reason


@pytest.mark.parametrize("j", [2, 3, 4])
def test_locked_at_the_nominal_angle_keeps_everything(paper5, j):
    op = K.paper_operating_point(paper5)
    s = K.locked_configuration(paper5, op.position, op.pitch, op.yaw, locked={j: op.q_e[j - 1]})
    assert s.success and s.level == 1 and s.given_up == {}
    assert_task_met(paper5, s.q, op.position, op.pitch, op.yaw)


def test_paper_case_joint3_locked_at_zero(paper5):
    case = K.paper_locked_joint3_case(paper5)
    ours, paper = case.ours, case.paper
    P = case.position
    # ours: position exact, pitch given up (and stated in numbers)
    assert ours.level == 2 and ours.q[2] == 0.0
    assert np.linalg.norm(paper5.position(ours.q) - P) < 1e-9
    assert abs(ours.pitch_error) > 1 * DEG
    assert ours.given_up["pitch"] == pytest.approx(wrap(ours.q[1:4].sum() - case.pitch))
    # the paper's formula: pitch kept, position missed
    np.testing.assert_allclose(np.degrees(paper.q[[0, 2, 4]]), [60, 0, 0], atol=1e-9)
    assert paper.q[1] + paper.q[3] == pytest.approx(10 * DEG)
    assert math.degrees(paper.q[1]) == pytest.approx(18.5, abs=0.05)  # the paper: 18°
    err = np.linalg.norm(paper5.position(paper.q) - P)
    assert err > 1e-3 and paper.position_error == pytest.approx(err, rel=1e-12)
    assert not paper.success and abs(paper.details["S2^2+C2^2"] - 1) > 0.1
    # with the paper's own inputs (P stated, q1 = 60°) its q2 ≈ 18°, q4 ≈ -8°
    printed = case.paper_as_printed
    assert round(math.degrees(printed.q[1])) == 18 and round(math.degrees(printed.q[3])) == -8


def test_paper_formula_is_right_when_the_lock_matches(paper5):
    """With a target reachable at q3 = 0 and the pitch, the formula is exact (S2² + C2² = 1)."""
    q = np.array([40 * DEG, 20 * DEG, 0.0, -5 * DEG, 0.0])
    P, pitch, yaw = task_of(paper5, q)
    s = K.paper_formula_locked_q3(paper5, P, pitch, yaw)
    assert s.success and s.details["S2^2+C2^2"] == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(s.q, q, atol=1e-12)


def test_locked_unreachable_goes_to_the_nearest_position(paper5):
    # joint 3 locked straight: reach 0.64 + 0.2 = 0.84 m from joint 2, tool horizontal
    d = 1.2
    P = np.array([d * math.cos(45 * DEG), d * math.sin(45 * DEG), 0.81])
    s = K.locked_configuration(paper5, P, 10 * DEG, 0.0, locked={3: 0.0})
    assert s.level == 3 and not s.success and paper5.within_limits(s.q, 1e-10)
    assert s.given_up["position"] == pytest.approx(d - 0.84, abs=1e-6)
    assert np.linalg.norm(paper5.position(s.q) - P) == pytest.approx(s.position_error)
    assert "level 3" in s.reason and "0.36" in s.reason
    with pytest.raises(IKError):
        K.solve_or_raise(paper5, P, 10 * DEG, 0.0, locked={3: 0.0}, accept_level=2)


def test_locked_joint5_gives_up_yaw_only(paper5):
    op = K.paper_operating_point(paper5)
    s = K.locked_configuration(paper5, op.position, op.pitch, 0.3, locked={5: 0.1})
    assert s.level == 2 and s.position_error < 1e-9 and abs(s.pitch_error) < 1e-12
    assert s.yaw_error == pytest.approx(-0.2, abs=1e-12)
    assert (
        K.solve_or_raise(paper5, op.position, op.pitch, 0.3, locked={5: 0.1}, accept_level=2).level
        == 2
    )


def test_locked_joint1_numeric(paper5):
    op = K.paper_operating_point(paper5)
    # in the locked arm plane: full task
    s = K.inverse_kinematics(paper5, op.position, op.pitch, op.yaw, locked={1: 60 * DEG})
    assert s.success and s.method == "numeric"
    assert_task_met(paper5, s.q, op.position, op.pitch, op.yaw)
    # off the plane by 20°: the nearest reachable point is the projection on the plane
    s = K.locked_configuration(paper5, op.position, op.pitch, op.yaw, locked={1: 40 * DEG})
    lateral = math.hypot(*op.position[:2]) * math.sin(20 * DEG)
    assert s.level == 3 and s.given_up["position"] == pytest.approx(lateral, abs=1e-7)


def test_numeric_locked_never_beats_the_closed_form(paper5):
    rng = np.random.default_rng(20)
    for j in (2, 3, 4):
        q = random_q(paper5, rng, margin=0.05)
        P, a = paper5.position(q), float(q[j - 1])
        pitch = rng.uniform(-np.pi, np.pi)
        cf = K.locked_configuration(paper5, P, pitch, 0.0, locked={j: a})
        num = K.locked_configuration(paper5, P, pitch, 0.0, locked={j: a}, method="numeric")
        assert cf.method.startswith("closed-form") and num.method == "numeric"
        assert num.level == 2 and num.position_error < 1e-9
        assert abs(cf.pitch_error) <= abs(num.pitch_error) + 1e-9


# ------------------------------------------------------------------------ redundancy
def test_redundancy_at_the_operating_point(paper5):
    q = paper5.configurations["operating_point"]
    rep = K.redundancy_analysis(paper5, q)
    assert rep.survivors("position") == [2, 3, 4, 5]
    assert rep.survivors("position+pitch") == [5]
    assert rep.get(1, "position").rank == 2
    J = paper5.jacobian(q)[:3]
    w = math.sqrt(np.linalg.det(J @ J.T))
    J3 = np.delete(J, 2, axis=1)
    w3 = math.sqrt(np.linalg.det(J3 @ J3.T))
    assert rep.get(3, "position").relative_manipulability == pytest.approx(w3 / w, rel=1e-9)
    assert rep.get(5, "position").relative_manipulability == pytest.approx(1.0)
    assert rep.get(3, "position+pitch").sigma_min == pytest.approx(0.0, abs=1e-9)
    # every entry is the SVD of the Jacobian without the locked joint's column
    pitch_row = np.array([[0.0, 1.0, 1.0, 1.0, 0.0]])
    mats = {"position": J, "position+pitch": np.vstack([J, pitch_row])}
    for task, Jt in mats.items():
        w_healthy = np.prod(np.linalg.svd(Jt, compute_uv=False))
        for j in range(1, 6):
            s = np.linalg.svd(np.delete(Jt, j - 1, axis=1), compute_uv=False)
            f = rep.get(j, task)
            m = Jt.shape[0]
            assert f.task_dim == m and f.rank == int(np.sum(s > 1e-9 * s[0]))
            if len(s) >= m:
                assert f.sigma_min == pytest.approx(s[m - 1], abs=1e-12)
                assert f.relative_manipulability == pytest.approx(
                    np.prod(s[:m]) / w_healthy, rel=1e-9, abs=1e-15
                )
            assert f.survives == (f.rank == m)
    lines = rep.table().splitlines()
    assert len(lines) == 1 + 2 + 5 * 2  # header, healthy tasks, joints × tasks
    assert "survives" in lines[0]
    row = next(x for x in lines if x.split()[:2] == ["1", "position"])
    assert row.split()[2] == "2/3" and row.split()[-1] == "no"


# ------------------------------------------------------------------------ workspace
def test_reduced_workspace(paper5):
    rng = np.random.default_rng(30)
    ws = K.reduced_workspace(paper5, {3: 0.0}, cell=0.05, angle_step=2 * DEG)
    assert 0 < ws.reduced_area < ws.healthy_area and ws.area_ratio < 0.6
    assert not np.any(ws.reduced & ~ws.healthy)
    same = K.reduced_workspace(paper5, {5: 0.3}, cell=0.05, angle_step=2 * DEG)
    assert same.reduced_area == same.healthy_area == ws.healthy_area
    geo = K.arm_geometry(paper5)
    # exact membership of configurations with joint 3 at 0, and of healthy ones (q4 grid)
    qs = [random_q(paper5, rng) for _ in range(300)]
    locked_pts, healthy_pts = [], []
    for q in qs:
        *_, ee = geo.planar_chain(q[1], 0.0, q[3])
        locked_pts.append(ee)
        *_, ee = geo.planar_chain(q[1], q[2], q[3])
        healthy_pts.append(ee)
    lp, hp = np.array(locked_pts), np.array(healthy_pts)
    assert K.planar_reachable(paper5, lp.real, lp.imag + 0.81, locked={3: 0.0}).all()
    hit = K.planar_reachable(paper5, hp.real, hp.imag + 0.81, angle_step=0.25 * DEG)
    assert hit.mean() > 0.99
    far = K.planar_reachable(paper5, [0.9, -0.5], [0.81, 0.81 + 0.7], locked={3: 0.0})
    assert not far.any()
    # and the FK agrees with the planar chain used above
    q = qs[0]
    uv, _, _ = K.arm_plane_coordinates(paper5, q)
    assert abs(complex(uv[-1, 0], uv[-1, 1] - 0.81) - healthy_pts[0]) < 1e-12


# ------------------------------------------------------------------------ figures
def test_figures_render(paper5, tmp_path):
    from faultarm import plotting

    op = K.paper_operating_point(paper5)
    case = K.paper_locked_joint3_case(paper5)
    ws = K.reduced_workspace(paper5, {3: 0.0}, cell=0.08, angle_step=5 * DEG)
    figs = {
        "arm": plotting.plot_arm(paper5, op.q_e, target=op.position),
        "op": plotting.plot_operating_point(paper5, op),
        "side": plotting.plot_arm_side(paper5, op.q_e, target=op.position),
        "3d": plotting.plot_arm_3d(paper5, op.q_e),
        "overlay": plotting.plot_configuration_overlay(
            paper5, op.q_e, case.ours.q, target=op.position
        ),
        "case": plotting.plot_locked_case(paper5, case),
        "ws": plotting.plot_reduced_workspace(ws, target=(0.596, 0.80)),
    }
    for name, fig in figs.items():
        assert isinstance(fig, Figure)
        path = tmp_path / f"{name}.png"
        fig.savefig(path, dpi=40)
        assert path.stat().st_size > 1000
        assert fig.axes, name
        for ax in fig.axes:
            assert ax.get_xlabel() and ax.get_ylabel(), name
            assert ax.lines or ax.images or ax.collections, name
    # the side view draws the arm where the forward kinematics puts it, and the target
    uv, _, _ = K.arm_plane_coordinates(paper5, op.q_e)
    side = figs["side"].axes[0]
    assert any(
        ln.get_xydata().shape == uv.shape and np.allclose(ln.get_xydata(), uv) for ln in side.lines
    )
    assert any(ln.get_label().startswith("target") for ln in side.lines)
    # the workspace image covers the slice's extent and the legend gives both areas
    wsax = figs["ws"].axes[0]
    assert len(wsax.images) == 1
    np.testing.assert_allclose(wsax.images[0].get_extent(), ws.extent)
    legend = " ".join(tx.get_text() for tx in wsax.get_legend().get_texts())
    assert f"{ws.healthy_area:.3f} m²" in legend and f"{ws.reduced_area:.3f} m²" in legend
