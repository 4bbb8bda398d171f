"""Closed-loop simulation on the Rust core: faults, sensors, residual generators, decision.

The whole per-step loop (plant RK4, measurement, observers, residuals, control law, fault
injection, decision logic) runs in ``faultarm._core.Simulation`` with the GIL released; Python
builds the configuration once per segment and reads back whole trajectories.

Joints are numbered 1..n in fault specifications and events, as in the paper; arrays are
indexed from 0.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from faultarm import _core
from faultarm.design import Design
from faultarm.errors import ScenarioError
from faultarm.faults import ACTUATOR_FAULTS, FAULT_MODELS, SENSOR_FAULTS, Fault  # noqa: F401 (re-exported)
from faultarm.robot import Robot


@dataclass(frozen=True)
class Sensors:
    """Joint-position measurement: y = Δ round((q + w)/Δ), w ~ N(0, σ²), seeded.

    The default is an incremental encoder of ``counts_per_rev`` counts per revolution on each
    motor shaft, so Δ = 2π / (counts · N) on the joint, plus Gaussian noise of half a count.
    """

    resolution: np.ndarray
    noise_std: np.ndarray
    seed: int = 0

    @classmethod
    def encoders(
        cls, robot: Robot, counts_per_rev: float = 4000.0, noise_counts: float = 0.5, seed: int = 0
    ) -> Sensors:
        res = 2 * np.pi / (counts_per_rev * robot.motors.gear_ratio)
        return cls(resolution=res, noise_std=noise_counts * res, seed=seed)

    @classmethod
    def ideal(cls, robot: Robot) -> Sensors:
        return cls(resolution=np.zeros(robot.n), noise_std=np.zeros(robot.n))

    def to_core(self) -> dict:
        """The sensors as the core takes them."""
        return {
            "resolution": np.asarray(self.resolution, dtype=float),
            "noise_std": np.asarray(self.noise_std, dtype=float),
            "seed": int(self.seed),
        }


@dataclass(frozen=True)
class Residuals:
    """Residual generators beside the paper's Luenberger residual (always on).

    nonlinear_observer : bandwidth ω (rad/s) of the model-based nonlinear observer (double pole
        at −ω per joint), or None. Its velocity estimate feeds the momentum residual.
    momentum_gain : K_O (1/s) of the generalized-momentum residual, or None.
    velocity_source : "nonlinear_observer" or "linear_observer" (the paper's observer).
    bank : (ω, ω_s (rad/s), period in steps) of the observer bank, or None: observer j
        corrects joint j slowly (ω_s) and the others fast (ω); its residual is its output
        error on joint j, which reacts to slow sensor faults (drift, stuck) of joint j.
    model : the robot the generators use (default: the plant's); give a perturbed one to
        study parameter errors.
    """

    nonlinear_observer: float | None = None
    momentum_gain: float | None = None
    velocity_source: str = "nonlinear_observer"
    bank: tuple[float, float, int] | None = None
    model: Robot | None = None

    @classmethod
    def fdi(cls) -> Residuals:
        """The FDI set: nonlinear observer at 1000 rad/s, momentum residual at 50/s, bank of
        observers at 200 rad/s (10 rad/s on the watched joint) updated every 5 steps."""
        return cls(nonlinear_observer=1000.0, momentum_gain=50.0, bank=(200.0, 10.0, 5))

    def to_core(self, n: int) -> dict:
        """The residual generators as the core takes them (per-joint arrays)."""
        return {
            "nonlinear_observer": None
            if self.nonlinear_observer is None
            else np.full(n, float(self.nonlinear_observer)),
            "momentum_gain": None
            if self.momentum_gain is None
            else np.full(n, float(self.momentum_gain)),
            "velocity_source": self.velocity_source,
            "bank": None
            if self.bank is None
            else (float(self.bank[0]), float(self.bank[1]), int(self.bank[2])),
        }


#: residual families known to the decision logic, in the core's order
FAMILIES = ("luenberger", "momentum", "innovation", "observer_bank")


@dataclass(frozen=True)
class Decision:
    """Thresholds (per joint, per residual family), hold time and arming of the decision.

    thresholds : family -> threshold (scalar or (n,)); luenberger, innovation and
        observer_bank in rad, momentum in N m. A family left out takes no part.
    hold : the residual must stay above its threshold this long (s).
    arm_time : the decision is armed from this time on (s); 0 watches the whole run,
        motion transient included. A later arm time is the paper's mode (decide after the motion).
    isolation_window : time after detection to collect the residual pattern (s).
    persistence : time after detection of the test that confirms a provisional isolation (s).
    jump_ratio : innovation ratio (|r| / threshold) of a measurement jump.

    The isolation rules are in the module doc of ``rust/decision.rs``: ``isolation`` is the
    first answer, ``confirmed`` the final one.
    """

    thresholds: dict[str, float | Sequence[float]] = field(default_factory=dict)
    hold: float = 0.0
    arm_time: float = 0.0
    isolation_window: float = 2e-3
    persistence: float = 15e-3
    jump_ratio: float = 4.0

    def to_core(self, n: int, enabled: Sequence[bool]) -> dict:
        """The decision as the core takes it; ``enabled`` flags the joints that take part."""
        thr = {}
        for k, v in self.thresholds.items():
            if k not in FAMILIES:
                raise ScenarioError(
                    f"decision.thresholds: unknown residual {k!r}; known: {', '.join(FAMILIES)}"
                )
            arr = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
            thr[k] = arr
        return {
            "thresholds": thr,
            "hold": float(self.hold),
            "arm_time": float(self.arm_time),
            "isolation_window": float(self.isolation_window),
            "persistence": float(self.persistence),
            "jump_ratio": float(self.jump_ratio),
            "enabled": [bool(e) for e in enabled],
        }


@dataclass(frozen=True)
class Event:
    """A detection or isolation: time (s), residual family or fault class, joint (1-based)."""

    t: float
    kind: str
    joint: int


@dataclass
class SimulationResult:
    """Time series of a run, time first: every array is (steps, n) beside ``t`` (steps,).

    q, qd : plant joint positions (rad) and velocities (rad/s); y : measurements (rad);
    q_hat, qd_hat : the paper's observer's estimates; v_cmd, v_applied : commanded (clipped)
    and applied voltages (V); r_luenberger : the paper's residual y − ŷ (rad); r_momentum :
    generalized-momentum residual (N m); r_innovation : nonlinear-observer output error
    (rad); r_bank : observer-bank residuals (rad), one column per observer; qd_nonlinear :
    the nonlinear observer's velocity estimate; locked : 1 where a joint is held.
    Families not computed are None.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    y: np.ndarray
    q_hat: np.ndarray
    qd_hat: np.ndarray
    v_cmd: np.ndarray
    v_applied: np.ndarray
    r_luenberger: np.ndarray
    r_momentum: np.ndarray | None = None
    r_innovation: np.ndarray | None = None
    r_bank: np.ndarray | None = None
    qd_nonlinear: np.ndarray | None = None
    locked: np.ndarray | None = None
    detection: Event | None = None
    isolation: Event | None = None
    confirmed: Event | None = None
    crossings: list[tuple[float, str, int, bool]] = field(default_factory=list)
    stop_reason: str = "end_time"

    ARRAYS = (
        "t", "q", "qd", "y", "q_hat", "qd_hat", "v_cmd", "v_applied", "r_luenberger",
        "r_momentum", "r_innovation", "r_bank", "qd_nonlinear", "locked",
    )  # fmt: skip

    @classmethod
    def concat(cls, parts: Sequence[SimulationResult]) -> SimulationResult:
        """Join consecutive segments of one run: the arrays of every segment that recorded a
        sample (a residual family missing from one of them is None), the first detection,
        isolation and confirmation, and the crossings of every segment."""
        if not parts:
            raise ValueError("concat: no segments")
        recorded = [p for p in parts if p.t.size] or list(parts[:1])
        out = {}
        for name in cls.ARRAYS:
            arrs = [getattr(p, name) for p in recorded]
            out[name] = None if any(a is None for a in arrs) else np.concatenate(arrs, axis=0)
        res = cls(**out)
        for p in parts:
            res.crossings.extend(p.crossings)
            res.detection = res.detection or p.detection
            res.isolation = res.isolation or p.isolation
            res.confirmed = res.confirmed or p.confirmed
        res.stop_reason = parts[-1].stop_reason
        return res

    def to_npz(self, path: str | Path) -> None:
        """Save every array (and the events as small arrays) to a NumPy ``.npz`` file."""
        arrays = {k: getattr(self, k) for k in self.ARRAYS if getattr(self, k) is not None}
        for name in ("detection", "isolation", "confirmed"):
            ev = getattr(self, name)
            if ev is not None:
                arrays[f"{name}_t"] = np.array(ev.t)
                arrays[f"{name}_joint"] = np.array(ev.joint)
                arrays[f"{name}_kind"] = np.array(ev.kind)
        np.savez_compressed(path, **arrays)

    def to_dataframe(self):
        """The series as a pandas DataFrame indexed by time, columns like ``q_1`` (1-based)."""
        import pandas as pd  # optional dependency

        cols = {}
        for name in self.ARRAYS[1:]:
            a = getattr(self, name)
            if a is None:
                continue
            for j in range(a.shape[1]):
                cols[f"{name}_{j + 1}"] = a[:, j]
        return pd.DataFrame(cols, index=pd.Index(self.t, name="t"))

    def plot(self, kind: str = "residuals", **kw):
        """A figure of this run: ``"residuals"`` (as the paper's Fig. 3) or ``"trajectories"``."""
        from faultarm import plotting

        if kind == "residuals":
            return plotting.residual_figure(self, **kw)
        if kind == "trajectories":
            return plotting.trajectory_figure(self, **kw)
        raise ValueError(f"plot: unknown kind {kind!r} (residuals, trajectories)")


def _result_from(rec: dict, events: dict, reason: str) -> SimulationResult:
    res = SimulationResult(**{k: rec[k] for k in SimulationResult.ARRAYS})
    det = events.get("detection")
    iso = events.get("isolation")
    res.detection = None if det is None else Event(det[0], det[1], det[2] + 1)
    res.isolation = None if iso is None else Event(iso[0], iso[1], iso[2] + 1)
    conf = events.get("confirmed")
    res.confirmed = None if conf is None else Event(conf[0], conf[1], conf[2] + 1)
    res.crossings = [
        (t, fam, ch + 1, rising) for (t, fam, ch, rising) in events.get("crossings", [])
    ]
    res.stop_reason = reason
    return res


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
        config = {
            "dt": design.dt,
            "controller": design.controller_dict(),
            "observer": design.observer_dict(),
            "sensors": self.sensors.to_core(),
            "faults": [f.to_core() for f in self.faults],
            "residuals": self.residuals.to_core(n),
            "decision": self.decision.to_core(n, self.enabled),
            "record_every": int(record_every),
        }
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
    ``Scenario.from_toml``); ``simulate(robot, design, x0, t_end, **kw)`` runs a
    :class:`ClosedLoop` from ``x0`` to ``t_end`` (s).
    """
    if not isinstance(robot, Robot):
        from faultarm.scenario import Scenario, run_scenario

        if isinstance(robot, Scenario):
            return run_scenario(robot)
        raise TypeError(f"simulate: expected a Scenario or a Robot, got {type(robot).__name__}")
    if design is None or x0 is None or t_end is None:
        raise TypeError("simulate(robot, design, x0, t_end): design, x0 and t_end are needed")
    cl = ClosedLoop(robot, design, x0, **kw)
    cl.run(t_end)
    return cl.result()
