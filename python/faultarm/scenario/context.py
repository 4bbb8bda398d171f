"""The reading context of a scenario file: its path and text, and errors that name the file,
the line and the key (:class:`~faultarm.errors.ScenarioError`), on the package's one
validation layer (:class:`faultarm.tomlfile.FileContext`, keys declared in
:mod:`faultarm.scenario.keys`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from faultarm.errors import ScenarioError
from faultarm.tomlfile import FileContext, Key


@dataclass
class _Ctx(FileContext):
    """A scenario file being read (``[[faults]]`` and ``[[goals]]`` are arrays of tables)."""

    error_class: type[Exception] = ScenarioError
    arrays: tuple[str, ...] = ("faults", "goals")

    data: dict | None = None

    def goal_keys(self, index: int) -> set[str]:
        """The keys of goal ``index`` as the file gives them (none when unknown)."""
        goals = (self.data or {}).get("goals")
        if isinstance(goals, list) and index < len(goals) and isinstance(goals[index], dict):
            return set(goals[index])
        return set()

    def vector(self, d: dict, key: Key, table: str | None, index: int = 0, n=None) -> np.ndarray:
        """A list key, checked, as a float array."""
        return np.asarray(self.read(d, key, table, index, n), dtype=float)
