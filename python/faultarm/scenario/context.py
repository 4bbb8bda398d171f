"""The reading context of a scenario file: its path and text, and errors that name the file,
the line and the key (:class:`~faultarm.errors.ScenarioError`), with the checks of keys,
numbers and vectors every table uses."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from faultarm.errors import ScenarioError
from faultarm.tomlfile import line_of
from faultarm.tomlfile import where as where_in


@dataclass
class _Ctx:
    path: str
    text: str

    def error(self, key: str, msg: str, table: str | None = None, index: int = 0) -> ScenarioError:
        line = line_of(self.text, key.split(".")[-1].split("[")[0], table, index)
        where = where_in(self.path, line)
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
