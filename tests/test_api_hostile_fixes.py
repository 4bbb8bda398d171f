"""Hostile arguments found by the hostile-input suite of issue 17 (run_task and
SupervisorOptions, the inverse kinematics, design, FMECA charts): each gives the library's
error in one line naming the argument, never a TypeError, an OverflowError, a RuntimeWarning,
a plain ValueError from deep inside or a run that never ends; nonsense is not accepted."""

from __future__ import annotations

import math

import numpy as np
import pytest

import faultarm
from faultarm.accommodation import Goal, SupervisorOptions, run_task
from faultarm.errors import ScenarioError


@pytest.fixture(scope="module")
def robot():
    return faultarm.Robot.load("paper5")


@pytest.fixture(scope="module")
def goal(robot):
    return Goal.from_configuration(robot, robot.configurations["operating_point"], hold=0.1)


def one_line(e: pytest.ExceptionInfo) -> str:
    msg = str(e.value)
    assert "\n" not in msg, msg
    return msg


# ------------------------------------------------------------------ SupervisorOptions
@pytest.mark.parametrize(
    "kw, match",
    [
        # below one step ClosedLoop.run does not advance: the motion never ended
        (dict(check_interval=1e-300), r"check_interval: must be at least one step \(dt = 0.0001"),
        (dict(check_interval=-(2**64)), "check_interval: must be positive"),
        (dict(check_interval=math.nan), "check_interval: must be finite"),
        (dict(check_interval=5e-5), "check_interval: must be at least one step"),
        (
            dict(dt=1e-3, check_interval=5e-4),
            r"check_interval: must be at least one step \(dt = 0.001 s\), got 0.0005",
        ),
        (dict(tolerance="abc"), "tolerance: expected a real number, got 'abc'"),
        (dict(tolerance=1 + 1j), "tolerance: expected a real number"),
        (dict(motion_time=b"1"), "motion_time: expected a real number"),
        (dict(motion_time=math.inf), "motion_time: must be finite"),
        (dict(voltage_margin=-0.5), "voltage_margin: must be positive"),
        (dict(limit_margin=math.nan), "limit_margin: must be finite"),
        (dict(max_observer_gain=None), "max_observer_gain: expected a real number"),
        (dict(record_every="1.0"), "record_every: expected an integer, got '1.0'"),
        (dict(record_every=1.0), "record_every: expected an integer"),
        (dict(record_every=0), "record_every: must be in"),
        (dict(record_every=2**64), "record_every: must be in"),
        (dict(tolerance=np.ones((2, 2))), r"tolerance: expected a real number, got array\(\[\[1"),
        (dict(branch=2), "branch: expected"),
        (dict(branch=[1]), "branch: expected"),
        (dict(sensor_motion=["lock"]), "sensor_motion"),
        (dict(controller_poles=5.0), "controller_poles: expected a list of poles"),
        (dict(observer_poles=["a"] * 10), "observer_poles: element 1: expected a number"),
    ],
)
def test_supervisor_options_are_checked(kw, match):
    with pytest.raises(ScenarioError, match="^SupervisorOptions: " + match) as e:
        SupervisorOptions(**kw)
    one_line(e)


def test_supervisor_options_keep_valid_values():
    o = SupervisorOptions(check_interval=1e-4, record_every=np.int64(3), branch="UP")
    assert o.check_interval == 1e-4 and type(o.record_every) is int and o.record_every == 3
    assert SupervisorOptions(controller_poles=np.array([-1.0, -2.0])).controller_poles == (
        -1.0,
        -2.0,
    )
    assert SupervisorOptions(observer_poles=[-1 + 1j, -1 - 1j]).observer_poles == (-1 + 1j, -1 - 1j)


def test_a_check_interval_of_one_step_ends(robot, goal):
    """The smallest check interval, one step, runs (each check a call) and ends."""
    opts = SupervisorOptions(check_interval=1e-4, record_every=10)
    out = run_task(robot, [goal], t_end=0.02, options=opts)
    assert out.result.t[-1] > 0.0189  # the last sample (every 10th step) before t_end


# ------------------------------------------------------------------------- run_task
@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(t_end=1e-300), r"^run_task: t_end: must be at least one step \(dt = 0.0001 s\)"),
        (dict(t_end="1"), "^run_task: t_end: expected a real number"),
        (dict(t_end=2j), "^run_task: t_end: expected a real number"),
        (dict(t_end=math.nan), "^run_task: t_end: must be finite"),
        (dict(q0=[0.5 + 0j] * 5), "^run_task: q0: element 1: expected a real number"),
        (dict(q0=1 + 1j), "^run_task: q0: expected a list of 5 numbers"),
        (dict(q0=[0.0] * 6), "^run_task: q0: expected a list of 5 numbers"),
        (dict(q0=[b"1"] + [0.0] * 4), "^run_task: q0: element 1: expected a real number"),
        (dict(locked=3), "^run_task: locked: expected a list"),
        (dict(locked=[2.5]), r"^run_task: locked: expected joint numbers \(1-based\), got 2.5"),
        (dict(locked=["3"]), "^run_task: locked: expected joint numbers"),
        (dict(faults=[1.0]), "^run_task: faults: element 1: expected a Fault"),
        (dict(faults=None), "^run_task: faults: expected a list"),
        (dict(sensors="ideal"), "^run_task: sensors: expected a Sensors"),
        (dict(residuals=1), "^run_task: residuals: expected a Residuals"),
        (dict(decision={}), "^run_task: decision: expected a Decision"),
        (dict(options={"dt": 1e-4}), "^run_task: options: expected a SupervisorOptions"),
    ],
)
def test_run_task_arguments(robot, goal, kw, match):
    with pytest.raises(ScenarioError, match=match) as e:
        run_task(robot, [goal], **kw)
    one_line(e)


def test_run_task_refuses_what_is_not_a_robot_or_a_task(robot, goal):
    with pytest.raises(ScenarioError, match="^run_task: robot: expected a faultarm.Robot"):
        run_task("paper5", [goal])
    with pytest.raises(ScenarioError, match="^run_task: task: expected a Task or a list of Goal"):
        run_task(robot, 3)
    with pytest.raises(ScenarioError, match="^run_task: task: expected a Task"):
        run_task(robot, "goal")
