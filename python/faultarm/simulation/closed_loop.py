"""The closed loop held in the Rust core, run segment by segment, and :func:`simulate`.

The whole per-step loop (plant RK4, measurement, observers, residuals, control law, fault
injection, decision logic) runs in ``faultarm._core.Simulation`` with the GIL released; Python
builds the configuration once per segment and reads back whole trajectories.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from faultarm import _core
from faultarm.faults import Fault
from faultarm.robot import Robot
from faultarm.simulation.config import Decision, Residuals, Sensors, core_config
from faultarm.simulation.result import SimulationResult, _result_from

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
    record_every : keep every k-th step in the results.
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
    ):
        n = robot.n
        x0 = np.asarray(x0, dtype=float)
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
        )
        z0 = design.observer_state(x0[:n], x0[n:])
        res_robot = self.residuals.model._core if self.residuals.model is not None else None
        self._sim = _core.Simulation(robot._core, config, x0, z0, res_robot)
        self.segments: list[SimulationResult] = []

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

    def run(self, t_end: float, *, stop_on: str | None = None) -> SimulationResult:
        """Advance to ``t_end`` (s), or to the first ``"detection"`` or ``"isolation"``."""
        if stop_on not in (None, "detection", "isolation"):
            raise ValueError(f"stop_on: {stop_on!r} is not one of None, 'detection', 'isolation'")
        t0 = self._sim.t
        rec, reason = self._sim.run(float(t_end), stop_on == "detection", stop_on == "isolation")
        res = _result_from(rec, self._sim.events(), reason)
        # the core keeps every crossing since the decision was (re)armed: keep this segment's
        res.crossings = [c for c in res.crossings if c[0] >= t0]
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
