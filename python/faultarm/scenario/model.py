"""Scenario files: a whole simulation described in TOML (robot, start, goals, poles, step,
sensors, faults, residuals, decision, accommodation), and :func:`run_scenario`.

The shipped example ``faultarm/models/scenario_example.toml`` documents every key. Keys that
hold degrees end in ``_deg``; times end in ``_s``. Joints are numbered 1..n. Every error is a
:class:`~faultarm.errors.ScenarioError` naming the file, the line and the key.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from faultarm.design import DEFAULT_CONTROLLER_POLES, DEFAULT_OBSERVER_POLES, design
from faultarm.errors import ScenarioError
from faultarm.robot import Robot
from faultarm.simulate import (
    FAULT_MODELS,
    ClosedLoop,
    Decision,
    Fault,
    Residuals,
    Sensors,
    SimulationResult,
)

#: Scenario-file parameter key of each fault model, with its conversion to SI/radians.
FAULT_PARAMETER_KEYS: dict[str, tuple[str, float] | None] = {
    "sensor_offset": ("offset_deg", math.pi / 180),
    "sensor_drift": ("rate_deg_per_s", math.pi / 180),
    "sensor_stuck": None,
    "actuator_torque": ("torque_nm", 1.0),
    "amplifier_saturation": ("voltage_v", 1.0),
    "actuator_effectiveness": ("factor", 1.0),
    "joint_locked": None,
}
#: Threshold keys of the [decision.thresholds] table and their conversion to the core's units.
THRESHOLD_KEYS = {
    "luenberger_deg": ("luenberger", math.pi / 180),
    "innovation_deg": ("innovation", math.pi / 180),
    "observer_bank_deg": ("observer_bank", math.pi / 180),
    "momentum_nm": ("momentum", 1.0),
}

_TOP = {
    "robot",
    "description",
    "dt_s",
    "t_end_s",
    "record_every",
    "start",
    "goals",
    "controller",
    "observer",
    "sensors",
    "faults",
    "residuals",
    "decision",
    "accommodation",
}
_GOAL = {"configuration", "q_deg", "position_m", "pitch_deg", "yaw_deg", "hold_s"}
_START = {"configuration", "q_deg"}
_POLES = {"poles"}
_SENSORS = {"counts_per_rev", "noise_counts", "seed", "ideal"}
_RESIDUALS = {
    "preset",
    "nonlinear_observer_rad_per_s",
    "momentum_gain_per_s",
    "velocity_source",
    "bank",
}
_DECISION = {"thresholds", "hold_s", "arm_time_s", "isolation_window_s"}


def _line_of(text: str, key: str, table: str | None = None, index: int = 0) -> int | None:
    """1-based line of ``key = ...`` inside table ``table`` (its ``index``-th occurrence for an
    array of tables), or of the table header; a plain scan, enough for scenario files."""
    current, count, header_line = None, -1, None
    for k, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#")[0].strip()
        if line.startswith("["):
            name = line.strip("[]").strip()
            current = name
            if name == table:
                count += 1
                if count == index and header_line is None:
                    header_line = k
            continue
        in_table = current == table and (table is None or count == index)
        if in_table and line.split("=")[0].strip() == key:
            return k
    return header_line


@dataclass
class _Ctx:
    path: str
    text: str

    def error(self, key: str, msg: str, table: str | None = None, index: int = 0) -> ScenarioError:
        line = _line_of(self.text, key.split(".")[-1].split("[")[0], table, index)
        where = f"{self.path}" + (f": line {line}" if line else "")
        full = (
            f"{table}[{index}].{key}"
            if table == "faults" or table == "goals"
            else (f"{table}.{key}" if table else key)
        )
        return ScenarioError(f"{where}: key `{full}`: {msg}")

    def check_keys(self, d: dict, allowed: set[str], table: str | None, index: int = 0) -> None:
        if not isinstance(d, dict):
            raise self.error(table or "", "expected a table", None)
        for k in d:
            if k not in allowed:
                raise self.error(
                    k, f"unknown key; allowed: {', '.join(sorted(allowed))}", table, index
                )

    def number(
        self,
        d: dict,
        key: str,
        table: str | None,
        *,
        default=None,
        positive=False,
        index: int = 0,
        integer=False,
    ) -> float:
        if key not in d:
            if default is None:
                raise self.error(key, "missing", table, index)
            return default
        v = d[key]
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float))
            or (integer and not isinstance(v, int))
        ):
            raise self.error(
                key, f"expected {'an integer' if integer else 'a number'}, got {v!r}", table, index
            )
        if not math.isfinite(v):
            raise self.error(key, f"must be finite, got {v}", table, index)
        if positive and v <= 0:
            raise self.error(key, f"must be positive, got {v}", table, index)
        return v

    def vector(self, d: dict, key: str, n: int, table: str | None, index: int = 0) -> np.ndarray:
        v = d[key]
        if (
            not isinstance(v, list)
            or len(v) != n
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
        ):
            raise self.error(key, f"expected a list of {n} numbers, got {v!r}", table, index)
        a = np.asarray(v, dtype=float)
        if not np.all(np.isfinite(a)):
            raise self.error(key, "must be finite", table, index)
        return a


@dataclass(frozen=True)
class Goal:
    """A goal in joint space (rad) or task space (position (m), pitch, yaw (rad)), held ``hold`` s."""

    q: np.ndarray | None = None
    position: np.ndarray | None = None
    pitch: float | None = None
    yaw: float | None = None
    hold: float = math.inf


@dataclass
class Scenario:
    """A simulation described by a scenario file (see :func:`Scenario.from_toml`)."""

    robot: Robot
    q_start: np.ndarray
    goals: list[Goal]
    dt: float = 1e-4
    t_end: float = 5.0
    record_every: int = 1
    controller_poles: tuple = DEFAULT_CONTROLLER_POLES
    observer_poles: tuple = DEFAULT_OBSERVER_POLES
    sensors: Sensors | None = None
    faults: list[Fault] = field(default_factory=list)
    residuals: Residuals = field(default_factory=Residuals)
    decision: Decision = field(default_factory=Decision)
    accommodation: bool = False
    source: str = "<scenario>"
    description: str = ""

    @classmethod
    def from_toml(cls, path: str | Path) -> Scenario:
        """Read and validate a scenario file; errors name the file, line and key."""
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"{path}: no such scenario file")
        text = path.read_text()
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ScenarioError(f"{path}: {e}") from None
        return cls.from_dict(data, source=str(path), text=text, base=path.parent)

    @classmethod
    def from_dict(
        cls,
        data: dict[str, Any],
        *,
        source: str = "<dict>",
        text: str = "",
        base: Path | None = None,
    ) -> Scenario:
        c = _Ctx(source, text)
        c.check_keys(data, _TOP, None)
        # robot
        name = data.get("robot", "paper5")
        if not isinstance(name, str):
            raise c.error("robot", f"expected a robot name or path, got {name!r}")
        try:
            robot = Robot.load(name)
        except FileNotFoundError:
            p = (base / name) if base is not None else Path(name)
            if not p.exists():
                raise c.error(
                    "robot",
                    f"unknown robot {name!r}: not an embedded robot (paper5) and no such file",
                ) from None
            robot = Robot.load(p)
        n = robot.n
        dt = c.number(data, "dt_s", None, default=1e-4, positive=True)
        t_end = c.number(data, "t_end_s", None, default=5.0, positive=True)
        record_every = int(
            c.number(data, "record_every", None, default=1, positive=True, integer=True)
        )

        def config_q(d: dict, table: str, index: int = 0) -> np.ndarray | None:
            if "configuration" in d:
                cname = d["configuration"]
                if cname not in robot.configurations:
                    raise c.error(
                        "configuration",
                        f"unknown configuration {cname!r}; the robot has {', '.join(robot.configurations) or 'none'}",
                        table,
                        index,
                    )
                return robot.configurations[cname].copy()
            if "q_deg" in d:
                return np.radians(c.vector(d, "q_deg", n, table, index))
            return None

        start = data.get(
            "start", {"configuration": "home"} if "home" in robot.configurations else {}
        )
        c.check_keys(start, _START, "start")
        q_start = config_q(start, "start")
        if q_start is None:
            raise c.error("start", "give `configuration` or `q_deg`")
        goals_raw = data.get(
            "goals",
            [{"configuration": "operating_point"}]
            if "operating_point" in robot.configurations
            else [],
        )
        if not isinstance(goals_raw, list) or not goals_raw:
            raise c.error("goals", "needs at least one [[goals]] table")
        goals = []
        for k, g in enumerate(goals_raw):
            c.check_keys(g, _GOAL, "goals", k)
            q = config_q(g, "goals", k)
            hold = c.number(g, "hold_s", "goals", default=math.inf, positive=True, index=k)
            if q is not None:
                goals.append(Goal(q=q, hold=hold))
            elif "position_m" in g:
                pos = c.vector(g, "position_m", 3, "goals", k)
                pitch = (
                    math.radians(c.number(g, "pitch_deg", "goals", index=k))
                    if "pitch_deg" in g
                    else None
                )
                yaw = (
                    math.radians(c.number(g, "yaw_deg", "goals", index=k))
                    if "yaw_deg" in g
                    else None
                )
                goals.append(Goal(position=pos, pitch=pitch, yaw=yaw, hold=hold))
            else:
                raise c.error("goals", "give `configuration`, `q_deg` or `position_m`", "goals", k)

        def poles(table: str, default):
            d = data.get(table, {})
            c.check_keys(d, _POLES, table)
            if "poles" not in d:
                return default
            p = d["poles"]
            if not isinstance(p, list) or not all(isinstance(x, (int, float)) for x in p):
                raise c.error("poles", "expected a list of numbers (1/s)", table)
            return tuple(float(x) for x in p)

        cpoles = poles("controller", DEFAULT_CONTROLLER_POLES)
        opoles = poles("observer", DEFAULT_OBSERVER_POLES)

        s = data.get("sensors", {})
        c.check_keys(s, _SENSORS, "sensors")
        if s.get("ideal", False):
            sensors = Sensors.ideal(robot)
        else:
            sensors = Sensors.encoders(
                robot,
                counts_per_rev=c.number(
                    s, "counts_per_rev", "sensors", default=4000.0, positive=True
                ),
                noise_counts=c.number(s, "noise_counts", "sensors", default=0.5),
                seed=int(c.number(s, "seed", "sensors", default=0, integer=True)),
            )

        faults = []
        raw_faults = data.get("faults", [])
        if not isinstance(raw_faults, list):
            raise c.error("faults", "expected [[faults]] tables")
        for k, f in enumerate(raw_faults):
            if not isinstance(f, dict):
                raise c.error("faults", "expected a table", "faults", k)
            kind = f.get("kind")
            if kind not in FAULT_MODELS:
                raise c.error(
                    "kind",
                    f"unknown fault kind {kind!r}; known: {', '.join(FAULT_MODELS)}",
                    "faults",
                    k,
                )
            pk = FAULT_PARAMETER_KEYS[kind]
            allowed = {"kind", "joint", "onset_s", "end_s"} | ({pk[0]} if pk else set())
            c.check_keys(f, allowed, "faults", k)
            joint = f.get("joint")
            if isinstance(joint, bool) or not isinstance(joint, int):
                raise c.error(
                    "joint", f"expected a joint number 1..{n}, got {joint!r}", "faults", k
                )
            if not 1 <= joint <= n:
                raise c.error(
                    "joint",
                    f"joint {joint} does not exist on the {n}-joint arm {robot.name} (joints are 1..{n})",
                    "faults",
                    k,
                )
            onset = c.number(f, "onset_s", "faults", index=k)
            end = c.number(f, "end_s", "faults", default=math.inf, index=k)
            value = c.number(f, pk[0], "faults", index=k) * pk[1] if pk else 0.0
            try:
                faults.append(Fault(kind, joint, onset, value, end))
            except ScenarioError as e:
                raise c.error("kind", str(e), "faults", k) from None

        r = data.get("residuals", {})
        c.check_keys(r, _RESIDUALS, "residuals")
        preset = r.get("preset", "fdi")
        if preset not in ("fdi", "paper"):
            raise c.error("preset", f"expected 'fdi' or 'paper', got {preset!r}", "residuals")
        base_res = Residuals.fdi() if preset == "fdi" else Residuals()
        bank = r.get("bank", base_res.bank)
        if bank is not None and (not isinstance(bank, (list, tuple)) or len(bank) != 3):
            raise c.error(
                "bank",
                "expected [bandwidth_rad_per_s, slow_bandwidth_rad_per_s, period_steps]",
                "residuals",
            )
        vs = r.get("velocity_source", base_res.velocity_source)
        if vs not in ("nonlinear_observer", "linear_observer"):
            raise c.error(
                "velocity_source",
                f"expected 'nonlinear_observer' or 'linear_observer', got {vs!r}",
                "residuals",
            )
        residuals = Residuals(
            nonlinear_observer=r.get("nonlinear_observer_rad_per_s", base_res.nonlinear_observer),
            momentum_gain=r.get("momentum_gain_per_s", base_res.momentum_gain),
            velocity_source=vs,
            bank=None if bank is None else (float(bank[0]), float(bank[1]), int(bank[2])),
        )

        dd = data.get("decision", {})
        c.check_keys(dd, _DECISION, "decision")
        thr_raw = dd.get("thresholds", {})
        c.check_keys(thr_raw, set(THRESHOLD_KEYS), "decision.thresholds")
        thresholds = {}
        for key, val in thr_raw.items():
            fam, scale = THRESHOLD_KEYS[key]
            vals = val if isinstance(val, list) else [val]
            if not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and x > 0 for x in vals
            ) or len(vals) not in (1, n):
                raise c.error(
                    key,
                    f"expected a positive number or {n} positive numbers",
                    "decision.thresholds",
                )
            thresholds[fam] = np.asarray(vals, dtype=float) * scale
        decision = Decision(
            thresholds=thresholds,
            hold=c.number(dd, "hold_s", "decision", default=0.0),
            arm_time=c.number(dd, "arm_time_s", "decision", default=0.0),
            isolation_window=c.number(dd, "isolation_window_s", "decision", default=2e-3),
        )
        acc = data.get("accommodation", False)
        if not isinstance(acc, bool):
            raise c.error("accommodation", f"expected true or false, got {acc!r}")
        desc = data.get("description", "")
        scen = cls(
            robot=robot,
            q_start=q_start,
            goals=goals,
            dt=dt,
            t_end=t_end,
            record_every=record_every,
            controller_poles=cpoles,
            observer_poles=opoles,
            sensors=sensors,
            faults=faults,
            residuals=residuals,
            decision=decision,
            accommodation=acc,
            source=source,
            description=str(desc),
        )
        scen._check_design(c)
        return scen

    def _check_design(self, c: _Ctx) -> None:
        """Fail early (as a scenario error) on a design that cannot be done."""
        from faultarm.errors import DesignError

        try:
            self.design_for(self.goal_q(self.goals[0]))
        except DesignError as e:
            raise c.error("poles", str(e), "controller") from None

    def goal_q(self, goal: Goal) -> np.ndarray:
        """Joint configuration of a goal (rad), by the inverse kinematics for task goals."""
        if goal.q is not None:
            return goal.q
        from faultarm.kinematics import solve_or_raise

        return solve_or_raise(self.robot, goal.position, goal.pitch, goal.yaw).q

    def design_for(self, q_goal, **kw):
        """The scenario's controller and observer design at ``q_goal`` (rad)."""
        return design(
            self.robot,
            q_goal,
            dt=self.dt,
            controller_poles=self.controller_poles,
            observer_poles=self.observer_poles,
            **kw,
        )


def run_scenario(scenario: Scenario) -> SimulationResult:
    """Simulate a scenario: each goal is reached by a point-to-point motion and held for its
    hold time (the last one until ``t_end``). With ``accommodation = true`` the supervisor of
    :mod:`faultarm.accommodation` handles isolated faults."""
    if scenario.accommodation:
        from faultarm import accommodation

        return accommodation.run_scenario(scenario)
    r = scenario.robot
    q0 = scenario.q_start
    first = scenario.design_for(scenario.goal_q(scenario.goals[0]))
    cl = ClosedLoop(
        r,
        first,
        np.concatenate([q0, np.zeros(r.n)]),
        faults=scenario.faults,
        sensors=scenario.sensors,
        residuals=scenario.residuals,
        decision=scenario.decision,
        record_every=scenario.record_every,
    )
    t = 0.0
    for k, goal in enumerate(scenario.goals):
        if k > 0:
            cl.reconfigure(scenario.design_for(scenario.goal_q(goal)))
        last = k == len(scenario.goals) - 1
        t = scenario.t_end if last else min(scenario.t_end, t + goal.hold)
        cl.run(t)
        if t >= scenario.t_end:
            break
    return cl.result()
