"""The configuration of a closed-loop run: sensors, residual generators, decision, and the one
builder of the dictionary the core takes (:func:`core_config`).

Joints are numbered 1..n in fault specifications and events; arrays are indexed from 0.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from faultarm.errors import ScenarioError
from faultarm.faults import Fault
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


def core_config(
    design,
    *,
    sensors: Sensors,
    faults: Iterable[Fault],
    residuals: Residuals,
    decision: Decision,
    enabled: Sequence[bool],
    record_every: int = 1,
) -> dict:
    """The configuration dict of one run as ``_core.Simulation`` and ``_core.run_batch`` take
    it: the design's controller and observer, the sensors, the faults (checked against the
    arm's joints), the residual generators and the decision with the ``enabled`` joints."""
    n = len(enabled)
    faults = list(faults)
    for f in faults:
        f.check(n)
    return {
        "dt": design.dt,
        "controller": design.controller_dict(),
        "observer": design.observer_dict(),
        "sensors": sensors.to_core(),
        "faults": [f.to_core() for f in faults],
        "residuals": residuals.to_core(n),
        "decision": decision.to_core(n, enabled),
        "record_every": int(record_every),
    }
