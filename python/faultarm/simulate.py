"""Former home of the closed-loop simulation, kept for one release: import from
:mod:`faultarm.simulation` (and :mod:`faultarm.faults` for the fault models) instead."""

from faultarm.faults import ACTUATOR_FAULTS, FAULT_MODELS, SENSOR_FAULTS, Fault
from faultarm.simulation import (
    FAMILIES,
    ClosedLoop,
    Decision,
    Event,
    Residuals,
    Sensors,
    SimulationResult,
    simulate,
)

__all__ = [
    "ClosedLoop",
    "simulate",
    "Sensors",
    "Residuals",
    "Decision",
    "FAMILIES",
    "Event",
    "SimulationResult",
    "Fault",
    "FAULT_MODELS",
    "SENSOR_FAULTS",
    "ACTUATOR_FAULTS",
]
