"""Scenario files: a whole simulation described in TOML (robot, start, goals, poles, step,
sensors, faults, residuals, decision, accommodation), and :func:`run_scenario`.

The shipped example ``faultarm/models/scenario_example.toml`` documents every key. Keys that
hold degrees end in ``_deg``; times end in ``_s``. Joints are numbered 1..n. Every error is a
:class:`~faultarm.errors.ScenarioError` naming the file, the line and the key.

Modules: :mod:`~faultarm.scenario.keys` (the keys of each table and their units),
:mod:`~faultarm.scenario.context` (errors naming file, line and key),
:mod:`~faultarm.scenario.tables` (one reader per table), :mod:`~faultarm.scenario.model`
(:class:`Scenario`, how it runs).
"""

from faultarm.scenario.keys import FAULT_PARAMETER_KEYS, THRESHOLD_KEYS
from faultarm.scenario.model import Goal, Scenario, run_scenario

__all__ = ["Scenario", "Goal", "run_scenario", "FAULT_PARAMETER_KEYS", "THRESHOLD_KEYS"]
