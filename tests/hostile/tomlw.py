"""A small TOML writer for the mutated documents (``tomllib`` reads, nothing in the standard
library writes): tables, arrays of tables, inline tables inside mixed arrays, strings, booleans,
integers of any size, floats including ``nan`` and ``inf``, and dates and times.

The mutations produce documents no hand would write (a table where a number stood, a string
inside a list of numbers); every one of them must come out as TOML that ``tomllib`` reads back
to the same document, which :func:`dumps` checks.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import re
import tomllib

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k)


def _is_table_array(v) -> bool:
    return isinstance(v, list) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def value(v) -> str:
    """One value as inline TOML."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (_dt.datetime, _dt.date, _dt.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"no TOML for {type(v).__name__}")


def _emit(table: dict, path: list[str], out: list[str]) -> None:
    subtables, arrays = [], []
    for k, v in table.items():
        if isinstance(v, dict):
            subtables.append((k, v))
        elif _is_table_array(v):
            arrays.append((k, v))
        else:
            out.append(f"{_key(k)} = {value(v)}")
    for k, v in subtables:
        p = path + [_key(k)]
        out.append("")
        out.append(f"[{'.'.join(p)}]")
        _emit(v, p, out)
    for k, v in arrays:
        p = path + [_key(k)]
        for item in v:
            out.append("")
            out.append(f"[[{'.'.join(p)}]]")
            _emit(item, p, out)


def dumps(doc: dict) -> str:
    """``doc`` as TOML text that reads back to ``doc`` (checked; NaN compared as NaN)."""
    out: list[str] = []
    _emit(doc, [], out)
    text = "\n".join(out) + "\n"
    back = tomllib.loads(text)
    if not _same(back, doc):
        raise AssertionError(f"the TOML writer does not round-trip:\n{text}")
    return text


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return a == b
