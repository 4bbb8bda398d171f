"""The keys of a scenario file, per table, and their conversions to SI units and radians.

Keys that hold degrees end in ``_deg``; times end in ``_s``. The fault parameter keys come from
the fault registry (:data:`faultarm.faults.FAULT_MODELS`).
"""

from __future__ import annotations

import math

from faultarm.faults import FAULT_MODELS

#: Scenario-file parameter key of each fault model, with its conversion to SI/radians.
FAULT_PARAMETER_KEYS: dict[str, tuple[str, float] | None] = {
    k: None if m.file_key is None else (m.file_key, m.file_scale) for k, m in FAULT_MODELS.items()
}
#: Threshold keys of the [decision.thresholds] table and their conversion to the core's units.
THRESHOLD_KEYS = {
    "luenberger_deg": ("luenberger", math.pi / 180),
    "innovation_deg": ("innovation", math.pi / 180),
    "observer_bank_deg": ("observer_bank", math.pi / 180),
    "momentum_nm": ("momentum", 1.0),
}

TOP = {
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
GOAL = {"configuration", "q_deg", "position_m", "pitch_deg", "yaw_deg", "hold_s"}
START = {"configuration", "q_deg"}
POLES = {"poles"}
SENSORS = {"counts_per_rev", "noise_counts", "seed", "ideal"}
RESIDUALS = {
    "preset",
    "nonlinear_observer_rad_per_s",
    "momentum_gain_per_s",
    "velocity_source",
    "bank",
}
DECISION = {"thresholds", "hold_s", "arm_time_s", "isolation_window_s"}
FAULT = {"kind", "joint", "onset_s", "end_s"}
