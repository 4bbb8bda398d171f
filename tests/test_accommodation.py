"""Online fault accommodation (faultarm.accommodation): detect, isolate, lock, reconfigure,
continue the task; the paper's online and offline joint-3 cases, a fault on each joint, sensor
faults, re-arming, limits, segmentation of the closed loop, and scenario files."""

import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import faultarm
import faultarm.scenario
from faultarm import accommodation
from faultarm import kinematics as K
from faultarm.accommodation import (
    EVENT_KINDS,
    AccommodationResult,
    Goal,
    SupervisorOptions,
    Task,
    default_decision,
    plot_reconfiguration,
    plot_timeline,
    plot_tracking,
    run_task,
)
from faultarm.design import design
from faultarm.errors import ScenarioError
from faultarm.scenario import Scenario, run_scenario
from faultarm.simulate import ClosedLoop, Fault, Residuals, SimulationResult

THR = default_decision().thresholds

#: the multi-goal task of the sweep: the operating point, then two goals at other azimuths
#: (joint 1 at 95° and 31°) that the arm reaches with any one of joints 2, 3, 4 locked at
#: its operating-point angle, within the limits' margin
SWEEP_Q_DEG = ([60, -4, 45, -31, 0], [95, 8, 56, -29, -27], [31, 17, 63, -27, -21])


def _error_to(res: AccommodationResult, point, every: int = 5):
    t, p = res.end_effector(every)
    return t, np.linalg.norm(p - np.asarray(point), axis=1)


def _assert_within_limits(res: AccommodationResult):
    r = res.robot
    q = res.result.q
    assert np.all(q >= r.lower_limits - 1e-9) and np.all(q <= r.upper_limits + 1e-9)
    assert np.all(res.limit_excursion() == 0.0)
    lim = r.motors.voltage_limit
    assert np.all(np.abs(res.result.v_cmd) <= lim + 1e-12)
    assert np.all(np.abs(res.result.v_applied) <= lim + 1e-12)
    assert np.all(res.voltage_excursion() == 0.0)
    # every commanded target (the designs' equilibria) within the limits of eq. 6
    for _, d in res.designs:
        assert not K.limit_violations(r, d.lin.q_e)


# ============================================================================ fixtures
@pytest.fixture(scope="module")
def op(paper5):
    return K.paper_operating_point(paper5)


@pytest.fixture(scope="module")
def paper_online(paper5, op):
    """The paper's case online: +5 V saturation of joint 3's amplifier at t = 3 s while
    holding the operating point (reached from home), run to 6 s."""
    goal = Goal(op.position, op.pitch, op.yaw, hold=10.0, name="operating point")
    return run_task(
        paper5,
        [goal],
        faults=[Fault("amplifier_saturation", 3, 3.0, 5.0)],
        t_end=6.0,
    )


@pytest.fixture(scope="module")
def sweep_task(paper5):
    return Task(
        tuple(
            Goal.from_configuration(paper5, np.radians(q), hold=0.6, name=f"G{k}")
            for k, q in enumerate(SWEEP_Q_DEG)
        ),
        name="three goals",
    )


_SWEEP: dict[int, AccommodationResult] = {}


@pytest.fixture(scope="module")
def sweep(paper5, sweep_task):
    """A +5 V amplifier saturation on joint j at t = 1 s (during the hold of G0)."""

    def get(j: int) -> AccommodationResult:
        if j not in _SWEEP:
            _SWEEP[j] = run_task(
                paper5, sweep_task, faults=[Fault("amplifier_saturation", j, 1.0, 5.0)]
            )
        return _SWEEP[j]

    return get


# ============================================================================ the paper's case
def test_paper_case_online_returns_within_1mm_and_stays(paper_online, op):
    res = paper_online
    assert res.safe_stop is None
    iso = res.first("isolation")
    assert iso is not None and iso.joint == 3 and "actuator" in iso.detail
    assert 3.0 < iso.t < 3.05
    t, err = _error_to(res, op.position)
    # at the operating point before the fault, back within 1 mm after it, there until 6 s
    assert err[(t > 2.0) & (t < 3.0)].max() < 1e-3
    after = t >= res.first("resume").t
    out = np.flatnonzero(after & (err > 1e-3))
    t_back = t[out[-1] + 1] if out.size else res.first("resume").t
    assert t_back < 5.0
    assert err[t >= t_back].max() <= 1e-3
    assert err[-1] < 1e-4
    assert res.result.t[-1] == pytest.approx(6.0, abs=2e-4)
    g = res.goals[0]
    assert g.status == "reached" and g.level == 2 and g.position_error < 1e-3
    assert g.faults_handled == [3]
    assert g.time_to_recover is not None and g.time_to_recover < 2.0
    assert "pitch" in g.given_up and abs(math.degrees(g.given_up["pitch"])) < 1.0
    assert any("joint 3 locked" in s for s in g.lost)


def test_paper_case_joint3_stopped_after_the_lock(paper_online):
    res = paper_online
    lock = res.first("lock")
    assert lock.joint == 3
    r = res.result
    after = r.t >= lock.t
    assert np.all(r.qd[after, 2] == 0.0)
    assert np.all(r.locked[after, 2] == 1.0)
    # the joint stays where it was braked, and the lock angle is the one read by its encoder
    q3 = r.q[after, 2]
    assert np.ptp(q3) == 0.0
    assert res.lock_angle == pytest.approx(math.degrees(q3[0]), abs=2e-3)
    assert abs(res.lock_angle - 45.0) < 0.5
    # the motor of the braked joint is commanded 0 V (the amplifier fault still delivers 5 V)
    assert np.all(r.v_cmd[r.t > lock.t + 1e-3, 2] == 0.0)


def test_paper_case_timeline(paper_online):
    kinds = [e.kind for e in paper_online.timeline]
    for k in ("goal_start", "goal_reached", "onset", "detection", "isolation", "lock"):
        assert k in kinds
    assert set(kinds) <= set(EVENT_KINDS)
    order = [kinds.index(k) for k in ("onset", "detection", "isolation", "lock", "reconfigure")]
    assert order == sorted(order)
    times = [e.t for e in paper_online.timeline]
    assert times == sorted(times)
    onset = paper_online.first("onset")
    assert onset.t == 3.0 and onset.joint == 3 and onset.goal == 0
    # the decision was re-armed (observer bank included) with the reconfiguration, in one
    # stage, 0.01 s after it
    rearm = paper_online.events("rearm")
    assert len(rearm) == 1 and rearm[0].t == paper_online.first("resume").t
    assert f"armed from {rearm[0].t + 0.01:.4f} s" in rearm[0].detail
    assert all(f in rearm[0].detail for f in ("momentum", "innovation", "observer_bank"))
    assert "joint 3" in paper_online.summary()


def test_paper_case_limits_and_voltages(paper_online):
    _assert_within_limits(paper_online)


# ============================================================================ offline case
def test_paper_offline_case_joint3_locked_at_zero(paper5, op):
    goal = Goal(op.position, op.pitch, op.yaw, hold=1.0)
    res = run_task(paper5, [goal], locked=[3])
    g = res.goals[0]
    assert res.safe_stop is None and g.status == "reached"
    assert res.locked == {3: 0.0}
    assert np.all(res.result.q[:, 2] == 0.0)
    case = K.paper_locked_joint3_case(paper5)
    np.testing.assert_allclose(g.q_target, case.ours.q, atol=1e-9)
    assert g.position_error < 1e-3
    # the position is kept and the pitch given up (14.5°); the paper's formula keeps the
    # pitch and misses the target by about 49 mm
    assert g.pitch_error == pytest.approx(math.degrees(case.ours.pitch_error), abs=0.01)
    assert abs(g.pitch_error) > 10.0
    paper = K.paper_formula_locked_q3(paper5, op.position, op.pitch, op.yaw)
    assert paper.position_error > 0.04
    assert g.position_error < paper.position_error / 40
    _assert_within_limits(res)


def test_jam_from_the_start_is_isolated_locked_and_accommodated(paper5, op):
    goal = Goal(op.position, op.pitch, op.yaw, hold=1.0)
    res = run_task(paper5, [goal], faults=[Fault("joint_locked", 3, 0.0)])
    lock = res.first("lock")
    assert lock is not None and lock.joint == 3 and lock.t < 0.01
    assert abs(res.lock_angle) < 0.01
    g = res.goals[0]
    assert res.safe_stop is None and g.status == "reached" and g.position_error < 1e-3
    assert [e.kind for e in res.timeline].count("isolation") == 1  # no false alarm after
    _assert_within_limits(res)


# ============================================================================ sweep 1..5
@pytest.mark.parametrize("joint", [2, 3, 4])
def test_fault_on_joints_2_3_4_keeps_the_position(sweep, joint):
    res = sweep(joint)
    assert res.safe_stop is None
    assert list(res.locked) == [joint]
    assert [e.joint for e in res.events("isolation")] == [joint]
    for g in res.goals:
        assert g.status == "reached", g.summary()
        assert g.level == 2
        assert g.position_error < 1e-3  # mm level
        assert "pitch" in g.given_up
        assert any(f"joint {joint} locked" in s for s in g.lost)
    _assert_within_limits(res)


def test_fault_on_joint_1_loses_the_other_azimuths(sweep, sweep_task):
    res = sweep(1)
    assert list(res.locked) == [1]
    lock = math.radians(res.lock_angle)
    g0, g1, g2 = res.goals
    # the current goal is on the plane of the locked joint: kept to the mm level
    assert g0.position_error < 1e-3
    assert g0.status == "reached"
    assert res.safe_stop is None
    for g in (g1, g2):
        assert any("vertical plane" in s for s in g.lost)
        # what remains reachable: the goal's projection on the plane q1 = lock angle
        assert g.status == "nearest reachable" and g.level == 3
        assert g.given_up["position"] > 0.1
        assert g.q_target[0] == pytest.approx(lock, abs=1e-9)
        assert g.t_reached is not None
        # reached to the mm level: the achieved distance to the goal is the planned miss
        assert g.position_error == pytest.approx(g.given_up["position"], abs=1e-3)
    assert [e.goal for e in res.events("unreachable")] == [1, 2]
    _assert_within_limits(res)


def test_fault_on_joint_5_fixes_the_yaw(sweep, sweep_task):
    res = sweep(5)
    assert res.safe_stop is None and list(res.locked) == [5]
    lock = res.lock_angle
    for g in res.goals:
        assert g.status == "reached" and g.position_error < 1e-3
        assert any("yaw is fixed" in s for s in g.lost)
        assert g.pitch_error == pytest.approx(0.0, abs=0.05)
        assert g.yaw_error == pytest.approx(lock - math.degrees(g.goal.yaw), abs=0.05)
    _assert_within_limits(res)


def test_fault_free_sweep_task_reaches_every_goal(paper5, sweep_task):
    res = run_task(paper5, sweep_task)
    assert res.completed and not res.locked
    assert not res.events("detection")
    for g in res.goals:
        assert g.level == 1 and g.position_error < 1e-4 and g.orientation_error < 0.01
    _assert_within_limits(res)


# ============================================================================ re-arming
def test_a_second_fault_is_caught_after_the_rearm(paper5, sweep_task):
    faults = [
        Fault("amplifier_saturation", 3, 1.0, 5.0),
        Fault("amplifier_saturation", 5, 2.5, 5.0),
    ]
    res = run_task(paper5, sweep_task, faults=faults)
    assert [e.joint for e in res.events("isolation")] == [3, 5]
    assert sorted(res.locked) == [3, 5]
    assert res.safe_stop is None
    for g in res.goals:
        assert g.position_error < 1e-3
    _assert_within_limits(res)


def _ratios_after(res: AccommodationResult, t0: float):
    """Largest |r| / threshold per family over the channels still enabled, from t0 on."""
    r = res.result
    sel = r.t >= t0 - 1e-12
    bad = set(res.locked) | set(res.faulty_sensors)
    cols = [k for k in range(res.robot.n) if (k + 1) not in bad]
    out = {}
    for fam, a in (("momentum", r.r_momentum), ("innovation", r.r_innovation),
                   ("observer_bank", r.r_bank)):  # fmt: skip
        out[fam] = (np.abs(a[sel][:, cols]) / THR[fam]).max(axis=1)
    return r.t[sel] - t0, out


def test_brake_reaches_the_residual_generators(paper_online):
    """Why no re-arm delay is needed after the paper's lock: the brake stops the nonlinear
    observer's estimate too, restarts the bank from it and the momentum residual, so no
    residual of the free joints comes near its threshold after the lock (it did before:
    about 2 N m of momentum residual and 1.5 times the bank's threshold)."""
    res = paper_online
    _, worst = _ratios_after(res, res.first("reconfigure").t)
    assert worst["momentum"].max() < 0.5
    assert worst["innovation"].max() < 0.5
    assert worst["observer_bank"].max() < 0.5
    assert len(res.events("isolation")) == 1


def test_jam_during_a_motion_needs_only_milliseconds_of_rearm_delay(paper5, sweep_task):
    """The worst case measured: joint 2 jams during the motion to G1; the observers learn
    of it at the brake, 0.4 ms later, and the neighbours' momentum channels stay above their
    threshold for at most 1.5 ms after the reconfiguration, well within rearm_delay."""
    res = run_task(
        paper5,
        Task(sweep_task.goals[:2]),
        faults=[Fault("joint_locked", 2, 1.45)],
        t_end=2.0,
    )
    assert [(e.joint, e.detail) for e in res.events("isolation")] == [(2, "actuator fault")]
    assert list(res.locked) == [2]
    ts, worst = _ratios_after(res, res.first("reconfigure").t)
    for fam in worst:
        above = ts[worst[fam] > 1.0]
        assert above.size == 0 or above.max() < 0.005, fam
    assert worst["momentum"][ts >= 0.005].max() < 0.6
    assert res.safe_stop is None
    _assert_within_limits(res)


def test_rearm_delays_are_checked(paper5, op):
    goal = Goal(op.position, op.pitch, op.yaw)
    with pytest.raises(ScenarioError, match="^SupervisorOptions: rearm_delay"):
        SupervisorOptions(rearm_delay=-0.01)
    with pytest.raises(ScenarioError, match="^SupervisorOptions: sensor_rearm_delay"):
        SupervisorOptions(sensor_rearm_delay=math.nan)
    # the same through the old keyword arguments, before anything runs
    with (
        pytest.warns(DeprecationWarning),
        pytest.raises(ScenarioError, match="^SupervisorOptions: rearm_delay"),
    ):
        run_task(paper5, [goal], rearm_delay=-0.01)


# ============================================================================ sensor faults
def test_sensor_fault_uses_the_estimate_then_locks_before_the_next_motion(paper5, sweep_task):
    task = Task(sweep_task.goals[:2])
    res = run_task(paper5, task, faults=[Fault("sensor_offset", 3, 1.0, 0.02)])
    iso = res.first("isolation")
    assert iso.joint == 3 and "sensor" in iso.detail
    assert res.faulty_sensors == [3]
    rep = res.first("sensor_replaced")
    assert rep is not None and rep.joint == 3
    # the observer without joint 3's encoder, the control law on its estimate
    d = res.designs[1][1]
    assert 2 not in d.sensors and list(d.sensors) == [0, 1, 3, 4]
    g0, g1 = res.goals
    assert g0.status == "reached" and g0.position_error < 1e-3 and g0.level == 1
    # before the motion to G1 the joint without its sensor is braked at its estimate
    lock = res.first("lock")
    assert lock.joint == 3 and lock.goal == 1
    assert g1.status == "reached" and g1.position_error < 1e-3 and g1.level == 2
    # one stage of re-arming, 0.15 s after the sensor fault, the observer bank left out
    rearm = res.events("rearm")
    assert len(rearm) == 1 and "observer_bank" not in rearm[0].detail
    assert "momentum" in rearm[0].detail and "innovation" in rearm[0].detail
    assert f"armed from {rearm[0].t + 0.15:.4f} s" in rearm[0].detail
    assert len(res.events("isolation")) == 1  # no false alarm after (offset 0.02 rad)
    # at the brake the residual generators stop using y3 (the core zeroes its bank channel)
    r = res.result
    after = r.t > lock.t + 1e-3
    assert np.all(r.r_bank[after, 2] == 0.0)
    assert np.any(r.r_bank[(r.t > iso.t) & (r.t < lock.t), 2] != 0.0)
    _assert_within_limits(res)


def test_unobservable_sensor_loss_is_a_safe_stop(paper5, op):
    goal = Goal(op.position, op.pitch, op.yaw, hold=2.0)
    res = run_task(
        paper5,
        [goal],
        faults=[Fault("sensor_offset", 1, 1.0, 0.02)],
        t_end=2.0,
    )
    assert res.safe_stop is not None and "not observable" in res.safe_stop
    stop = res.first("safe_stop")
    r = res.result
    after = r.t > stop.t
    assert np.all(r.locked[after] == 1.0)  # every joint braked
    assert np.all(r.qd[after] == 0.0) and np.ptp(r.q[after], axis=0).max() == 0.0
    assert r.t[-1] == pytest.approx(2.0, abs=2e-4)
    assert res.goals[0].position_error < 1e-3  # stopped where it was


# ============================================================================ segments
def test_segmented_closed_loop_equals_one_run(paper5):
    qe = paper5.configurations["operating_point"]
    qh = paper5.configurations["home"]
    d = design(paper5, qe)

    def make():
        return ClosedLoop(
            paper5,
            d,
            np.concatenate([qh, np.zeros(5)]),
            residuals=Residuals.fdi(),
            decision=default_decision(),
        )

    one = make()
    one.run(1.5)
    a = one.result()
    seg = make()
    for t in (0.01234, 0.3, 0.30001, 0.777, 1.1111, 1.5):
        seg.run(t)
    b = seg.result()
    assert a.t.shape == b.t.shape
    np.testing.assert_array_equal(a.t, b.t)
    for name in ("q", "qd", "y", "q_hat", "v_cmd", "r_momentum", "r_innovation", "r_bank"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-12)
    # a reconfiguration with the same design at each boundary changes nothing but round-off
    rc = make()
    for t in (0.01234, 0.3, 0.777, 1.1111, 1.5):
        rc.run(t)
        rc.reconfigure(rc.design)
    c = rc.result()
    np.testing.assert_allclose(a.q, c.q, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.v_cmd, c.v_cmd, rtol=0, atol=1e-8)


def test_supervisor_segmentation_does_not_change_the_trajectory(paper5, sweep_task):
    task = Task(tuple(Goal(g.position, g.pitch, g.yaw, hold=0.3) for g in sweep_task.goals[:2]))
    a = run_task(paper5, task, options=SupervisorOptions(check_interval=0.05))
    b = run_task(paper5, task, options=SupervisorOptions(check_interval=0.0173))
    assert a.result.t.shape == b.result.t.shape
    np.testing.assert_allclose(a.result.q, b.result.q, rtol=0, atol=1e-12)
    assert [e.t for e in a.timeline] == pytest.approx([e.t for e in b.timeline], abs=1e-12)
    # no sample repeated or missing between segments
    dt = np.diff(a.result.t)
    assert dt.min() > 0.99e-4 and dt.max() < 1.01e-4
    # the arrival is the first measured sample within the tolerance since the motion started
    # (on G1 the quantized measurement crosses the 1 mm several times on arrival)
    r = a.result
    for (t0, gi, target), ev in zip(a.targets, a.events("goal_reached"), strict=True):
        assert ev.goal == gi
        sel = (r.t >= t0 - 1e-12) & (r.t <= ev.t + 1e-12)
        err = np.linalg.norm([paper5.position(y) - target for y in r.y[sel]], axis=1)
        assert err[-1] <= 1e-3 and np.all(err[:-1] > 1e-3)
    # ... and right after it, out again for a few samples: the case where a rule that looks at
    # the last sample of each check made the arrival depend on the check times
    after = r.t > a.events("goal_reached")[1].t
    err = np.linalg.norm([paper5.position(y) - a.targets[1][2] for y in r.y[after][:20]], axis=1)
    assert np.any(err > 1e-3)


# ============================================================================ checks
def test_goals_are_checked_before_anything_runs(paper5, op):
    with pytest.raises(ScenarioError, match="not reachable"):
        run_task(paper5, [Goal([2.0, 0.0, 0.8], 0.0, 0.0)])
    # a nominal target within the limit margin of eq. 6 (q4 = -34° with q4 > -35°)
    near = Goal.from_configuration(paper5, np.radians([60, -4, 45, -34, 0]))
    with pytest.raises(ScenarioError, match="margin"):
        run_task(paper5, [near])
    with pytest.raises(ScenarioError):
        Goal([0.1, 0.2], 0.0)
    with pytest.raises(ScenarioError):
        Goal(op.position, float("nan"))
    with pytest.raises(ScenarioError):
        Task(())
    with pytest.raises(ScenarioError, match="unreachable"):
        SupervisorOptions(unreachable="maybe")
    with pytest.raises(ScenarioError, match="sensor_motion"):
        SupervisorOptions(sensor_motion="guess")
    for name in ("dt", "tolerance", "motion_time"):
        with pytest.raises(ScenarioError, match=f"^SupervisorOptions: {name}"):
            SupervisorOptions(**{name: 0.0})
    goal = Goal(op.position, op.pitch, op.yaw)
    for t_end in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(
            ScenarioError, match=r"^run_task: t_end: must (be finite|be positive \(s\)), got"
        ):
            run_task(paper5, [goal], t_end=t_end)
    with pytest.raises(
        ScenarioError, match=r"^run_task: q0: expected a list of angles \(rad\), got shape"
    ):
        run_task(paper5, [goal], q0=np.zeros((5, 1)))
    with pytest.raises(ScenarioError, match="^run_task: q0: expected a list of 5 numbers"):
        run_task(paper5, [goal], q0=[0.0])
    with pytest.raises(ScenarioError, match="locked: joint 6"):
        run_task(paper5, [goal], locked=[6])


def test_unreachable_stop_policy(paper5, sweep_task):
    res = run_task(
        paper5,
        sweep_task,
        faults=[Fault("amplifier_saturation", 1, 1.0, 5.0)],
        t_end=3.0,
        options=SupervisorOptions(unreachable="stop"),
    )
    assert res.safe_stop is not None and "out of the locked arm's reach" in res.safe_stop
    assert res.safe_stop.startswith("goal 1")
    # the current goal (on the locked plane, within 1 mm) was held to its end first
    assert res.goals[0].status == "reached" and res.goals[0].position_error < 1e-3
    assert res.goals[1].status == "not started"
    stop = res.first("safe_stop")
    assert stop.t == pytest.approx(res.first("hold_end").t)
    assert np.all(res.result.locked[res.result.t > stop.t] == 1.0)


def test_lock_angle_read_with_sparse_recording(paper5, op):
    """record_every > 1: the lock angle is still read from the encoder after the brake."""
    goal = Goal(op.position, op.pitch, op.yaw, hold=5.0)
    res = run_task(
        paper5,
        [goal],
        faults=[Fault("amplifier_saturation", 3, 0.3, 5.0)],
        q0=op.q_e,
        t_end=1.0,
        options=SupervisorOptions(record_every=7),
    )
    assert list(res.locked) == [3]
    assert abs(res.lock_angle - math.degrees(op.q_e[2])) < 0.1
    r = res.result
    assert np.all(np.diff(r.t) == pytest.approx(7e-4, abs=1e-9))
    assert res.goals[0].position_error < 1e-3


# ============================================================================ scenario files
@pytest.fixture(scope="module")
def accommodated_scenario(tmp_path_factory):
    text = (Path(faultarm.__file__).parent / "models" / "scenario_example.toml").read_text()
    assert "accommodation = false" in text
    path = tmp_path_factory.mktemp("scenario") / "accommodated.toml"
    path.write_text(text.replace("accommodation = false", "accommodation = true", 1))
    return Scenario.from_toml(path)


def test_scenario_file_with_accommodation_locks_joint_3(accommodated_scenario):
    scen = accommodated_scenario
    assert scen.accommodation
    res = run_scenario(scen)
    assert isinstance(res, SimulationResult)
    rep = res.report
    assert isinstance(rep, AccommodationResult)
    assert res is rep.result
    assert res.isolation is not None and res.isolation.joint == 3
    assert res.isolation.kind == "actuator"
    assert list(rep.locked) == [3] and rep.safe_stop is None
    assert abs(rep.lock_angle - 45.0) < 0.5
    lock = rep.first("lock")
    after = res.t >= lock.t
    assert np.all(res.qd[after, 2] == 0.0) and np.all(res.locked[after, 2] == 1.0)
    assert res.t[-1] == pytest.approx(scen.t_end, abs=2e-4)
    # the goal (the operating point, held until t_end) kept to the mm level, pitch given up
    g = rep.goals[0]
    np.testing.assert_allclose(g.q_nominal, scen.goals[0].q, atol=1e-9)
    assert g.status == "reached" and g.position_error < 1e-3 and g.level == 2


def test_public_names_are_exported():
    for name in ("AccommodationResult", "Goal", "GoalReport", "Task", "TimelineEvent", "run_task"):
        assert getattr(faultarm, name) is getattr(accommodation, name)
        assert name in faultarm.__all__
    # every name of the module before it became a package, from the package, but
    # run_scenario: scenario files run through faultarm.scenario, the layer above
    old = {
        "Goal", "Task", "TimelineEvent", "GoalReport", "AccommodationResult", "run_task",
        "default_decision", "plot_timeline", "plot_tracking", "plot_reconfiguration",
    }  # fmt: skip
    assert old <= set(accommodation.__all__)
    assert "run_scenario" not in accommodation.__all__
    for name in accommodation.__all__:
        assert getattr(accommodation, name) is not None
    assert accommodation.EVENT_KINDS[0] == "goal_start"
    assert accommodation.SupervisorOptions is SupervisorOptions


# ============================================================================ options
def test_options_defaults_and_immutability():
    o = SupervisorOptions()
    assert o.dt == 1e-4
    assert (o.tolerance, o.motion_time, o.check_interval) == (1e-3, 2.0, 0.05)
    assert (o.rearm_delay, o.sensor_rearm_delay) == (0.01, 0.15)
    assert (o.voltage_margin, o.max_observer_gain) == (0.9, 2e4)
    assert o.limit_margin == pytest.approx(math.radians(3.0), abs=1e-15)
    assert (o.sensor_motion, o.unreachable, o.record_every, o.branch) == ("lock", "nearest", 1, 1)
    assert o.controller_poles is None and o.observer_poles is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.dt = 1.0  # type: ignore[misc]
    # sequences become tuples, so that options compare by value
    a = SupervisorOptions(controller_poles=np.array([-1.0, -2.0]), observer_poles=[-3.0])
    assert a.controller_poles == (-1.0, -2.0) and a.observer_poles == (-3.0,)
    assert a == SupervisorOptions(controller_poles=(-1.0, -2.0), observer_poles=(-3.0,))
    assert dataclasses.replace(o, check_interval=0.02).check_interval == 0.02
    # the run's own inputs are arguments of run_task, not options
    names = {f.name for f in dataclasses.fields(SupervisorOptions)}
    assert not names & {"q0", "t_end", "locked"}
    for name in ("q0", "t_end", "locked"):
        with pytest.raises(TypeError):
            SupervisorOptions(**{name: None})


def test_old_keyword_arguments_are_merged_into_the_options(paper5, op):
    """run_task(..., check_interval=...) as before the options object: the same run, with a
    DeprecationWarning naming the replacement (and only the options among the arguments);
    options and keywords merge, keywords last; an unknown name is an error, as for any
    function."""
    goal = Goal(op.position, op.pitch, op.yaw, hold=0.05)
    new = run_task(paper5, [goal], t_end=0.3, options=SupervisorOptions(check_interval=0.02))
    with pytest.warns(
        DeprecationWarning,
        match=r"^run_task\(check_interval=\.\.\.\): pass options=SupervisorOptions\(check_int",
    ):
        old = run_task(paper5, [goal], t_end=0.3, check_interval=0.02)
    with pytest.warns(DeprecationWarning, match=r"^run_task\(record_every=\.\.\.\)"):
        mixed = run_task(
            paper5,
            [goal],
            t_end=0.3,
            options=SupervisorOptions(check_interval=0.02, record_every=7),
            record_every=1,
        )
    for res in (old, mixed):
        np.testing.assert_array_equal(res.result.t, new.result.t)
        np.testing.assert_array_equal(res.result.q, new.result.q)
        assert [str(e) for e in res.timeline] == [str(e) for e in new.timeline]
    assert new.result.t[-1] == pytest.approx(0.3, abs=2e-4)
    with pytest.raises(TypeError, match="unexpected keyword argument 'check_intervall'"):
        run_task(paper5, [goal], check_intervall=0.02)


def test_start_horizon_and_locked_joints_are_arguments_without_a_warning(paper5, op):
    """q0, t_end and locked are the run's own inputs: given to run_task directly, no
    DeprecationWarning (nor any other warning), and they take effect."""
    goal = Goal(op.position, op.pitch, op.yaw, hold=0.05)
    q0 = paper5.configurations["home"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = run_task(paper5, [goal], q0=q0, t_end=0.2, locked=[3])
        plain = run_task(paper5, [goal], t_end=0.2, options=SupervisorOptions())
    np.testing.assert_array_equal(res.result.q[0], q0)
    assert res.result.t[-1] == pytest.approx(0.2, abs=2e-4)
    assert res.locked == {3: float(q0[2])}
    assert np.all(res.result.q[:, 2] == q0[2])
    assert res.first("lock").t == 0.0
    assert plain.result.t[-1] == pytest.approx(0.2, abs=2e-4) and plain.locked == {}


# ============================================================================ figures
#: the events drawn as vertical lines, and the label of the first of each kind
MARKED = {
    "onset": "onset",
    "detection": "detection",
    "isolation": "isolation",
    "lock": "lock",
    "sensor_replaced": "sensor replaced",
    "resume": "resume",
    "goal_reached": "goal reached",
    "safe_stop": "safe stop",
}


def _vertical_lines(ax) -> list[float]:
    """x of the axvline()s of ``ax`` (lines with x = (a, a) in data, y = (0, 1) in axes)."""
    out = []
    for ln in ax.lines:
        x, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        if x.size == 2 and x[0] == x[1] and list(y) == [0.0, 1.0]:
            out.append(float(x[0]))
    return out


def _horizontal_lines(ax) -> list[float]:
    out = []
    for ln in ax.lines:
        x, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        if y.size == 2 and y[0] == y[1] and list(x) == [0.0, 1.0]:
            out.append(float(y[0]))
    return out


def _data_lines(ax):
    return [ln for ln in ax.lines if len(ln.get_xdata()) > 2]


def _assert_event_markers(ax, res, *, labelled: bool):
    marked = [e for e in res.timeline if e.kind in MARKED]
    assert _vertical_lines(ax) == pytest.approx([e.t for e in marked], abs=1e-12)
    if labelled:
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        kinds = list(dict.fromkeys(e.kind for e in marked))
        assert [lb for lb in labels if lb in MARKED.values()] == [MARKED[k] for k in kinds]


def test_timeline_figure_draws_the_residuals_angles_and_events(paper_online):
    res, t_range = paper_online, (2.9, 3.2)
    fig = plot_timeline(res, t_range=t_range)
    assert fig.get_suptitle() == "Fault accommodation: residuals and events"
    ax_m, ax_r, ax_q = fig.axes
    assert ax_m.get_ylabel() == "momentum residual (N m)"
    assert ax_r.get_ylabel().startswith("|r| / threshold") and ax_r.get_yscale() == "log"
    assert ax_q.get_ylabel() == "joint angle (deg)" and ax_q.get_xlabel() == "t (s)"
    for ax in fig.axes:
        assert ax.get_xlim() == pytest.approx(t_range)
    r = res.result
    sel = (r.t >= t_range[0]) & (r.t <= t_range[1])  # 3001 samples: all drawn (< max_points)
    # one line per joint: the momentum residual (N m), the angles (deg), as recorded
    lines = _data_lines(ax_m)
    assert [ln.get_label() for ln in lines] == [f"joint {j}" for j in range(1, 6)]
    for j, ln in enumerate(lines):
        np.testing.assert_array_equal(ln.get_xdata(), r.t[sel])
        np.testing.assert_array_equal(ln.get_ydata(), r.r_momentum[sel, j])
    assert sorted(_horizontal_lines(ax_m)) == [-THR["momentum"], THR["momentum"]]
    lines = _data_lines(ax_q)
    assert [ln.get_label() for ln in lines] == [f"q{j}" for j in range(1, 6)]
    for j, ln in enumerate(lines):
        np.testing.assert_allclose(ln.get_ydata(), np.degrees(r.q[sel, j]), rtol=0, atol=1e-12)
    # innovation then bank, |r| / threshold per joint, and the threshold at 1
    lines = _data_lines(ax_r)
    assert len(lines) == 10
    for k, (fam, a) in enumerate((("innovation", r.r_innovation), ("observer_bank", r.r_bank))):
        for j in range(5):
            want = np.maximum(np.abs(a[sel, j]) / THR[fam], 1e-6)
            np.testing.assert_allclose(lines[5 * k + j].get_ydata(), want, rtol=1e-12)
    assert _horizontal_lines(ax_r) == [1.0]
    # the events on every axes, labelled once on the top one
    _assert_event_markers(ax_m, res, labelled=True)
    _assert_event_markers(ax_r, res, labelled=False)
    _assert_event_markers(ax_q, res, labelled=False)
    # the isolation of joint 3 crosses the threshold in the window
    iso = res.first("isolation").t
    assert np.abs(r.r_momentum[(r.t >= 3.0) & (r.t <= iso), 2]).max() > THR["momentum"]
    # at most about max_points samples per line over the whole run
    fig = paper_online.plot_timeline(max_points=500)
    n = [len(ln.get_xdata()) for ln in _data_lines(fig.axes[0])]
    assert len(n) == 5 and all(500 <= k < 1000 for k in n)
    assert fig.axes[0].get_xlim()[1] >= r.t[-1] - 0.1


def test_tracking_figure_draws_the_path_the_error_and_events(paper_online):
    res = paper_online
    fig = plot_tracking(res, every=200)
    assert fig.get_suptitle() == "End-effector path and position error"
    ax3, ax2 = fig.axes
    assert (ax3.get_xlabel(), ax3.get_ylabel(), ax3.get_zlabel()) == ("x (m)", "y (m)", "z (m)")
    (path,) = ax3.lines
    _, p = res.end_effector(200)
    np.testing.assert_allclose(np.array(path.get_data_3d()).T, p, rtol=0, atol=1e-15)
    assert ax3.texts[0].get_text().strip() == "0"  # the goal, by its index
    assert [t.get_text() for t in ax3.get_legend().get_texts()] == [
        "end effector",
        "planned (accommodated)",
    ]
    assert ax2.get_xlabel() == "t (s)" and ax2.get_ylabel() == "position error (mm)"
    assert ax2.get_yscale() == "log"
    err_line = _data_lines(ax2)[0]
    assert err_line.get_label() == "|P − planned|"
    t, err = res.position_error(200)
    np.testing.assert_array_equal(err_line.get_xdata(), t)
    np.testing.assert_allclose(err_line.get_ydata(), np.maximum(err, 1e-7) * 1000, rtol=1e-12)
    assert _horizontal_lines(ax2) == [1.0]  # the 1 mm tolerance
    _assert_event_markers(ax2, res, labelled=True)
    # drawn: far from the goal at the start, within 1 mm after the lock
    y = np.asarray(err_line.get_ydata())
    assert y[0] > 100.0 and y[t > res.first("lock").t + 2.0].max() < 1.0


def test_reconfiguration_figure_draws_the_arm_before_and_after(paper_online, paper5):
    res = paper_online
    fig = plot_reconfiguration(res)
    assert fig.get_suptitle() == "Goal 0: before and after the reconfiguration"
    g = res.goals[0]
    lock = f"joint 3 at {res.lock_angles_deg[3]:.2f}°"
    ax3 = fig.axes[0]
    labels = [t.get_text() for t in ax3.get_legend().get_texts()]
    assert labels == ["before (healthy)", "target", f"after ({lock})"]
    # each arm drawn from the base to its end effector: the healthy configuration and the
    # accommodated one, both at the goal
    arms = {ln.get_label(): np.array(ln.get_data_3d()).T for ln in ax3.lines}
    before, after = arms["before (healthy)"], arms[f"after ({lock})"]
    np.testing.assert_allclose(before[-1], paper5.position(g.q_nominal), atol=1e-12)
    np.testing.assert_allclose(after[-1], paper5.position(g.q_target), atol=1e-12)
    np.testing.assert_allclose(before[0], after[0], atol=1e-15)
    assert np.linalg.norm(after[-1] - g.goal.position) < 1e-3
    assert not np.allclose(g.q_nominal, g.q_target)  # the configuration did change


def test_one_goal_type_for_tasks_and_scenario_files(paper5, op):
    # a goal given as a configuration keeps it; its position and pitch come from the FK
    g = Goal.from_configuration(paper5, op.q_e, hold=0.5)
    np.testing.assert_array_equal(g.q, op.q_e)
    np.testing.assert_allclose(g.position, paper5.position(op.q_e), rtol=0, atol=0)
    assert g.pitch == pytest.approx(math.radians(10.0), abs=1e-12)
    # scenario files read into the same Goal (a hold until the end of the run by default)
    scen = Scenario.from_toml(Path(faultarm.__file__).parent / "models" / "scenario_example.toml")
    assert all(type(x) is Goal for x in scen.goals)
    assert faultarm.scenario.Goal is Goal
    # an unbounded hold needs a horizon
    with pytest.raises(
        ScenarioError, match="goal 0: held until the end of the run, which needs t_end"
    ):
        run_task(paper5, [Goal(op.position, op.pitch, op.yaw, hold=math.inf)])
    with pytest.raises(ScenarioError, match="q must be finite"):
        Goal(op.position, q=[0.0, math.nan])
