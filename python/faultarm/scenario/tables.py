"""The tables of a scenario file, one reader each: robot, start and goals, poles, sensors,
faults, residuals, decision. Each takes the reading context (for errors naming the file, line
and key) and the parsed TOML, and returns the library's object for that table."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from faultarm.accommodation import Goal
from faultarm.errors import ScenarioError
from faultarm.faults import FAULT_MODELS, Fault
from faultarm.robot import Robot
from faultarm.scenario import keys
from faultarm.scenario.context import _Ctx
from faultarm.simulation import Decision, Residuals, Sensors


def read_robot(c: _Ctx, data: dict, base: Path | None) -> Robot:
    """``robot``: an embedded name, else a path (relative to the scenario's folder)."""
    name = data.get("robot", "paper5")
    if not isinstance(name, str):
        raise c.error("robot", f"expected a robot name or path, got {name!r}")
    try:
        return Robot.load(name)
    except FileNotFoundError:
        p = (base / name) if base is not None else Path(name)
        if not p.exists():
            raise c.error(
                "robot",
                f"unknown robot {name!r}: not an embedded robot (paper5) and no such file",
            ) from None
        return Robot.load(p)


def _configuration(c: _Ctx, robot: Robot, d: dict, table: str, index: int = 0) -> np.ndarray | None:
    """A named ``configuration`` or ``q_deg`` of a table, in radians; None if neither."""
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
        return np.radians(c.vector(d, "q_deg", robot.n, table, index))
    return None


def read_start(c: _Ctx, data: dict, robot: Robot) -> np.ndarray:
    """``[start]``: the configuration the arm starts from at rest (default ``home``)."""
    start = data.get("start", {"configuration": "home"} if "home" in robot.configurations else {})
    c.check_keys(start, keys.START, "start")
    q_start = _configuration(c, robot, start, "start")
    if q_start is None:
        raise c.error("start", "give `configuration` or `q_deg`")
    return q_start


def read_goals(c: _Ctx, data: dict, robot: Robot) -> list[Goal]:
    """``[[goals]]``: configurations or positions (with pitch and yaw), each with a hold
    (default: until the end of the run); named ``goal k`` (0-based)."""
    goals_raw = data.get(
        "goals",
        [{"configuration": "operating_point"}] if "operating_point" in robot.configurations else [],
    )
    if not isinstance(goals_raw, list) or not goals_raw:
        raise c.error("goals", "needs at least one [[goals]] table")
    goals = []
    for k, g in enumerate(goals_raw):
        c.check_keys(g, keys.GOAL, "goals", k)
        q = _configuration(c, robot, g, "goals", k)
        hold = c.number(g, "hold_s", "goals", default=math.inf, positive=True, index=k)
        if q is not None:
            goals.append(Goal.from_configuration(robot, q, hold=hold, name=f"goal {k}"))
        elif "position_m" in g:
            pos = c.vector(g, "position_m", 3, "goals", k)
            pitch = (
                math.radians(c.number(g, "pitch_deg", "goals", index=k))
                if "pitch_deg" in g
                else None
            )
            yaw = math.radians(c.number(g, "yaw_deg", "goals", index=k)) if "yaw_deg" in g else None
            goals.append(Goal(pos, pitch, yaw, hold=hold, name=f"goal {k}"))
        else:
            raise c.error("goals", "give `configuration`, `q_deg` or `position_m`", "goals", k)
    return goals


def read_poles(c: _Ctx, data: dict, table: str, default: tuple) -> tuple:
    """``[controller]`` or ``[observer]``: ``poles`` (1/s), else ``default``."""
    d = data.get(table, {})
    c.check_keys(d, keys.POLES, table)
    if "poles" not in d:
        return default
    p = d["poles"]
    if not isinstance(p, list) or not all(isinstance(x, (int, float)) for x in p):
        raise c.error("poles", "expected a list of numbers (1/s)", table)
    return tuple(float(x) for x in p)


def read_sensors(c: _Ctx, data: dict, robot: Robot) -> Sensors:
    """``[sensors]``: encoders (counts per revolution, noise in counts, seed) or ideal."""
    s = data.get("sensors", {})
    c.check_keys(s, keys.SENSORS, "sensors")
    if s.get("ideal", False):
        return Sensors.ideal(robot)
    return Sensors.encoders(
        robot,
        counts_per_rev=c.number(s, "counts_per_rev", "sensors", default=4000.0, positive=True),
        noise_counts=c.number(s, "noise_counts", "sensors", default=0.5),
        seed=int(c.number(s, "seed", "sensors", default=0, integer=True)),
    )


def read_faults(c: _Ctx, data: dict, robot: Robot) -> list[Fault]:
    """``[[faults]]``: kind, joint (1..n), onset and end (s), and the model's parameter key."""
    n = robot.n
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
        pk = keys.FAULT_PARAMETER_KEYS[kind]
        allowed = keys.FAULT | ({pk[0]} if pk else set())
        c.check_keys(f, allowed, "faults", k)
        joint = f.get("joint")
        if isinstance(joint, bool) or not isinstance(joint, int):
            raise c.error("joint", f"expected a joint number 1..{n}, got {joint!r}", "faults", k)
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
    return faults


def read_residuals(c: _Ctx, data: dict) -> Residuals:
    """``[residuals]``: a preset (``fdi`` or ``paper``) and its generators' overrides."""
    r = data.get("residuals", {})
    c.check_keys(r, keys.RESIDUALS, "residuals")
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
    return Residuals(
        nonlinear_observer=r.get("nonlinear_observer_rad_per_s", base_res.nonlinear_observer),
        momentum_gain=r.get("momentum_gain_per_s", base_res.momentum_gain),
        velocity_source=vs,
        bank=None if bank is None else (float(bank[0]), float(bank[1]), int(bank[2])),
    )


def read_decision(c: _Ctx, data: dict, n: int) -> Decision:
    """``[decision]``: hold, arming and isolation window (s), and ``[decision.thresholds]``."""
    dd = data.get("decision", {})
    c.check_keys(dd, keys.DECISION, "decision")
    thr_raw = dd.get("thresholds", {})
    c.check_keys(thr_raw, set(keys.THRESHOLD_KEYS), "decision.thresholds")
    thresholds = {}
    for key, val in thr_raw.items():
        fam, scale = keys.THRESHOLD_KEYS[key]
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
    return Decision(
        thresholds=thresholds,
        hold=c.number(dd, "hold_s", "decision", default=0.0),
        arm_time=c.number(dd, "arm_time_s", "decision", default=0.0),
        isolation_window=c.number(dd, "isolation_window_s", "decision", default=2e-3),
    )
