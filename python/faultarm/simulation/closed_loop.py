"""The closed loop held in the Rust core, run segment by segment, and :func:`simulate`.

The whole per-step loop (plant RK4, measurement, observers, residuals, control law, fault
injection, decision logic) runs in ``faultarm._core.Simulation`` with the GIL released; Python
builds the configuration once per segment and reads back whole trajectories.

A run is bounded (see :mod:`faultarm.simulation.config`): its steps and the memory of its
record are checked before it starts (``max_steps``, ``max_record_bytes``); a run that
diverges stops with a :class:`~faultarm.errors.SimulationError` naming the part (the plant,
an observer, a residual and its joint), the time and the likely cause. Ctrl-C is seen within
a few milliseconds: the run stops between two steps and raises KeyboardInterrupt.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from faultarm import _core
from faultarm.faults import Fault
from faultarm.robot import Robot, as_real
from faultarm.simulation.config import (
    MAX_RECORD_BYTES,
    MAX_STEPS,
    Decision,
    Residuals,
    Sensors,
    core_config,
)
from faultarm.simulation.result import LimitEvent, SimulationResult, _result_from

if TYPE_CHECKING:
    from faultarm.design import Design


class ClosedLoop:
    """A closed-loop simulation held in the Rust core, run segment by segment.

    Parameters
    ----------
    robot : the plant.
    design : controller and observer (see :func:`faultarm.design.design`).
    x0 : (2n,) initial plant state [q, q̇]; the observers start at the same state.
    faults : faults to inject (joints 1-based).
    sensors, residuals, decision : measurement model, residual generators, decision logic.
    record_every : keep every k-th step in the results (a whole number from 1).
    record : keep the time series (default); ``False`` runs without a record (summary only):
        each result then holds the events, the joint-limit events and the residual peaks
        (``SimulationResult.peaks``), its series None, in constant memory.
    max_steps, max_record_bytes : the limits of one run (defaults 10¹⁰ steps and 4 GiB; see
        :mod:`faultarm.simulation.config`); a run beyond them raises SimulationError before it
        starts, saying what it would need.

    A ClosedLoop runs in one thread at a time: a call from another thread while it runs
    raises SimulationError ("this ClosedLoop is already running in another thread").
    """

    def __init__(
        self,
        robot: Robot,
        design: Design,
        x0,
        *,
        faults: Iterable[Fault] = (),
        sensors: Sensors | None = None,
        residuals: Residuals | None = None,
        decision: Decision | None = None,
        record_every: int = 1,
        record: bool = True,
        max_steps: int = MAX_STEPS,
        max_record_bytes: int = MAX_RECORD_BYTES,
    ):
        n = robot.n
        x0 = as_real(x0, "x0")
        if x0.shape != (2 * n,):
            raise ValueError(f"x0: expected shape ({2 * n},), got {x0.shape}")
        self.robot = robot
        self.design = design
        self.faults = list(faults)
        for f in self.faults:
            f.check(n)
        self.sensors = sensors if sensors is not None else Sensors.encoders(robot)
        self.residuals = residuals if residuals is not None else Residuals()
        self.decision = decision if decision is not None else Decision()
        self.enabled = [True] * n
        config = core_config(
            design,
            sensors=self.sensors,
            faults=self.faults,
            residuals=self.residuals,
            decision=self.decision,
            enabled=self.enabled,
            record_every=record_every,
            record=record,
            max_steps=max_steps,
            max_record_bytes=max_record_bytes,
        )
        z0 = design.observer_state(x0[:n], x0[n:])
        res_robot = self.residuals.model._core if self.residuals.model is not None else None
        self._sim = _core.Simulation(robot._core, config, x0, z0, res_robot)
        self.segments: list[SimulationResult] = []
        self._limits_seen = 0

    @property
    def t(self) -> float:
        return self._sim.t

    @property
    def x(self) -> np.ndarray:
        return self._sim.x

    def estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """The paper's observer's current estimate (q̂, q̂̇) (rad, rad/s), all joints."""
        obs = self.design.observer_dict()
        z = self._sim.z
        return obs["q_e"] + obs["c"] @ z, obs["d"] @ z

    @property
    def limit_events(self) -> list[LimitEvent]:
        """The first time each joint left its limits, since the start (joints 1-based)."""
        return [
            LimitEvent(float(t), int(j) + 1, str(side))
            for t, j, side in self._sim.events()["limits"]
        ]

    def run(self, t_end: float, *, stop_on: str | None = None) -> SimulationResult:
        """Advance to ``t_end`` (s), or to the first ``"detection"`` or ``"isolation"``.

        Raises SimulationError when the run would exceed its limits (before it starts) or
        diverges (naming what, when and why). On Ctrl-C it stops between two steps and raises
        KeyboardInterrupt: the loop's state stays consistent, at that step (``t``), and the
        interrupted segment's record is dropped (``result()`` holds the segments run to their
        end; ``run`` again continues from ``t``).
        """
        if stop_on not in (None, "detection", "isolation"):
            raise ValueError(f"stop_on: {stop_on!r} is not one of None, 'detection', 'isolation'")
        if isinstance(t_end, (bool, np.bool_)) or not isinstance(t_end, numbers.Real):
            raise ValueError(f"t_end: expected a time (s), got {t_end!r}")
        t0 = self._sim.t
        rec, reason = self._sim.run(float(t_end), stop_on == "detection", stop_on == "isolation")
        res = _result_from(rec, self._sim.events(), reason)
        # the core keeps every crossing since the decision was (re)armed: keep this segment's
        res.crossings = [c for c in res.crossings if c[0] >= t0]
        # and the joint-limit events noted since the last segment (the first: since the start)
        res.limit_events = res.limit_events[self._limits_seen :]
        self._limits_seen += len(res.limit_events)
        self.segments.append(res)
        return res

    def brake(self, joint: int) -> None:
        """Apply the brake of ``joint`` (1-based) now; the joint stops by a plastic impulse."""
        if not 1 <= joint <= self.robot.n:
            raise ValueError(f"brake: joint {joint} does not exist (1..{self.robot.n})")
        self._sim.brake(joint - 1)
        self.enabled[joint - 1] = False

    def exclude_sensor(self, joint: int) -> None:
        """Declare the sensor of ``joint`` (1-based) faulty for the residual generators: the
        nonlinear observer, the bank and the momentum residual take the paper's observer's
        estimate of that joint in place of the measurement (re-design that observer without
        the sensor first; for the control law, see ``reconfigure(position_from_estimate=...)``)."""
        if not 1 <= joint <= self.robot.n:
            raise ValueError(f"exclude_sensor: joint {joint} does not exist (1..{self.robot.n})")
        self._sim.exclude_sensor(joint - 1)

    def reconfigure(
        self, design: Design, *, decision: Decision | None = None, position_from_estimate=None
    ) -> None:
        """Switch to a new controller and observer, keeping the plant and the estimate.

        The new observer starts from the current estimate of the old one, re-expressed
        around the new equilibrium (no state is lost).
        """
        q_hat, qd_hat = self.estimate()
        new_decision = decision if decision is not None else self.decision
        z = design.observer_state(q_hat, qd_hat)
        self._sim.reconfigure(
            design.controller_dict(position_from_estimate),
            design.observer_dict(),
            z,
            new_decision.to_core(self.robot.n, self.enabled),
        )
        # only once the core has accepted the new configuration
        self.design = design
        self.decision = new_decision

    def result(self) -> SimulationResult:
        """All segments so far as one result."""
        return SimulationResult.concat(self.segments)


def simulate(
    robot, design: Design | None = None, x0=None, t_end: float | None = None, **kw
) -> SimulationResult:
    """Run a closed loop in one call.

    ``simulate(scenario)`` runs a :class:`faultarm.scenario.Scenario` (as read by
    ``Scenario.from_toml``: anything but a Robot that has a ``run()`` method runs itself, so
    this layer does not import the scenario layer above it); ``simulate(robot, design, x0,
    t_end, **kw)`` runs a :class:`ClosedLoop` from ``x0`` to ``t_end`` (s).
    """
    if not isinstance(robot, Robot):
        run = getattr(robot, "run", None)
        if callable(run):
            return run()
        raise TypeError(f"simulate: expected a Scenario or a Robot, got {type(robot).__name__}")
    if design is None or x0 is None or t_end is None:
        raise TypeError("simulate(robot, design, x0, t_end): design, x0 and t_end are needed")
    cl = ClosedLoop(robot, design, x0, **kw)
    cl.run(t_end)
    return cl.result()
