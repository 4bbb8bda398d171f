"""Online fault accommodation: detect, isolate, lock, reconfigure and continue the task.

A *task* is a list of end-effector :class:`Goal` s (position, pitch, yaw, hold time), each
reached by a point-to-point motion: the controller is the paper's regulator designed at the
goal's configuration (:func:`faultarm.design.design` at ``q_goal``), and switching goals is a
:meth:`ClosedLoop.reconfigure <faultarm.simulate.ClosedLoop.reconfigure>`. :func:`run_task`
supervises the closed loop of :mod:`faultarm.simulate`: the Rust loop runs until an event (an
isolation, the end of a hold, a check of the motion) and returns; the supervisor decides,
re-designs, reconfigures and continues from the exact state (nothing is re-initialized: the
plant, the observers, the residual generators and the noise generator carry on).

What the supervisor does
------------------------
* **Actuator fault on joint j** (amplifier saturation, loss of effectiveness, jam, additive
  torque): brake joint j where it is (:meth:`ClosedLoop.brake`; the plant holds it from then
  on, its motor command is zeroed by the core), read its lock angle from its encoder one step
  later (from the observer's estimate if its sensor was already declared faulty), compute the
  alternative configuration of the current and every remaining goal with the position-priority
  locked inverse kinematics (:func:`faultarm.kinematics.locked_configuration`, level 1: the
  whole task; level 2: position, orientation given up pitch first; level 3: the nearest
  reachable position), check it (below), re-design controller and observer for the reduced arm
  (``design(robot, q_alt, locked=[j - 1])``), reconfigure and resume.
* **Sensor fault on joint j** (offset, drift, stuck encoder): re-design the observer without
  that sensor (``design(..., sensors=[the others])``) and take joint j's position for the
  control law from the observer (``position_from_estimate``), when (A, C) stays observable,
  and hold the current goal on the estimate. When it does not (the design raises
  :class:`~faultarm.errors.DesignError`; on ``paper5`` the angles of joints 1 and 5 do not
  enter gravity, so without their encoder they are unobservable) the supervisor makes a
  **safe stop**: every joint braked, the reason recorded. Observable in rank is not enough:
  without one encoder of joints 2-4 the default observer poles (5× the controller's) need
  gains of 3e5 to 3e7 (5.5e3 with every sensor), which amplify the encoder quantization
  beyond use; the poles are slowed down (2×, then 1× the controller's) until the gain is
  below ``max_observer_gain`` (2e4; about 1.3e3 to 4.9e3 at 1×), else a safe stop. The
  linear observer's estimate is good near the equilibrium it was designed at, not over a
  motion between goals (measured on paper5: errors of 34°, 55° and 424° on joints 2, 3, 4
  during the moves of the sweep task, taking joints 3 and 4 beyond their limits), so before
  the next goal's motion the joint is braked at its estimated angle and accommodated as a
  locked joint (``sensor_motion="lock"``, the default; ``"estimate"`` keeps it on the
  estimate). At that brake the residual generators are told too
  (:meth:`ClosedLoop.exclude_sensor <faultarm.simulate.ClosedLoop.exclude_sensor>`): the
  nonlinear observer and the bank stop using the faulty measurement and the momentum residual
  takes the nonlinear observer's (braked, so frozen) estimate of the joint for M(q) and
  g(q), so a drifting encoder no longer drags them (measured, drift 0.05 rad/s on joint 4,
  4 s after the lock: momentum residual at 0.35 instead of 0.42 of its threshold). Not at the
  isolation: see "Re-arming".
* **Unknown fault class** (a residual set that cannot isolate, such as the paper's single
  Luenberger residual): safe stop.
* **Re-arming.** After each reconfiguration the decision is re-armed (the core forgets the
  handled events) with the channels of the braked joint (or of the faulty sensor) disabled, so
  a second fault on another joint is still caught. It is one stage: every family armed
  ``rearm_delay`` (default 0.01 s) after an actuator fault's reconfiguration,
  ``sensor_rearm_delay`` (default 0.15 s) after a sensor fault's, and the observer bank left
  out for good once a sensor fault was handled. Measured on paper5 (largest |r|/threshold of
  the channels still enabled, after the reconfiguration, decision never re-armed):

  - *Actuator faults.* ``ClosedLoop.brake`` stops the nonlinear observer's estimate by the
    plant's plastic impulse, restarts the bank from it and the momentum residual from the new
    momentum. The paper's case (+5 V on joint 3 at 3 s): 0.31 (momentum), 0.14 (innovation),
    0.11 (bank) over the first 0.1 s, 0.36 at most to 6 s; the +5 V sweep of joints 1 to 5 at
    1 s in the three-goal task: 0.37, 0.17, 0.48 at most over the whole run; a jam of joint 3
    from t = 0: 0.62 in the first 10 ms. So no delay at all would do for these. The worst
    case found is a jam *during a motion* of joint 2 or 3 (onsets 1.40 to 1.80 s, joints 1 to
    5): the observers learn of the jam only at the brake, 0.4 ms later, and the neighbours'
    momentum channels reach 1.27 of the threshold for 1.5 ms after the reconfiguration, 0.77
    from 2 ms, 0.38 from 5 ms on. Over ±5 V saturations, zero effectiveness, +3 N m torques
    and jams on joints 1 to 5 at 1.0 s (hold) and 1.5 s (motion): below 1 from 1.5 ms on
    (one exception that no delay cures: after a jam of joint 1 at 1.55 s the level-3 plan
    of the last goal turns joint 4 by 220° at up to 15 rad/s, and the bank's joint-4 channel
    crosses its threshold 1.3 s after the lock; the earlier 0.5 s bank delay had the same
    false alarm). Hence 0.01 s, and no separate bank delay (the 0.5 s of the earlier
    two-stage scheme was needed only while the brake did not reach the residual generators).
  - *Sensor faults.* The residual generators keep using the faulty measurement until the
    joint is braked (below), so it throws the nonlinear observer's velocity and with it the
    momentum residual: for an offset on joint 2 or 3, 17 to 112 times its threshold at
    0.005 to 0.02 rad, above 1 for 26 to 31 ms (0.005 rad), 58 to 61 ms (0.02 rad), 77 to
    83 ms (0.05 rad), 93 to 108 ms (0.1 rad), 122 to 139 ms (0.2 rad on joint 2) after the
    isolation (with the isolation 2 ms after the onset and at the onset's step alike);
    offsets of joint 4 stay below 1 after 20 ms; the innovation of the other joints reaches
    6 times its threshold for 4 to 6 ms (0.2 rad). Hence 0.15 s (offsets up to 0.05 rad on
    joints 2 to 4: no false alarm to the end of the task). What still raises a false alarm
    (the earlier 0.5 s did the same, later): at 0.2 rad on joint 3 the momentum residual
    keeps a bias of 1.15 of its threshold (M and g at the faulty measurement) until the brake;
    after the brake the generators hold the joint where their estimate had followed the faulty
    measurement, so in the next motion offsets of 0.1 rad and more on joint 2 or 3 bias the
    momentum residual of joint 1 to 1.2 to 2.7 times its threshold (a false actuator
    isolation, then a safe stop on the sweep task); an encoder of joint 3 stuck during a motion
    and isolated as such leaves the residuals on a stuck value and raises a false actuator
    alarm at the arm time. The observer bank's channels of joints 2-4 are biased by the faulty
    measurement of a neighbour for as long as it runs (0.02 rad on joint 2 or 3: 1.0 to 1.5
    times their threshold, before and after the brake), so the bank stays out.
    ``exclude_sensor`` at the isolation is worse: the nonlinear observer's estimate of the joint
    then runs open loop from the thrown state (errors of 0.25 rad for a 0.005 rad offset of
    joint 2, 1.1 to 14.6 rad for 0.02 rad on joints 2 and 3, by the brake 0.6 to 1 s later;
    momentum residual up to 600 times its threshold, the bank up to 700 times), hence it is
    applied at the brake only (see "Core support" below).

Checks before moving (never a target outside the limits)
--------------------------------------------------------
Every target configuration, nominal or alternative, is checked before it is commanded: within
the joint limits of eq. 6 (``robot.lower_limits``/``upper_limits``), and the equilibrium
voltages of the free joints v_e = (N Kc K)⁻¹ g(q) within ``voltage_margin`` (default 0.9) of
the amplifier limit (a braked joint needs none: the brake holds it). A nominal goal that fails
raises :class:`~faultarm.errors.ScenarioError` before anything runs; an alternative
configuration that fails (both branches tried) makes a safe stop with the reason. During the
motion the core clips every command at ±voltage_limit.

What a locked joint gives up (paper5 structure)
-----------------------------------------------
* joint 1: the end effector stays in the vertical plane q1 = lock angle; the reachable set
  shrinks from a volume to that plane. Goals off the plane are served at level 3 (the nearest
  reachable position, its distance reported) or, with ``unreachable="stop"``, stop the task.
* joints 2, 3, 4: the three parallel joints are redundant for positioning in the arm plane;
  the position is kept exactly (level 2) and the pitch follows from it (given up, reported).
* joint 5: the yaw is fixed at the lock angle; position and pitch are kept.

Goals and timing
----------------
A goal's motion has a time budget (``Goal.motion_time`` or ``motion_time``, default 2 s); the
motion runs in checks of ``check_interval`` (default 0.05 s) until the end effector, from the
measurements (the estimate for a faulty sensor), is within ``tolerance`` (default 1 mm) of the
planned position; the hold then runs in one call. After a fault handled during a goal the
motion to the alternative configuration starts over and the hold counts from the new arrival.
``t_end`` stops the whole run (after the last goal, the last goal is held until ``t_end``).

Core support, and what is still missing
---------------------------------------
``ClosedLoop.brake`` (rust/sim.rs ``Simulation::brake``) stops the nonlinear observer's
estimate by the same plastic impulse as the plant, restarts every bank observer from it and
restarts the momentum residual; ``exclude_sensor`` takes a measurement out of the residual
generators. What is missing for a sensor fault: ``exclude_sensor`` leaves the nonlinear
observer's estimate of the joint where the faulty measurement took it and stops correcting
it, so unless the joint is braked it diverges. It should re-initialize that joint's position
and velocity in the nonlinear observer and the bank from the linear observer's estimate (which
is re-designed without the sensor) and keep correcting them with the linear observer's ŷ_j in
place of y_j; then the momentum residual and the bank could be re-armed within milliseconds
of a sensor isolation and would stay unbiased after the lock.

Public names: :class:`Goal`, :class:`Task`, :class:`TimelineEvent`, :class:`GoalReport`,
:class:`AccommodationResult`, :func:`run_task`, :func:`run_scenario` (scenario files with
``accommodation = true``), :func:`default_decision`, and the figures
:func:`plot_timeline`, :func:`plot_tracking`, :func:`plot_reconfiguration`.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from faultarm.errors import DesignError, IKError, ScenarioError
from faultarm.kinematics import (
    IKSolution,
    arm_geometry,
    arm_plane_coordinates,
    inverse_kinematics,
    limit_violations,
    locked_configuration,
    tool_pitch_yaw,
)
from faultarm.robot import Robot

if TYPE_CHECKING:  # imported where used: faultarm.design pulls in python-control (about 2 s)
    from matplotlib.figure import Figure

    from faultarm.design import Design
    from faultarm.simulate import (
        ClosedLoop,
        Decision,
        Fault,
        Residuals,
        Sensors,
        SimulationResult,
    )

__all__ = [
    "Goal",
    "Task",
    "TimelineEvent",
    "GoalReport",
    "AccommodationResult",
    "run_task",
    "run_scenario",
    "default_decision",
    "plot_timeline",
    "plot_tracking",
    "plot_reconfiguration",
]

DEG = math.pi / 180.0

#: Kinds of timeline events, in the order they usually happen.
EVENT_KINDS = (
    "goal_start",  # a goal's motion starts (its regulator is switched in)
    "goal_reached",  # within the tolerance of the planned position
    "goal_timeout",  # the motion budget ran out before the goal was reached
    "hold_end",  # the goal's hold time is over
    "onset",  # a fault starts (from the fault list: the ground truth, not a decision)
    "detection",  # a residual crossed its threshold (family, joint)
    "isolation",  # the decision named the class and the joint
    "lock",  # the supervisor braked a joint (angle in the detail)
    "sensor_replaced",  # a faulty measurement replaced by the observer's estimate
    "reconfigure",  # new controller and observer designed and switched in
    "resume",  # the task continues (with the goal's new target)
    "rearm",  # the decision re-armed after a fault (arm time and families in the detail)
    "unreachable",  # a goal is reachable only at level 3 (nearest position)
    "safe_stop",  # every joint braked (reason in the detail)
)


def default_decision() -> Decision:
    """The FDI decision used by default: momentum 1.5 N m, innovation 5e-4 rad, observer
    bank 2e-3 rad, armed from t = 0 (no false alarm on paper5's motions from home)."""
    from faultarm.simulate import Decision

    return Decision(thresholds={"momentum": 1.5, "innovation": 5e-4, "observer_bank": 2e-3})


# ============================================================================ task
@dataclass(frozen=True)
class Goal:
    """One end-effector goal.

    Attributes
    ----------
    position : (3,) point of the end effector in the base frame (m).
    pitch, yaw : q2 + q3 + q4 and q5 (rad), the paper's orientation (paper5 structure);
        None leaves the component free.
    hold : time to hold the goal once reached (s).
    motion_time : time budget of the motion (s); None: :func:`run_task`'s ``motion_time``.
    name : a label for reports.
    """

    position: np.ndarray
    pitch: float | None = None
    yaw: float | None = None
    hold: float = 1.0
    motion_time: float | None = None
    name: str = ""

    def __post_init__(self):
        p = np.asarray(self.position, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ScenarioError(f"goal {self.name!r}: position must be 3 finite numbers (m)")
        object.__setattr__(self, "position", p.copy())
        for k in ("pitch", "yaw"):
            v = getattr(self, k)
            if v is not None:
                if not math.isfinite(float(v)):
                    raise ScenarioError(f"goal {self.name!r}: {k} must be finite (rad)")
                object.__setattr__(self, k, float(v))
        if not (math.isfinite(self.hold) and self.hold >= 0):
            raise ScenarioError(f"goal {self.name!r}: hold must be a non-negative time (s)")
        if self.motion_time is not None and not (
            math.isfinite(self.motion_time) and self.motion_time > 0
        ):
            raise ScenarioError(f"goal {self.name!r}: motion_time must be a positive time (s)")

    @classmethod
    def from_configuration(
        cls, robot: Robot, q, *, hold: float = 1.0, motion_time=None, name: str = ""
    ) -> Goal:
        """The goal (position, pitch, yaw) of the configuration ``q`` (rad), from the FK."""
        q = np.asarray(q, dtype=float)
        pitch = yaw = None
        if arm_geometry(robot) is not None:
            pitch, yaw = tool_pitch_yaw(robot, q)
        return cls(robot.position(q), pitch, yaw, hold, motion_time, name)

    def describe(self) -> str:
        """One line: the goal's position, pitch, yaw and hold."""
        p = ", ".join(f"{v:.4f}" for v in self.position)
        s = f"P = ({p}) m"
        if self.pitch is not None:
            s += f", pitch {math.degrees(self.pitch):.2f}°"
        if self.yaw is not None:
            s += f", yaw {math.degrees(self.yaw):.2f}°"
        return (f"{self.name}: " if self.name else "") + s


@dataclass(frozen=True)
class Task:
    """A list of goals, reached one after the other."""

    goals: tuple[Goal, ...]
    name: str = ""

    def __post_init__(self):
        g = tuple(self.goals)
        if not g:
            raise ScenarioError("task: no goal")
        if not all(isinstance(x, Goal) for x in g):
            raise ScenarioError("task: every goal must be a faultarm.accommodation.Goal")
        object.__setattr__(self, "goals", g)

    def __iter__(self) -> Iterator[Goal]:
        return iter(self.goals)

    def __len__(self) -> int:
        return len(self.goals)

    def __getitem__(self, k: int) -> Goal:
        return self.goals[k]

    @property
    def duration(self) -> float:
        """Sum of the hold times (s), a lower bound of the task's duration."""
        return float(sum(g.hold for g in self.goals))


# ============================================================================ results
@dataclass(frozen=True)
class TimelineEvent:
    """An event of the run: time (s), kind (see :data:`EVENT_KINDS`), joint (1-based), goal
    (0-based index), and a human-readable detail."""

    t: float
    kind: str
    joint: int | None = None
    goal: int | None = None
    detail: str = ""

    def __str__(self) -> str:
        s = f"{self.t:8.4f} s  {self.kind:<15}"
        if self.joint is not None:
            s += f" joint {self.joint}"
        if self.goal is not None:
            s += f" goal {self.goal}"
        if self.detail:
            s += f"  {self.detail}"
        return s


@dataclass
class GoalReport:
    """What was achieved for one goal.

    Attributes
    ----------
    index : 0-based goal index; goal : the goal.
    status : "reached" (the planned position, within the tolerance of the goal's),
        "nearest reachable" (level 3, the goal farther than the tolerance from anything the
        locked arm reaches), "not reached" (budget ran out, or the run ended), "not started"
        (after a safe stop or the end of the run).
    q_nominal : the healthy arm's configuration for the goal (rad).
    q_target : the configuration last commanded for the goal (rad), None if not started.
    plan : the IKSolution of ``q_target`` (level, given_up, reason).
    level : accommodation level of the plan (1 whole task, 2 position kept, 3 nearest position).
    given_up : what the plan gives up (m for "position", rad for angles), from ``plan``.
    lost : sentences: what the locked arm gave up for this goal.
    position_error : |P(q) − goal position| at the end of the goal, on the plant's true q (m).
    orientation_error : geodesic angle to the goal's orientation at the end (deg); the
        components left free (None) do not count. pitch_error, yaw_error: signed (deg).
    t_start, t_reached, t_end : times (s); t_reached None when not reached.
    faults_handled : joints (1-based) isolated and accommodated while this goal was active.
    time_to_recover : from the fault's onset to the time the end effector is back within the
        tolerance of the planned position for good (s); 0 when it never left it; None when no
        fault was handled during the goal or it did not recover.
    time_to_recover_from_isolation : the same from the isolation (s).
    peak_deviation : the largest distance of the end effector from the planned position
        between the fault's onset and the end of the goal (m).
    """

    index: int
    goal: Goal
    status: str = "not started"
    q_nominal: np.ndarray | None = None
    q_target: np.ndarray | None = None
    plan: IKSolution | None = None
    level: int | None = None
    given_up: dict[str, float] = field(default_factory=dict)
    lost: list[str] = field(default_factory=list)
    position_error: float = float("nan")
    orientation_error: float = float("nan")
    pitch_error: float | None = None
    yaw_error: float | None = None
    t_start: float | None = None
    t_reached: float | None = None
    t_end: float | None = None
    faults_handled: list[int] = field(default_factory=list)
    time_to_recover: float | None = None
    time_to_recover_from_isolation: float | None = None
    peak_deviation: float | None = None

    def summary(self) -> str:
        """One line: what was achieved for this goal, what was given up, recovery."""
        s = f"goal {self.index} ({self.goal.describe()}): {self.status}"
        if self.status != "not started":
            s += (
                f"; |ΔP| = {self.position_error * 1000:.3f} mm, orientation error "
                f"{self.orientation_error:.3f}°, level {self.level}"
            )
        if self.time_to_recover is not None:
            s += (
                f"; recovered {self.time_to_recover:.3f} s after the onset (peak deviation "
                f"{(self.peak_deviation or 0.0) * 1000:.3f} mm)"
            )
        if self.lost:
            s += "; " + "; ".join(self.lost)
        return s


@dataclass
class AccommodationResult:
    """The outcome of :func:`run_task`.

    Attributes
    ----------
    robot : the plant; task : the task.
    result : the whole run as one :class:`~faultarm.simulate.SimulationResult` (segments
        concatenated, no gap, no repeated sample).
    timeline : events in time order (:class:`TimelineEvent`).
    goals : one :class:`GoalReport` per goal.
    locked : {joint (1-based): lock angle (rad)} as the supervisor read it.
    faulty_sensors : joints whose measurement is replaced by the estimate.
    safe_stop : the reason of a safe stop, None when the run ended normally.
    designs : (t, Design) switched in, in order (the first at t = 0).
    targets : (t, goal index, target position (3,)) from each reconfiguration on.
    thresholds : the decision's thresholds (for the figures).
    """

    robot: Robot
    task: Task
    result: SimulationResult
    timeline: list[TimelineEvent]
    goals: list[GoalReport]
    locked: dict[int, float]
    faulty_sensors: list[int]
    safe_stop: str | None
    designs: list[tuple[float, Design]]
    targets: list[tuple[float, int, np.ndarray]]
    thresholds: dict[str, object] = field(default_factory=dict)

    @property
    def lock_angles_deg(self) -> dict[int, float]:
        """{joint: lock angle (deg)}."""
        return {j: math.degrees(a) for j, a in self.locked.items()}

    @property
    def lock_angle(self) -> float | None:
        """The first lock angle (deg), None when no joint was locked."""
        return next(iter(self.lock_angles_deg.values()), None)

    @property
    def completed(self) -> bool:
        """Every goal reached (level ≤ 2) and no safe stop."""
        return self.safe_stop is None and all(g.status == "reached" for g in self.goals)

    def events(self, kind: str | None = None) -> list[TimelineEvent]:
        """Timeline events of one kind (all when None)."""
        return [e for e in self.timeline if kind is None or e.kind == kind]

    def first(self, kind: str) -> TimelineEvent | None:
        """The first timeline event of ``kind``, or None."""
        ev = self.events(kind)
        return ev[0] if ev else None

    def target_position(self) -> np.ndarray:
        """(steps, 3): the planned end-effector position in force at each sample (m)."""
        t = self.result.t
        out = np.full((t.size, 3), np.nan)
        for k, (t0, _, p) in enumerate(self.targets):
            t1 = self.targets[k + 1][0] if k + 1 < len(self.targets) else math.inf
            out[(t >= t0 - 1e-12) & (t < t1 - 1e-12)] = p
        return out

    def end_effector(self, every: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """(t, P (k, 3)) of the plant's end effector, every ``every`` samples (m)."""
        t = self.result.t[::every]
        return t, np.array([self.robot.position(q) for q in self.result.q[::every]])

    def position_error(self, every: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """(t, |P(q) − planned position|) against time (m), every ``every`` samples."""
        t, p = self.end_effector(every)
        return t, np.linalg.norm(p - self.target_position()[::every], axis=1)

    def limit_excursion(self) -> np.ndarray:
        """(n,) how far each joint went beyond its limits of eq. 6 during the run (rad, 0 when
        it stayed inside), on the plant's true angles."""
        q = self.result.q
        lo, hi = self.robot.lower_limits, self.robot.upper_limits
        return np.maximum(np.maximum(lo - q.min(axis=0), q.max(axis=0) - hi), 0.0)

    def voltage_excursion(self) -> np.ndarray:
        """(n,) how far the commanded and the applied voltages went beyond ±voltage_limit (V)."""
        r = self.result
        vmax = np.maximum(np.abs(r.v_cmd).max(axis=0), np.abs(r.v_applied).max(axis=0))
        return np.maximum(vmax - self.robot.motors.voltage_limit, 0.0)

    def summary(self) -> str:
        """The timeline, one line per goal and the locks, as text."""
        lines = [f"task {self.task.name or ''} on {self.robot.name}".strip()]
        lines += [str(e) for e in self.timeline]
        lines += [g.summary() for g in self.goals]
        if self.locked:
            lines.append(
                "locked: "
                + ", ".join(f"joint {j} at {a:.4f}°" for j, a in self.lock_angles_deg.items())
            )
        if self.safe_stop:
            lines.append(f"safe stop: {self.safe_stop}")
        return "\n".join(lines)

    # figures
    def plot_timeline(self, **kw) -> Figure:
        """See :func:`plot_timeline`."""
        return plot_timeline(self, **kw)

    def plot_tracking(self, **kw) -> Figure:
        """See :func:`plot_tracking`."""
        return plot_tracking(self, **kw)

    def plot_reconfiguration(self, **kw) -> Figure:
        """See :func:`plot_reconfiguration`."""
        return plot_reconfiguration(self, **kw)


# ============================================================================ helpers
_DESIGN_CACHE: weakref.WeakKeyDictionary[Robot, dict] = weakref.WeakKeyDictionary()


def _design(robot: Robot, q, locked: Iterable[int], sensors, dt, cpoles, opoles) -> Design:
    """:func:`faultarm.design.design`, memoized per robot (pole placement is the slow part)."""
    from faultarm.design import design

    lk = tuple(sorted(int(j) for j in locked))
    se = None if sensors is None else tuple(sorted(int(s) for s in sensors))
    key = (
        tuple(np.asarray(q, dtype=float).round(14).tolist()),
        lk,
        se,
        float(dt),
        tuple(complex(p) for p in cpoles),
        tuple(complex(p) for p in opoles),
    )
    cache = _DESIGN_CACHE.setdefault(robot, {})
    if key not in cache:
        if len(cache) > 256:
            cache.clear()
        m = robot.n - len(lk)
        cp = cpoles if len(cpoles) == 2 * m else tuple(cpoles)[: 2 * m]
        op = opoles if len(opoles) == 2 * m else tuple(opoles)[: 2 * m]
        cache[key] = design(
            robot,
            np.asarray(q, dtype=float),
            dt=dt,
            controller_poles=cp,
            observer_poles=op,
            locked=list(lk) or None,
            sensors=None if se is None else list(se),
        )
    return cache[key]


def _rotation_angle(ra: np.ndarray, rb: np.ndarray) -> float:
    m = ra.T @ rb
    a = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
    return float(math.atan2(0.5 * np.linalg.norm(a), 0.5 * (np.trace(m) - 1.0)))


def _orientation_errors(robot: Robot, goal: Goal, q) -> tuple[float, float | None, float | None]:
    """(geodesic error (deg), pitch error (deg), yaw error (deg)) of ``q`` against the goal.

    For the paper5 structure the target rotation is the one of ``q`` with its pitch and yaw
    replaced by the goal's (in the arm plane of ``q``), so free components do not count.
    """
    q = np.asarray(q, dtype=float)
    if arm_geometry(robot) is None or (goal.pitch is None and goal.yaw is None):
        return 0.0, None, None
    pm, ym = tool_pitch_yaw(robot, q)
    qt = q.copy()
    pe = ye = None
    if goal.pitch is not None:
        pe = math.remainder(pm - goal.pitch, 2 * math.pi)
        qt[3] -= pe
    if goal.yaw is not None:
        ye = math.remainder(ym - goal.yaw, 2 * math.pi)
        qt[4] -= ye
    ang = _rotation_angle(robot.fk(qt)[:3, :3], robot.fk(q)[:3, :3])
    return (
        math.degrees(ang),
        None if pe is None else math.degrees(pe),
        None if ye is None else math.degrees(ye),
    )


def _lost_text(robot: Robot, locked: Mapping[int, float], plan: IKSolution | None) -> list[str]:
    """Sentences: what the locked joints take away, and what the plan gives up in numbers."""
    out = []
    paper5 = arm_geometry(robot) is not None
    for j, a in sorted(locked.items()):
        ad = math.degrees(a)
        if not paper5:
            out.append(f"joint {j} locked at {ad:.3f}°: one degree of freedom lost")
        elif j == 1:
            out.append(
                f"joint 1 locked at {ad:.3f}°: the end effector stays in the vertical plane "
                f"q1 = {ad:.3f}° (the reachable set shrinks from a volume to that plane)"
            )
        elif j in (2, 3, 4):
            out.append(
                f"joint {j} locked at {ad:.3f}°: joints 2-4 keep the position in the arm plane, "
                "the pitch is no longer free (set by the position)"
            )
        elif j == 5:
            out.append(f"joint 5 locked at {ad:.3f}°: the yaw is fixed at {ad:.3f}°")
    if plan is not None and plan.given_up:
        g = plan.given_up
        parts = []
        if "position" in g:
            parts.append(f"position missed by {g['position'] * 1000:.3f} mm")
        for k in ("pitch", "yaw", "orientation"):
            if k in g and abs(g[k]) > 1e-9:
                parts.append(f"{k} given up by {math.degrees(g[k]):.4f}°")
        if parts:
            out.append("given up: " + ", ".join(parts))
    return out


def _exclude_sensor(cl: ClosedLoop, joint: int) -> None:
    """The residual generators stop using the measurement of ``joint`` (1-based)."""
    cl.exclude_sensor(joint)


def _concat(segments: Sequence[SimulationResult]) -> SimulationResult:
    """The segments as one result (segments that recorded no sample keep their events)."""
    from faultarm.simulate import SimulationResult

    return SimulationResult.concat(segments)


class _SafeStop(Exception):
    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


# ============================================================================ supervisor
class _Supervisor:
    def __init__(
        self,
        robot: Robot,
        task: Task,
        *,
        faults,
        sensors,
        residuals,
        decision,
        dt,
        t_end,
        q0,
        locked,
        tolerance,
        motion_time,
        check_interval,
        rearm_delay,
        sensor_rearm_delay,
        voltage_margin,
        limit_margin,
        max_observer_gain,
        sensor_motion,
        unreachable,
        record_every,
        controller_poles,
        observer_poles,
        branch,
    ):
        self.robot = robot
        self.task = task
        self.faults = list(faults)
        self.dt = float(dt)
        self.t_end = math.inf if t_end is None else float(t_end)
        self.tol = float(tolerance)
        self.motion_time = float(motion_time)
        self.check_interval = float(check_interval)
        for name, v in (("rearm_delay", rearm_delay), ("sensor_rearm_delay", sensor_rearm_delay)):
            if not (math.isfinite(v) and v >= 0):
                raise ScenarioError(f"{name}: must be a non-negative time (s), got {v}")
        self.rearm_delay = float(rearm_delay)
        self.sensor_rearm_delay = float(sensor_rearm_delay)
        self.bank_usable = True
        self.voltage_margin = float(voltage_margin)
        self.limit_margin = float(limit_margin)
        self.max_observer_gain = float(max_observer_gain)
        if sensor_motion not in ("lock", "estimate"):
            raise ScenarioError(f"sensor_motion: 'lock' or 'estimate', got {sensor_motion!r}")
        self.sensor_motion = sensor_motion
        if unreachable not in ("nearest", "stop"):
            raise ScenarioError(f"unreachable: 'nearest' or 'stop', got {unreachable!r}")
        self.unreachable = unreachable
        self.cpoles = tuple(controller_poles)
        self.opoles = tuple(observer_poles)
        self.branch = branch
        self.base_decision = decision
        self.decision = decision
        self.timeline: list[TimelineEvent] = []
        self.locked: dict[int, float] = {}
        self.bad_sensors: list[int] = []
        self.designs: list[tuple[float, Design]] = []
        self.targets: list[tuple[float, int, np.ndarray]] = []
        self.safe_stop: str | None = None
        self.reports = [GoalReport(i, g) for i, g in enumerate(task)]
        self.isolations: list[tuple[float, int, int]] = []  # (t, joint, goal)
        self._seen: set[tuple] = set()
        self.q0 = np.asarray(q0, dtype=float)
        # nominal plans (healthy arm), checked before anything runs
        hint = self.q0
        for rep in self.reports:
            g = rep.goal
            sol = inverse_kinematics(robot, g.position, g.pitch, g.yaw, q0=hint, branch=branch)
            if not sol.success:
                raise ScenarioError(
                    f"goal {rep.index}: not reachable by the healthy arm: {sol.reason}"
                )
            problem = self._check_target(sol.q, set())
            if problem:
                raise ScenarioError(f"goal {rep.index}: {problem}")
            rep.q_nominal = sol.q.copy()
            hint = sol.q
        self.initial_locked = [] if locked is None else sorted({int(j) for j in locked})
        for j in self.initial_locked:
            if not 1 <= j <= robot.n:
                raise ScenarioError(f"locked: joint {j} does not exist (1..{robot.n})")
        self.sensors = sensors
        self.residuals = residuals
        self.record_every = int(record_every)

    # ------------------------------------------------------------- events
    def event(self, t, kind, joint=None, goal=None, detail=""):
        self.timeline.append(TimelineEvent(float(t), kind, joint, goal, detail))

    def _free(self) -> list[int]:
        return [k for k in range(self.robot.n) if (k + 1) not in self.locked]

    # ------------------------------------------------------------- checks and plans
    def _check_target(self, q, locked: set[int]) -> str | None:
        """Why ``q`` may not be commanded (joint limits, equilibrium voltages), or None."""
        viol = limit_violations(self.robot, q)
        if viol:
            j, v, bound, lim = viol[0]
            return (
                f"target outside the joint limits of eq. 6: q{j} = {math.degrees(v):.3f}° "
                f"beyond its {bound} limit {math.degrees(lim):.3f}°"
            )
        lo, hi, m = self.robot.lower_limits, self.robot.upper_limits, self.limit_margin
        for k in range(self.robot.n):
            if (k + 1) in locked:
                continue  # held by its brake wherever it is
            if not lo[k] + m <= q[k] <= hi[k] - m:
                return (
                    f"target q{k + 1} = {math.degrees(q[k]):.3f}° is within the margin "
                    f"{math.degrees(m):.2f}° of its limits [{math.degrees(lo[k]):.1f}°, "
                    f"{math.degrees(hi[k]):.1f}°] (eq. 6): the motion could overshoot them"
                )
        ve = self.robot.equilibrium_voltage(q)
        vl = self.robot.motors.voltage_limit
        for k in range(self.robot.n):
            if (k + 1) in locked:
                continue
            if abs(ve[k]) > self.voltage_margin * vl[k]:
                return (
                    f"holding the target needs {ve[k]:.3f} V on joint {k + 1}, beyond "
                    f"{self.voltage_margin:.0%} of its amplifier limit {vl[k]:.3g} V"
                )
        return None

    def plan(self, i: int, hint) -> IKSolution:
        """The configuration for goal i with the current locks (raises _SafeStop).

        Candidates: the position-priority locked IK on both branches (and, joint 1 locked on
        the paper5 structure, the closed form at the target projected on the arm's plane,
        which keeps the pitch and yaw); the admissible ones (limits with the margin,
        equilibrium voltages) are ranked by level, position error (µm), orientation error,
        then distance from the current configuration (continuity: no needless reconfiguration
        of the elbow).
        """
        g = self.reports[i].goal
        hint = np.asarray(hint, dtype=float)
        if not self.locked:
            sol = inverse_kinematics(
                self.robot, g.position, g.pitch, g.yaw, q0=hint, branch=self.branch
            )
            if not sol.success:  # pragma: no cover - checked at the start
                raise _SafeStop(f"goal {i}: {sol.reason}")
            return sol
        problems = []
        cands: list[IKSolution] = []
        branches = [self.branch] + [b for b in (1, -1) if b != self.branch]
        for br in branches:
            try:
                sol = locked_configuration(
                    self.robot, g.position, g.pitch, g.yaw, locked=dict(self.locked),
                    q0=hint, branch=br,
                )  # fmt: skip
            except (ValueError, IKError) as e:
                problems.append(str(e))
                continue
            cands.append(sol)
            if sol.method.startswith("numeric"):
                break  # the numerical solver does not depend on the branch
        cands += self._plane_candidates(g, hint, branches)
        good = []
        for sol in cands:
            problem = None if sol.within_limits else sol.reason
            problem = problem or self._check_target(sol.q, set(self.locked))
            if problem:
                problems.append(f"{sol.method}: {problem}")
                continue
            dist = float(np.abs(np.remainder(sol.q - hint + np.pi, 2 * np.pi) - np.pi).sum())
            key = (
                sol.level,
                round(sol.position_error * 1e6),
                round(sol.orientation_error, 6),
                dist,
            )
            good.append((key, sol))
        if not good:
            raise _SafeStop(
                f"goal {i}: no admissible alternative configuration with joints "
                f"{sorted(self.locked)} locked: " + "; ".join(dict.fromkeys(problems))
            )
        best = min(good, key=lambda t: t[0])[1]
        if best.level >= 3 and best.position_error > self.tol and self.unreachable == "stop":
            raise _SafeStop(
                f"goal {i}: the position is out of the locked arm's reach by "
                f"{best.position_error * 1000:.3f} mm "
                f"({'; '.join(_lost_text(self.robot, self.locked, None))})"
            )
        return best

    def _plane_candidates(self, g: Goal, hint, branches) -> list[IKSolution]:
        """Joint 1 locked alone (paper5 structure, no lateral offset): the goal projected on
        the arm's vertical plane (the nearest point of the plane), solved by the closed form
        with the goal's yaw and the pitch nearest the goal's that gives an admissible target
        (pitch scanned outwards in steps of 0.5°, up to ±90°)."""
        geo = arm_geometry(self.robot)
        if geo is None or set(self.locked) != {1} or abs(geo.lateral_offset) > 1e-12:
            return []
        a = self.locked[1]
        qh = hint.copy()
        qh[0] = a
        _, origin, d = arm_plane_coordinates(self.robot, qh)
        rel = g.position - origin
        proj = origin + float(rel @ d) * d + np.array([0.0, 0.0, g.position[2]])
        dist = float(np.linalg.norm(g.position - proj))
        pitch0 = g.pitch if g.pitch is not None else float(qh[1:4].sum())
        out = []
        deltas = sorted(np.radians(np.arange(-90.0, 90.25, 0.5)), key=abs)
        for br in branches:
            for delta in deltas:
                if out and abs(delta) > abs(out[0].given_up.get("pitch", 0.0)) + 1e-9:
                    break  # no better pitch on this branch
                sol = inverse_kinematics(self.robot, proj, pitch0 + delta, g.yaw, q0=qh, branch=br)
                if not sol.success or abs(math.remainder(sol.q[0] - a, 2 * math.pi)) > 1e-9:
                    continue
                if self._check_target(sol.q, {1}):
                    continue
                ori, pe, ye = _orientation_errors(self.robot, g, sol.q)
                level = (1 if ori <= 1e-7 else 2) if dist <= 1e-9 else 3
                given = {} if dist <= 1e-9 else {"position": dist}
                if pe is not None and abs(pe) > 1e-9:
                    given["pitch"] = math.radians(pe)
                if ye is not None and abs(ye) > 1e-9:
                    given["yaw"] = math.radians(ye)
                out.append(
                    replace(
                        sol,
                        success=level == 1,
                        level=level,
                        position_error=dist,
                        orientation_error=math.radians(ori),
                        pitch_error=None if pe is None else math.radians(pe),
                        yaw_error=None if ye is None else math.radians(ye),
                        given_up=given,
                        locked={1: a},
                        target_position=g.position.copy(),
                        method="closed form on the plane of joint 1",
                        reason=(
                            f"level {level}: the goal projected on the vertical plane q1 = "
                            f"{math.degrees(a):.4f}° ({dist:.6g} m away), pitch "
                            f"{math.degrees(pitch0 + delta):.2f}° (the goal's "
                            f"{math.degrees(pitch0):.2f}°), yaw kept"
                        ),
                    )
                )
                break
        return out

    def measured_q(self) -> np.ndarray:
        """The supervisor's knowledge of q: the last measurement, the estimate for faulty
        sensors, the lock angle for locked joints."""
        # the last recorded measurement (with record_every > 1 a short segment may hold none)
        seg = next((s for s in reversed(self.cl.segments) if s.t.size), None)
        q = self.q0.copy() if seg is None else seg.y[-1].copy()
        if self.bad_sensors:
            q_hat, _ = self.cl.estimate()
            for j in self.bad_sensors:
                q[j - 1] = q_hat[j - 1]
        for j, a in self.locked.items():
            q[j - 1] = a
        return q

    def switch(self, i: int, sol: IKSolution, kind: str = "goal_start", detail: str = "") -> None:
        """Design at ``sol.q`` for the reduced arm and the good sensors; reconfigure."""
        free = self._free()
        sensors = [k for k in free if (k + 1) not in self.bad_sensors]
        if not sensors:
            raise _SafeStop("no healthy sensor left on the free joints")
        d = self._design_for(i, sol.q, sensors if len(sensors) < len(free) else None)
        pfe = [(k + 1) in self.bad_sensors for k in range(self.robot.n)]
        self.cl.reconfigure(d, decision=self.decision, position_from_estimate=pfe)
        t = self.cl.t
        self.designs.append((t, d))
        self.targets.append((t, i, self.robot.position(sol.q)))
        rep = self.reports[i]
        rep.q_target = sol.q.copy()
        rep.plan = sol
        rep.level = sol.level
        rep.given_up = dict(sol.given_up)
        rep.lost = _lost_text(self.robot, self.locked, sol)
        if rep.t_start is None:
            rep.t_start = t
        self.event(t, kind, goal=i, detail=detail)
        if sol.level >= 3 and sol.position_error > self.tol:
            self.event(
                t,
                "unreachable",
                goal=i,
                detail=f"nearest reachable position, {sol.position_error * 1000:.3f} mm away",
            )

    def _design_for(self, i: int, q, sensors) -> Design:
        """The design at ``q`` for the free joints; with a sensor missing, the observer poles
        are slowed down (its default 5× the controller's, then 2×, then 1×) until its gain
        stays below ``max_observer_gain``: a pair (A, C) that is observable in rank only (the
        missing angle seen through the gravity coupling alone) needs gains that amplify the
        encoder quantization beyond use. None qualifies: safe stop (raises _SafeStop)."""
        locked = [j - 1 for j in self.locked]
        if sensors is None:
            try:
                return _design(self.robot, q, locked, None, self.dt, self.cpoles, self.opoles)
            except DesignError as e:
                raise _SafeStop(f"re-design for goal {i} failed: {e}") from None
        m = self.robot.n - len(locked)
        cp = self.cpoles[: 2 * m]
        tries = [self.opoles] + [tuple(k * p for p in cp) for k in (2.0, 1.0)]
        gains = []
        for op in tries:
            try:
                d = _design(self.robot, q, locked, sensors, self.dt, self.cpoles, op)
            except DesignError as e:
                raise _SafeStop(
                    f"sensor{'s' if len(self.bad_sensors) > 1 else ''} of joint"
                    f"{'s' if len(self.bad_sensors) > 1 else ''} "
                    f"{', '.join(map(str, self.bad_sensors))} lost: {e}"
                ) from None
            gain = float(np.abs(d.L).max())
            if gain <= self.max_observer_gain:
                return d
            gains.append(gain)
        raise _SafeStop(
            f"sensor of joint {', '.join(map(str, self.bad_sensors))} lost: (A, C) is observable "
            f"in rank only; the observer needs a gain of {min(gains):.3g} (limit "
            f"{self.max_observer_gain:.3g}) even with its poles at the controller's"
        )

    def rearm(self, kind: str) -> str:
        """The decision after a fault's reconfiguration (``kind``: the class of the fault just
        handled), in one stage: every family armed ``rearm_delay`` (actuator fault) or
        ``sensor_rearm_delay`` (sensor fault) after now, the observer bank left out for good
        once a sensor fault was handled (see the module docstring, "Re-arming"). Returns the
        detail of the "rearm" event."""
        t = self.cl.t
        if kind == "sensor":
            self.bank_usable = False
        thresholds = dict(self.base_decision.thresholds)
        if not self.bank_usable:
            thresholds.pop("observer_bank", None)
        delay = self.sensor_rearm_delay if kind == "sensor" else self.rearm_delay
        arm = max(self.base_decision.arm_time, t + delay)
        self.decision = replace(self.base_decision, thresholds=thresholds, arm_time=arm)
        return f"armed from {arm:.4f} s: " + (", ".join(thresholds) or "no residual")

    # ------------------------------------------------------------- fault handling
    def record_events(self, seg: SimulationResult, i: int) -> None:
        for ev in (seg.detection, seg.isolation):
            if ev is None:
                continue
            kind = "detection" if ev is seg.detection else "isolation"
            key = (kind, round(ev.t, 9), ev.kind, ev.joint)
            if key in self._seen:
                continue
            self._seen.add(key)
            detail = f"{ev.kind} residual" if kind == "detection" else f"{ev.kind} fault"
            self.event(ev.t, kind, ev.joint, i, detail)

    def handle(self, iso, i: int) -> IKSolution:
        """Accommodate the isolated fault; return the new plan of goal i (raises _SafeStop)."""
        j = iso.joint
        self.isolations.append((iso.t, j, i))
        self.reports[i].faults_handled.append(j)
        if iso.kind == "actuator":
            self.cl.brake(j)
            # one step with the joint held: its encoder then reads the lock angle (with
            # record_every > 1, up to record_every steps, until a sample is recorded)
            for _ in range(self.record_every):
                if self.cl.run(self.cl.t + self.dt).t.size:
                    break
            if j in self.bad_sensors:
                angle = float(self.cl.estimate()[0][j - 1])
            else:
                angle = float(self.cl.segments[-1].y[-1, j - 1])
            self.locked[j] = angle
            true = float(self.cl.x[j - 1])
            self.event(
                self.cl.t,
                "lock",
                j,
                i,
                f"braked at {math.degrees(angle):.4f}° (true {math.degrees(true):.4f}°)",
            )
            if len(self.locked) == self.robot.n:
                raise _SafeStop("every joint is locked")
        elif iso.kind == "sensor":
            if j not in self.bad_sensors:
                self.bad_sensors.append(j)
            self.cl.enabled[j - 1] = False
            self.event(self.cl.t, "sensor_replaced", j, i, "position from the observer's estimate")
        else:
            raise _SafeStop(
                f"fault detected on joint {j} but its class is {iso.kind!r}: the residuals "
                "cannot tell a sensor from an actuator fault"
            )
        armed = self.rearm(iso.kind)
        hint = self.measured_q()
        sol = self.plan(i, hint)
        self.switch(i, sol, kind="reconfigure", detail=self._plan_detail(sol))
        self.event(self.cl.t, "resume", goal=i)
        self.event(self.cl.t, "rearm", goal=i, detail=armed)
        return sol

    @staticmethod
    def _plan_detail(sol: IKSolution) -> str:
        q = ", ".join(f"{v:.3f}" for v in np.degrees(sol.q))
        return f"q = ({q})°, level {sol.level}"

    def do_safe_stop(self, reason: str, i: int | None) -> None:
        for k in range(1, self.robot.n + 1):
            if k not in self.locked:
                self.cl.brake(k)
        self.safe_stop = reason
        self.event(self.cl.t, "safe_stop", goal=i, detail=reason)
        # every joint held: the run goes on (recorded) until t_end, the arm at rest
        if math.isfinite(self.t_end) and self.cl.t < self.t_end:
            self.cl.reconfigure(
                self.cl.design, decision=replace(self.base_decision, arm_time=math.inf)
            )
            self.cl.run(self.t_end)

    # ------------------------------------------------------------- the run
    def reached(self, seg: SimulationResult, target: np.ndarray) -> float | None:
        """Time of the first sample of ``seg`` at which the measured end effector (the
        estimate for a lost sensor) is within the tolerance of ``target``; None if none is.

        The motion's segments are checked in order and the first one with such a sample ends
        the motion, so the arrival is the first sample within the tolerance since the motion
        started, whatever ``check_interval`` cuts the motion into (the quantized measurement
        can cross the tolerance several times on arrival)."""
        if seg.t.size == 0:
            return None
        ys = seg.y.copy()
        for j in self.bad_sensors:
            ys[:, j - 1] = seg.q_hat[:, j - 1]
        for j, a in self.locked.items():
            ys[:, j - 1] = np.where(seg.locked[:, j - 1] > 0, a, ys[:, j - 1])
        for k in range(ys.shape[0]):
            if np.linalg.norm(self.robot.position(ys[k]) - target) <= self.tol:
                return float(seg.t[k])
        return None

    def run(self) -> None:
        robot = self.robot
        n = robot.n
        self.cl = None
        # the first plan, with the joints locked from the start
        for j in self.initial_locked:
            self.locked[j] = float(self.q0[j - 1])
        try:
            sol0 = self.plan(0, self.q0) if self.locked else None
        except _SafeStop as e:
            raise ScenarioError(f"locked from the start: {e.reason}") from None
        if sol0 is None:
            sol0 = inverse_kinematics(
                robot, self.task[0].position, self.task[0].pitch, self.task[0].yaw,
                q0=self.q0, branch=self.branch,
            )  # fmt: skip
        from faultarm.simulate import ClosedLoop

        d0 = _design(
            robot, sol0.q, [j - 1 for j in self.locked], None, self.dt, self.cpoles, self.opoles
        )
        self.cl = ClosedLoop(
            robot,
            d0,
            np.concatenate([self.q0, np.zeros(n)]),
            faults=self.faults,
            sensors=self.sensors,
            residuals=self.residuals,
            decision=self.decision,
            record_every=self.record_every,
        )
        for j in self.initial_locked:
            self.cl.brake(j)
            self.event(
                0.0, "lock", j, 0, f"locked from the start at {math.degrees(self.locked[j]):.4f}°"
            )
        self.switch(0, sol0)
        self.designs = self.designs[-1:]
        i = 0
        phase = "move"
        deadline = self.cl.t + (self.task[0].motion_time or self.motion_time)
        hold_end = math.inf
        try:
            while self.cl.t < self.t_end - 1e-12:
                rep = self.reports[i]
                target = self.targets[-1][2]
                if phase == "move":
                    stop = min(self.cl.t + self.check_interval, deadline, self.t_end)
                else:
                    stop = min(hold_end, self.t_end)
                seg = self.cl.run(stop, stop_on="isolation")
                self.record_events(seg, i)
                if seg.stop_reason == "isolation":
                    self.handle(seg.isolation, i)
                    phase = "move"
                    rep.t_reached = None
                    deadline = self.cl.t + (rep.goal.motion_time or self.motion_time)
                    continue
                if phase == "move":
                    tr = self.reached(seg, target)
                    if tr is not None:
                        rep.t_reached = tr
                        self.event(tr, "goal_reached", goal=i)
                        phase, hold_end = "hold", tr + rep.goal.hold
                    elif self.cl.t >= deadline - 1e-12:
                        self.event(self.cl.t, "goal_timeout", goal=i)
                        phase, hold_end = "hold", self.cl.t + rep.goal.hold
                    continue
                if phase == "hold" and self.cl.t >= hold_end - 1e-12:
                    self.event(self.cl.t, "hold_end", goal=i)
                    rep.t_end = self.cl.t
                    if i + 1 == len(self.task):
                        if not math.isfinite(self.t_end):
                            break
                        # hold the last goal until t_end; its errors are taken at the end
                        phase, hold_end, rep.t_end = "final", math.inf, None
                        continue
                    self.settle_pending(i)
                    i += 1
                    self.lock_unmeasured(i)
                    sol = self.plan(i, self.measured_q())
                    self.switch(i, sol, detail=self._plan_detail(sol))
                    phase = "move"
                    deadline = self.cl.t + (self.task[i].motion_time or self.motion_time)
        except _SafeStop as e:
            self.do_safe_stop(e.reason, i)
        self.finish(i)

    def lock_unmeasured(self, i: int) -> None:
        """``sensor_motion="lock"``: before the motion to goal i, brake every free joint whose
        sensor is lost, at its estimated angle (the linear observer's estimate is good at the
        equilibrium it was designed at, not over a motion between goals)."""
        if self.sensor_motion != "lock":
            return
        for j in self.bad_sensors:
            if j in self.locked:
                continue
            angle = float(self.cl.estimate()[0][j - 1])
            self.cl.brake(j)
            _exclude_sensor(self.cl, j)
            self.locked[j] = angle
            self.event(
                self.cl.t,
                "lock",
                j,
                i,
                f"sensor lost: braked before the next motion at its estimated angle "
                f"{math.degrees(angle):.4f}° (true {math.degrees(float(self.cl.x[j - 1])):.4f}°)",
            )
            if len(self.locked) == self.robot.n:
                raise _SafeStop("every joint is locked")

    def settle_pending(self, i: int) -> None:
        """A detection still waiting for its isolation window is seen through before the
        decision is reset by the next goal's reconfiguration."""
        seg = self.cl.segments[-1]
        if seg.detection is not None and seg.isolation is None:
            seg = self.cl.run(
                self.cl.t + self.decision.isolation_window + 2 * self.dt, stop_on="isolation"
            )
            self.record_events(seg, i)
            if seg.stop_reason == "isolation":
                self.handle(seg.isolation, i)

    def finish(self, last: int) -> None:
        res = _concat(self.cl.segments)
        self.result = res
        t_final = float(self.cl.t)
        # fault onsets, from the fault list (the ground truth)
        for f in self.faults:
            if f.onset <= t_final:
                self.event(f.onset, "onset", f.joint, None, f"{f.kind} ({f.value:g})")
        self.timeline.sort(key=lambda e: e.t)
        for k, ev in enumerate(self.timeline):
            if ev.kind == "onset":
                # the goal active at the onset
                g = None
                for t0, gi, _ in self.targets:
                    if t0 <= ev.t + 1e-12:
                        g = gi
                self.timeline[k] = replace(ev, goal=g)
        # per goal: errors at the end of the goal, recovery times
        starts = {}
        for t0, gi, _ in self.targets:
            starts.setdefault(gi, t0)
        for rep in self.reports:
            if rep.t_start is None:
                rep.status = "not started"
                continue
            t_stop = rep.t_end if rep.t_end is not None else t_final
            k_end = int(np.searchsorted(res.t, t_stop - 1e-12, side="right")) - 1
            k_end = max(k_end, 0)
            q_end = res.q[k_end]
            rep.position_error = float(
                np.linalg.norm(self.robot.position(q_end) - rep.goal.position)
            )
            rep.orientation_error, rep.pitch_error, rep.yaw_error = _orientation_errors(
                self.robot, rep.goal, q_end
            )
            if rep.t_reached is None:
                rep.status = "not reached"
            elif rep.level is not None and rep.level >= 3 and rep.plan.position_error > self.tol:
                rep.status = "nearest reachable"
            else:
                rep.status = "reached"
            if self.safe_stop is not None and rep.t_end is None:
                rep.status = "not reached" if rep.t_reached is None else rep.status
            # recovery after the last fault handled during the goal
            isos = [(t, j) for (t, j, gi) in self.isolations if gi == rep.index]
            if isos and rep.q_target is not None:
                t_iso, j = isos[-1]
                onsets = [f.onset for f in self.faults if f.joint == j and f.onset <= t_iso]
                t_on = max(onsets) if onsets else t_iso
                target = self.robot.position(rep.q_target)
                k0 = int(np.searchsorted(res.t, t_on - 1e-12))
                sl = slice(k0, k_end + 1)
                qs = res.q[sl]
                ev = max(1, len(qs) // 2000)
                ts = res.t[sl][::ev]
                err = np.array([np.linalg.norm(self.robot.position(q) - target) for q in qs[::ev]])
                rep.peak_deviation = float(err.max()) if err.size else None
                if err.size and err[-1] <= self.tol:
                    out = np.flatnonzero(err > self.tol)
                    t_back = ts[out[-1] + 1] if out.size else t_on
                    rep.time_to_recover = float(max(t_back - t_on, 0.0))
                    rep.time_to_recover_from_isolation = float(max(t_back - t_iso, 0.0))


def run_task(
    robot: Robot,
    task: Task | Sequence[Goal],
    *,
    faults: Iterable[Fault] = (),
    sensors: Sensors | None = None,
    residuals: Residuals | None = None,
    decision: Decision | None = None,
    dt: float = 1e-4,
    t_end: float | None = None,
    q0=None,
    locked: Iterable[int] | None = None,
    tolerance: float = 1e-3,
    motion_time: float = 2.0,
    check_interval: float = 0.05,
    rearm_delay: float = 0.01,
    sensor_rearm_delay: float = 0.15,
    voltage_margin: float = 0.9,
    limit_margin: float = 3.0 * DEG,
    max_observer_gain: float = 2e4,
    sensor_motion: str = "lock",
    unreachable: str = "nearest",
    record_every: int = 1,
    controller_poles: Sequence[complex] | None = None,
    observer_poles: Sequence[complex] | None = None,
    branch: int | str = 1,
) -> AccommodationResult:
    """Run a task under supervision: faults are detected, isolated and accommodated online.

    Parameters
    ----------
    robot : the plant (and the model of the designs).
    task : a :class:`Task` or a list of :class:`Goal`.
    faults : faults to inject (joints 1-based), the ground truth the supervisor does not see.
    sensors : measurement model (default: encoders of 4000 counts/rev, seed 0).
    residuals : residual generators (default :meth:`Residuals.fdi`: momentum, nonlinear
        observer innovation, observer bank, which isolate actuator from sensor faults).
    decision : the FDI decision (default :func:`default_decision`).
    dt : simulation step (s).
    t_end : stop the run at this time (s); None: at the end of the last hold. After the last
        goal the arm holds it until ``t_end``.
    q0 : (n,) initial configuration at rest (rad), default ``robot.configurations["home"]``.
    locked : joints (1-based) braked from t = 0 at their angle in ``q0`` (the paper's offline
        case: joint 3 locked at 0 from the start).
    tolerance : a goal is reached when the end effector is within this distance (m) of the
        planned position (from the measurements).
    motion_time : default motion time budget of a goal (s).
    check_interval : the motion is checked for arrival this often (s).
    rearm_delay : after an actuator fault's reconfiguration, the re-armed decision (every
        family) arms this long after it (s); see the module docstring ("Re-arming").
    sensor_rearm_delay : the same after a sensor fault (s; the observer bank stays out).
    voltage_margin : a target is admissible when its equilibrium voltages are within this
        fraction of the amplifier limits.
    limit_margin : and when every free joint is at least this far inside its limits (rad,
        default 3°): the regulator's step response can overshoot a target by a degree or two.
    max_observer_gain : largest observer gain |L| accepted when a sensor is lost (the
        full-sensor design at the operating point has about 5.5e3).
    sensor_motion : after a sensor fault the current goal is held on the observer's
        estimate; before the motion to the next goal the joint is then braked at its estimated
        angle ("lock", default) and accommodated as a locked joint, or kept on the estimate
        ("estimate"; on paper5 the estimate errs by tens of degrees during such motions).
    unreachable : "nearest": a goal the locked arm cannot reach is served at its nearest
        reachable position (level 3, reported); "stop": a safe stop instead.
    record_every : keep every k-th step.
    controller_poles, observer_poles : as :func:`faultarm.design.design` (the slowest 2m of
        them with m free joints); None: its defaults (``DEFAULT_CONTROLLER_POLES``,
        ``DEFAULT_OBSERVER_POLES``).
    branch : inverse-kinematics branch preference (see :func:`faultarm.kinematics.inverse_kinematics`).

    Returns
    -------
    AccommodationResult

    Raises
    ------
    ScenarioError
        A goal not reachable by the healthy arm, or whose nominal configuration is outside the
        joint limits or needs more than ``voltage_margin`` of an amplifier's limit.
    """
    from faultarm.design import DEFAULT_CONTROLLER_POLES, DEFAULT_OBSERVER_POLES
    from faultarm.simulate import Residuals, Sensors

    if controller_poles is None:
        controller_poles = DEFAULT_CONTROLLER_POLES
    if observer_poles is None:
        observer_poles = DEFAULT_OBSERVER_POLES
    if not isinstance(task, Task):
        task = Task(tuple(task))
    if q0 is None:
        if "home" not in robot.configurations:
            raise ScenarioError(f"q0: {robot.name} has no 'home' configuration; give q0")
        q0 = robot.configurations["home"]
    q0 = np.asarray(q0, dtype=float)
    if q0.shape != (robot.n,) or not np.all(np.isfinite(q0)):
        raise ScenarioError(f"q0: expected {robot.n} finite angles (rad)")
    if limit_violations(robot, q0):
        raise ScenarioError("q0: outside the joint limits of eq. 6")
    for name, v in (("tolerance", tolerance), ("motion_time", motion_time), ("dt", dt)):
        if not (math.isfinite(v) and v > 0):
            raise ScenarioError(f"{name}: must be positive, got {v}")
    if t_end is not None and not (math.isfinite(t_end) and t_end > 0):
        raise ScenarioError(f"t_end: must be a positive time (s), got {t_end}")
    decision = decision if decision is not None else default_decision()
    sup = _Supervisor(
        robot,
        task,
        faults=faults,
        sensors=sensors if sensors is not None else Sensors.encoders(robot),
        residuals=residuals if residuals is not None else Residuals.fdi(),
        decision=decision,
        dt=dt,
        t_end=t_end,
        q0=q0,
        locked=locked,
        tolerance=tolerance,
        motion_time=motion_time,
        check_interval=check_interval,
        rearm_delay=rearm_delay,
        sensor_rearm_delay=sensor_rearm_delay,
        voltage_margin=voltage_margin,
        limit_margin=limit_margin,
        max_observer_gain=max_observer_gain,
        sensor_motion=sensor_motion,
        unreachable=unreachable,
        record_every=record_every,
        controller_poles=controller_poles,
        observer_poles=observer_poles,
        branch=branch,
    )
    sup.run()
    return AccommodationResult(
        robot=robot,
        task=task,
        result=sup.result,
        timeline=sup.timeline,
        goals=sup.reports,
        locked=dict(sup.locked),
        faulty_sensors=list(sup.bad_sensors),
        safe_stop=sup.safe_stop,
        designs=sup.designs,
        targets=sup.targets,
        thresholds=dict(decision.thresholds),
    )


def _branch_for(robot: Robot, configurations: Sequence[np.ndarray]) -> int:
    """The closed-form branch (+1, else -1) on which the healthy arm's inverse kinematics
    give back every configuration of ``configurations`` (+1 when neither does)."""
    if not configurations or arm_geometry(robot) is None:
        return 1
    for br in (1, -1):
        ok = True
        for q in configurations:
            pitch, yaw = tool_pitch_yaw(robot, q)
            sol = inverse_kinematics(robot, robot.position(q), pitch, yaw, q0=q, branch=br)
            d = np.remainder(sol.q - q + np.pi, 2 * np.pi) - np.pi
            if not sol.success or np.abs(d).max() > 1e-6:
                ok = False
                break
        if ok:
            return br
    return 1


def run_scenario(scenario) -> SimulationResult:
    """Run a scenario file's simulation under the supervisor (``accommodation = true``).

    :func:`faultarm.scenario.run_scenario` calls this for a
    :class:`~faultarm.scenario.Scenario` with ``accommodation`` set. The scenario becomes a
    :class:`Task` run by :func:`run_task` with the scenario's robot, start (``q_start``, at
    rest), step, horizon (``t_end``), sensors, faults, residuals, decision, poles and
    ``record_every``:

    * a goal given as a configuration (``q``) becomes the end-effector goal of that
      configuration (position, pitch, yaw by the forward kinematics); the inverse-kinematics
      branch is the one that gives these configurations back (the paper's +1 when both or
      neither do). A goal given as a position (with pitch and yaw, or left free) is taken
      as it is.
    * ``hold`` counts from the arrival at the goal (within 1 mm), not from the start of its
      motion as in a run without accommodation; an unbounded hold (the scenario's default)
      lasts until ``t_end``; the last goal is held until ``t_end`` in any case.
    * a decision without thresholds (the scenario's default) is replaced by
      :func:`default_decision`: the supervisor needs residuals to act on.

    Returns
    -------
    SimulationResult
        The whole run (``AccommodationResult.result``), with the accommodation report (the
        :class:`AccommodationResult`: timeline, per-goal report, locks, safe stop) as its
        attribute ``report``.

    Raises
    ------
    ScenarioError
        As :func:`run_task` (a goal not reachable, outside the limits, or beyond the
        amplifiers).
    """
    robot = scenario.robot
    goals = []
    joint_goals = []
    for k, g in enumerate(scenario.goals):
        hold = float(g.hold) if math.isfinite(g.hold) else float(scenario.t_end)
        name = f"goal {k}"
        if g.q is not None:
            q = np.asarray(g.q, dtype=float)
            joint_goals.append(q)
            goals.append(Goal.from_configuration(robot, q, hold=hold, name=name))
        else:
            goals.append(Goal(g.position, g.pitch, g.yaw, hold=hold, name=name))
    decision = scenario.decision
    if not decision.thresholds:
        decision = replace(
            default_decision(),
            hold=decision.hold,
            arm_time=decision.arm_time,
            isolation_window=decision.isolation_window,
        )
    acc = run_task(
        robot,
        Task(tuple(goals), name=scenario.description or str(scenario.source)),
        faults=scenario.faults,
        sensors=scenario.sensors,
        residuals=scenario.residuals,
        decision=decision,
        dt=scenario.dt,
        t_end=scenario.t_end,
        q0=scenario.q_start,
        record_every=scenario.record_every,
        controller_poles=scenario.controller_poles,
        observer_poles=scenario.observer_poles,
        branch=_branch_for(robot, joint_goals),
    )
    res = acc.result
    res.report = acc
    return res


# ============================================================================ figures
_MARKS = {
    "onset": ("k", ":"),
    "detection": ("tab:orange", "--"),
    "isolation": ("tab:red", "--"),
    "lock": ("tab:purple", "-"),
    "sensor_replaced": ("tab:purple", "-"),
    "resume": ("tab:green", "-."),
    "goal_reached": ("tab:blue", ":"),
    "safe_stop": ("k", "-"),
}


def _mark_events(ax, res: AccommodationResult, *, labels: bool) -> None:
    done = set()
    for e in res.timeline:
        if e.kind not in _MARKS:
            continue
        col, ls = _MARKS[e.kind]
        lab = None
        if labels and e.kind not in done:
            lab = e.kind.replace("_", " ")
            done.add(e.kind)
        ax.axvline(e.t, color=col, ls=ls, lw=0.9, label=lab)


def plot_timeline(
    res: AccommodationResult,
    *,
    t_range: tuple[float, float] | None = None,
    max_points: int = 5000,
    title=None,
) -> Figure:
    """The timeline with the residuals: momentum residual (N m), the nonlinear observer's
    innovation and the observer bank (rad) as |r| / threshold, joint angles (deg), with the
    events (onset, detection, isolation, lock, resume, goal reached) as vertical lines.

    ``t_range`` (s) zooms in; at most ``max_points`` samples per line are drawn."""
    r = res.result
    sel = np.ones(r.t.size, dtype=bool)
    if t_range is not None:
        sel = (r.t >= t_range[0]) & (r.t <= t_range[1])
    idx = np.flatnonzero(sel)
    idx = idx[:: max(1, idx.size // max_points)]
    from matplotlib.figure import Figure

    from faultarm.simulate import SimulationResult

    r = SimulationResult(
        **{
            k: (None if getattr(r, k) is None else getattr(r, k)[idx])
            for k in SimulationResult.ARRAYS
        }
    )
    fig = Figure(figsize=(9.0, 8.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    n = r.q.shape[1]
    thr = res.thresholds

    def ratio(a, fam):
        if a is None or fam not in thr:
            return None
        return np.abs(a) / np.broadcast_to(np.asarray(thr[fam], dtype=float), (n,))

    ax = axes[0]
    if r.r_momentum is not None:
        for j in range(n):
            ax.plot(r.t, r.r_momentum[:, j], lw=0.9, label=f"joint {j + 1}")
        if "momentum" in thr:
            th = float(np.max(np.asarray(thr["momentum"], dtype=float)))
            ax.axhline(th, color="0.4", ls="--", lw=0.7)
            ax.axhline(-th, color="0.4", ls="--", lw=0.7)
    ax.set_ylabel("momentum residual (N m)")
    ax = axes[1]
    for fam, a, ls in (
        ("innovation", r.r_innovation, "-"),
        ("observer_bank", r.r_bank, ":"),
    ):
        rr = ratio(a, fam)
        if rr is None:
            continue
        for j in range(n):
            ax.semilogy(r.t, np.maximum(rr[:, j], 1e-6), ls=ls, lw=0.9, color=f"C{j}")
    ax.axhline(1.0, color="0.4", ls="--", lw=0.7)
    ax.set_ylabel("|r| / threshold\n(innovation —, bank ··)")
    ax = axes[2]
    for j in range(n):
        ax.plot(r.t, np.degrees(r.q[:, j]), lw=1.0, label=f"q{j + 1}")
    ax.set_ylabel("joint angle (deg)")
    ax.set_xlabel("t (s)")
    for k, ax in enumerate(axes):
        _mark_events(ax, res, labels=(k == 0))
        ax.grid(alpha=0.3)
        if t_range is not None:
            ax.set_xlim(*t_range)
    axes[0].legend(fontsize=7, ncol=4, loc="upper left")
    axes[2].legend(fontsize=7, ncol=5, loc="upper left")
    fig.suptitle(title or "Fault accommodation: residuals and events")
    return fig


def plot_tracking(res: AccommodationResult, *, every: int = 20, title=None) -> Figure:
    """The end-effector path (3D, with the goals and the planned positions) and the
    position error against time (log scale) with the tolerance and the events."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    t, p = res.end_effector(every)
    ax3.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.2, color="C0", label="end effector")
    for g in res.goals:
        gp = g.goal.position
        ax3.scatter(*gp, marker="x", color="k", s=40)
        ax3.text(*gp, f" {g.index}", fontsize=8)
    planned = np.array([tp for (_, _, tp) in res.targets])
    ax3.scatter(planned[:, 0], planned[:, 1], planned[:, 2], marker="o", facecolors="none",
                edgecolors="C3", s=30, label="planned (accommodated)")  # fmt: skip
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.legend(fontsize=7, loc="upper left")
    _, err = res.position_error(every)
    ax2.semilogy(t, np.maximum(err, 1e-7) * 1000, lw=1.0, label="|P − planned|")
    ax2.axhline(1.0, color="0.4", ls="--", lw=0.8, label="1 mm")
    _mark_events(ax2, res, labels=True)
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("position error (mm)")
    ax2.grid(alpha=0.3, which="both")
    ax2.legend(fontsize=7, loc="upper right")
    fig.suptitle(title or "End-effector path and position error")
    return fig


def plot_reconfiguration(
    res: AccommodationResult, *, goal: int | None = None, title=None
) -> Figure:
    """The arm before (the healthy configuration of the goal) and after the reconfiguration
    (the alternative configuration the supervisor commanded), the paper's Fig. 4 online."""
    from faultarm.plotting import plot_configuration_overlay

    if goal is None:
        hit = [g for g in res.goals if g.faults_handled]
        rep = hit[0] if hit else res.goals[0]
    else:
        rep = res.goals[goal]
    q_after = rep.q_target if rep.q_target is not None else rep.q_nominal
    lk = ", ".join(f"joint {j} at {a:.2f}°" for j, a in res.lock_angles_deg.items()) or "no lock"
    return plot_configuration_overlay(
        res.robot,
        rep.q_nominal,
        q_after,
        target=rep.goal.position,
        labels=("before (healthy)", f"after ({lk})"),
        title=title or f"Goal {rep.index}: before and after the reconfiguration",
    )
