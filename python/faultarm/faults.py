"""Fault models: the one registry, and :class:`Fault`, a fault on one joint over an interval.

The Rust core defines what each fault model does to the plant or the measurement
(``rust/faults.rs``) and lists them (``_core.fault_kinds()``: name, class, parameter, SI unit).
This module adds what only the layers above need: the scenario-file key of the parameter and
its conversion, the nominal magnitude used when none is given, and whether the fault shows on a
joint at rest. Every list of fault models in the package reads :data:`FAULT_MODELS`; a test
checks it against the core's list.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from faultarm import _core
from faultarm.errors import ScenarioError

DEG = math.pi / 180.0


@dataclass(frozen=True)
class FaultModel:
    """One fault model of the simulator.

    Attributes
    ----------
    kind : the model's name (``"sensor_offset"``, ...), as the core, the files and the
        results spell it.
    fault_class : ``"sensor"`` or ``"actuator"``: the component the fault hits, and the
        class the isolation must name.
    parameter : the name of the model's one parameter (``"offset"``, ...), or None.
    unit : the parameter's SI unit (``"rad"``, ``"rad/s"``, ``"N m"``, ``"V"``, ``"1"``), or None.
    file_key : the parameter's key in scenario files (``"offset_deg"``, ...), or None.
    file_scale : file value × ``file_scale`` = SI value (π/180 for the keys in degrees).
    nominal : a physically meaningful magnitude (SI) used when none is given.
    needs_motion : the fault leaves no trace on a joint at rest (a stuck encoder, a jam), so
        its onset must fall during a motion to be observable.
    bounds : (low, high) the parameter's meaningful range (SI, closed): an offset within ±π
        rad, a factor in [0, 1]; (−inf, inf) where any finite value means something.
    identity : the parameter value that makes no fault (an offset, rate or torque of 0, a
        factor of 1), or None; a failure mode of a chart cannot have it.
    """

    kind: str
    fault_class: str
    parameter: str | None
    unit: str | None
    file_key: str | None
    file_scale: float
    nominal: float
    needs_motion: bool
    bounds: tuple[float, float] = (-math.inf, math.inf)
    identity: float | None = None


# What the core does not know: file key, its scale, nominal magnitude, needs motion. The
# nominal magnitudes: an encoder offset of 0.01 rad (0.57°, about 640 counts of a 4000-count
# encoder behind a 100:1 gear), a drift of 0.05 rad/s (a slipping code disc), an additive
# joint torque of 5 N m, the paper's +5 V amplifier saturation, an actuator keeping 30 % of
# its effectiveness.
_FILE: dict[str, tuple[str | None, float, float, bool]] = {
    "sensor_offset": ("offset_deg", DEG, 0.01, False),
    "sensor_drift": ("rate_deg_per_s", DEG, 0.05, False),
    "sensor_stuck": (None, 1.0, 0.0, True),
    "actuator_torque": ("torque_nm", 1.0, 5.0, False),
    "amplifier_saturation": ("voltage_v", 1.0, 5.0, False),
    "actuator_effectiveness": ("factor", 1.0, 0.3, False),
    "joint_locked": (None, 1.0, 0.0, True),
}
# The parameter's range and its no-fault value, where it has them.
_RANGE: dict[str, tuple[tuple[float, float], float | None]] = {
    "sensor_offset": ((-math.pi, math.pi), 0.0),
    "sensor_drift": ((-math.inf, math.inf), 0.0),
    "actuator_torque": ((-math.inf, math.inf), 0.0),
    "actuator_effectiveness": ((0.0, 1.0), 1.0),
}


def _registry() -> dict[str, FaultModel]:
    out = {}
    for kind, cls, parameter, unit in _core.fault_kinds():
        file_key, scale, nominal, motion = _FILE[kind]
        bounds, identity = _RANGE.get(kind, ((-math.inf, math.inf), None))
        out[kind] = FaultModel(
            kind, cls, parameter, unit, file_key, scale, nominal, motion, bounds, identity
        )
    return out


#: The fault models, by kind, in the core's order.
FAULT_MODELS: dict[str, FaultModel] = _registry()
#: Kinds of the sensor and of the actuator faults, in the core's order.
SENSOR_FAULTS: tuple[str, ...] = tuple(
    k for k, m in FAULT_MODELS.items() if m.fault_class == "sensor"
)
ACTUATOR_FAULTS: tuple[str, ...] = tuple(
    k for k, m in FAULT_MODELS.items() if m.fault_class == "actuator"
)


def _real(x) -> bool:  # a real number, not bool, not complex (faultarm.tomlfile's is_real)
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def _integer(x) -> bool:  # an integer, not bool, not 1.0
    return isinstance(x, numbers.Integral) and not isinstance(x, bool)


def fault_model(kind: str) -> FaultModel:
    """The registry entry of ``kind``; ScenarioError naming the known kinds otherwise."""
    try:
        return FAULT_MODELS[kind]
    except (KeyError, TypeError):
        raise ScenarioError(
            f"unknown fault kind {kind!r}; known: {', '.join(FAULT_MODELS)}"
        ) from None


def fault_class(kind: str) -> str:
    """``"sensor"`` or ``"actuator"`` for a fault model of the simulator (ScenarioError for
    an unknown kind, as :func:`fault_model`)."""
    return fault_model(kind).fault_class


@dataclass(frozen=True)
class Fault:
    """A fault on one joint (1-based) over [onset, end) (s).

    ``value`` is the fault model's parameter (see :data:`FAULT_MODELS`): offset (rad), rate
    (rad/s), torque (N m), voltage (V) or factor; unused for ``sensor_stuck`` and
    ``joint_locked``.
    """

    kind: str
    joint: int
    onset: float
    value: float = 0.0
    end: float = math.inf

    def __post_init__(self):
        if not isinstance(self.kind, str) or self.kind not in FAULT_MODELS:
            raise ScenarioError(
                f"fault: unknown kind {self.kind!r}; known: {', '.join(FAULT_MODELS)}"
            )
        if not _integer(self.joint):
            raise ScenarioError(
                f"fault {self.kind}: joint must be an integer (1-based), got {self.joint!r}"
            )
        object.__setattr__(self, "joint", int(self.joint))
        where = f"fault {self.kind} on joint {self.joint}"
        for name in ("onset", "value", "end"):
            v = getattr(self, name)
            if not _real(v):
                raise ScenarioError(f"{where}: {name} must be a real number, got {v!r}")
            v = float(v)
            if not (math.isfinite(v) or (name == "end" and v == math.inf)):
                raise ScenarioError(f"{where}: {name} must be finite, got {v}")
            object.__setattr__(self, name, v)
        if self.onset < 0:
            raise ScenarioError(f"{where}: onset must be a time >= 0 (s), got {self.onset:g}")
        if not self.end > self.onset:
            raise ScenarioError(f"{where}: end must be after onset")
        lo, hi = FAULT_MODELS[self.kind].bounds
        if not lo <= self.value <= hi:
            raise ScenarioError(
                f"fault {self.kind} on joint {self.joint}: "
                f"{FAULT_MODELS[self.kind].parameter} must be in [{lo:g}, {hi:g}], got {self.value}"
            )

    @property
    def model(self) -> FaultModel:
        """The registry entry of this fault's kind."""
        return FAULT_MODELS[self.kind]

    @property
    def fault_class(self) -> str:
        return FAULT_MODELS[self.kind].fault_class

    def check(self, n: int) -> None:
        """Raise ScenarioError unless the joint exists on an n-joint arm."""
        if not 1 <= self.joint <= n:
            raise ScenarioError(
                f"fault {self.kind}: joint {self.joint} does not exist on a {n}-joint arm (joints are 1..{n})"
            )

    def to_core(self) -> tuple[str, int, float, float, float]:
        """(kind, 0-based joint, onset, end, value) as the core takes it."""
        return (
            self.kind,
            int(self.joint) - 1,
            float(self.onset),
            float(self.end),
            float(self.value),
        )


def expected_isolation(fault: Fault) -> tuple[str, int]:
    """The right isolation of ``fault``: (class, joint 1-based)."""
    return fault.fault_class, int(fault.joint)


__all__ = [
    "FaultModel",
    "FAULT_MODELS",
    "SENSOR_FAULTS",
    "ACTUATOR_FAULTS",
    "fault_model",
    "fault_class",
    "Fault",
    "expected_isolation",
]
