"""Mutations of a TOML document and the Hypothesis strategy that draws them.

A mutation picks one place of the document (a key of a table, or an element of a list) and
does one hostile thing to it: a value of another type, the sign flipped, the magnitude scaled
by 1e-300 ... 1e300, a list's length changed, NaN or +-inf, the key deleted, or an unknown key
added beside it. :func:`expectation` says whether the file formats promise to refuse it.
"""

from __future__ import annotations

import copy
import datetime as dt
import math
from dataclasses import dataclass
from typing import Any

from hypothesis import strategies as st

from .filespecs import FileFormat

Path_ = tuple  # of str (table keys) and int (list indices)


@dataclass(frozen=True)
class Mutation:
    path: Path_
    kind: str  # type, sign, scale, length, nonfinite, delete, unknown
    value: Any = None  # the new value (type, scale, nonfinite, length, unknown)
    new_key: str | None = None  # unknown: the key added

    def __repr__(self) -> str:
        where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in self.path) or "."
        if self.kind == "delete":
            return f"delete {where}"
        if self.kind == "unknown":
            return f"add {where}.{self.new_key} = {self.value!r}"
        return f"{self.kind}: {where} = {_short(self.value)}"

    @property
    def key(self) -> str:
        """The key a message must name: the added key, or the nearest table key of the place."""
        if self.kind == "unknown":
            return self.new_key
        return next(p for p in reversed(self.path) if isinstance(p, str))


def _short(v) -> str:
    """A value as in the file, a long list as its first elements and its length."""
    if isinstance(v, list) and len(v) > 6:
        return "[" + ", ".join(repr(x) for x in v[:3]) + f", ... ({len(v)} elements)]"
    return repr(v)


def get(doc, path: Path_):
    for p in path:
        doc = doc[p]
    return doc


def places(doc) -> list[Path_]:
    """Every key of every table and every element of every list of scalars or lists, in
    document order (the elements of an array of tables are tables, reached through their keys)."""
    out: list[Path_] = []

    def walk(v, path):
        if isinstance(v, dict):
            for k, x in v.items():
                out.append(path + (k,))
                walk(x, path + (k,))
        elif isinstance(v, list):
            for i, x in enumerate(v):
                if isinstance(x, dict):
                    walk(x, path + (i,))
                else:
                    out.append(path + (i,))
                    walk(x, path + (i,))

    walk(doc, ())
    return out


def tables(doc) -> list[Path_]:
    """Every table of the document (the root, subtables, elements of arrays of tables)."""
    out: list[Path_] = [()]
    for p in places(doc):
        if isinstance(get(doc, p), dict):
            out.append(p)
    for p in places(doc):  # elements of arrays of tables
        v = get(doc, p)
        if isinstance(v, list):
            out += [p + (i,) for i, x in enumerate(v) if isinstance(x, dict)]
    return out


def apply(doc: dict, m: Mutation) -> dict:
    """A mutated deep copy of ``doc``."""
    doc = copy.deepcopy(doc)
    if m.kind == "unknown":
        get(doc, m.path)[m.new_key] = m.value
        return doc
    parent, last = get(doc, m.path[:-1]), m.path[-1]
    if m.kind == "delete":
        del parent[last]
    else:
        parent[last] = m.value
    return doc


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _type_of(v) -> str:
    if isinstance(v, bool):
        return "bool"
    if _is_num(v):
        return "number"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "list"
    if isinstance(v, dict):
        return "table"
    return "datetime"


_OTHERS: dict[str, st.SearchStrategy] = {
    "bool": st.booleans(),
    "number": st.sampled_from([0, 1, -1, 1.5, 2**64, 2**63, -(2**63) - 1]),
    "string": st.sampled_from(["", "x", "1.0", "nan", "paper5", "home", "../" * 8 + "etc/passwd"]),
    "list": st.sampled_from([[], [1.0], ["a"], [[1.0, 2.0]], [{}]]),
    "table": st.sampled_from([{}, {"a": 1}]),
    "datetime": st.sampled_from([dt.datetime(1979, 5, 27, 7, 32), dt.date(2026, 1, 1)]),
}


def _scaled(v, k: int, integer: bool):
    if integer and isinstance(v, int):
        if k <= 0:
            return 0
        return (v or 1) * 10 ** min(k, 25)
    base = v if v else 1.0
    return float(base) * 10.0**k


@st.composite
def mutations(draw, fmt: FileFormat) -> Mutation:
    """One mutation of ``fmt.base``."""
    doc = fmt.base
    kinds = ["type", "sign", "scale", "length", "nonfinite", "delete", "unknown"]
    kind = draw(st.sampled_from(kinds))
    if kind == "unknown":
        where = draw(st.sampled_from(tables(doc)))
        table = get(doc, where)
        existing = [k for k in table if isinstance(k, str)]
        typo = [k + s for k in existing for s in ("s", "_x")]
        name = draw(
            st.one_of(
                st.from_regex(r"\Azz_[a-z][a-z_]{0,10}\Z"),
                st.sampled_from(typo) if typo else st.nothing(),
            )
        )
        value = draw(st.sampled_from([1.0, 1, "x", True, [1.0, 2.0]]))
        return Mutation(where, "unknown", value, name)

    def applicable(p):
        v = get(doc, p)
        return {
            "type": True,
            "sign": _is_num(v) and v != 0,
            "scale": _is_num(v),
            "length": isinstance(v, list),
            "nonfinite": _is_num(v),
            "delete": True,
        }[kind]

    options = [p for p in places(doc) if applicable(p)]
    path = draw(st.sampled_from(options))
    v = get(doc, path)
    key = next(p for p in reversed(path) if isinstance(p, str))
    if kind == "type":
        t = _type_of(v)
        others = [o for o in _OTHERS if o != t]
        new = draw(st.sampled_from(others).flatmap(lambda o: _OTHERS[o]))
        if t == "number" and key in fmt.integer and draw(st.booleans()):
            new = draw(st.sampled_from([0.5, 1.5, float(v) + 0.5]))  # int -> non-integral
        return Mutation(path, "type", new)
    if kind == "sign":
        return Mutation(path, "sign", -v)
    if kind == "scale":
        k = draw(st.integers(-300, 300).filter(lambda k: k != 0))
        return Mutation(path, "scale", _scaled(v, k, key in fmt.integer))
    if kind == "nonfinite":
        return Mutation(path, "nonfinite", draw(st.sampled_from([math.nan, math.inf, -math.inf])))
    if kind == "length":
        n = len(v)
        choices = [m for m in (0, 1, n - 1, n + 1, 10 * n + 3, 10_000) if m != n and m >= 0]
        m = draw(st.sampled_from(choices))
        filler = v[-1] if v else 1.0
        new = copy.deepcopy(v[:m]) + [copy.deepcopy(filler) for _ in range(max(0, m - n))]
        return Mutation(path, "length", new)
    return Mutation(path, "delete")


def expectation(fmt: FileFormat, m: Mutation) -> str | None:
    """Why the formats promise to refuse ``m`` (a short reason), or None when a valid run is
    an acceptable answer too."""
    key = m.key
    if m.kind == "unknown":
        parent = m.path[-1] if m.path else None
        return None if parent in fmt.free_tables else "unknown key"
    old = get(fmt.base, m.path)
    if m.kind == "nonfinite":
        if math.isnan(m.value):
            return "NaN"
        return None if key in fmt.inf_ok else "infinite value"
    if m.kind == "type":
        if key in fmt.polymorphic:
            return None
        if _is_num(old) and _is_num(m.value):  # int for int, or int <-> float
            if key in fmt.integer and not float(m.value).is_integer():
                return "non-integral value of an integer key"
            return _range_reason(fmt, key, m.value)
        return f"a {_type_of(m.value)} where a {_type_of(old)} stands"
    if m.kind == "sign":
        if key in fmt.positive and old != 0:
            return "negative value of a positive quantity"
        if key in fmt.negative and old != 0:
            return "positive pole"
        return _range_reason(fmt, key, m.value)
    if m.kind == "scale":
        return _range_reason(fmt, key, m.value)
    if m.kind == "length":
        if isinstance(m.path[-1], str) and key in fmt.fixed_length:
            return "list of the wrong length"
        if isinstance(m.path[-1], int) and key in fmt.fixed_length:  # a row of a matrix
            return "list of the wrong length"
        return None
    if m.kind == "delete":
        if fmt.optional is not None and key not in fmt.optional and isinstance(m.path[-1], str):
            return "required key deleted"
        if isinstance(m.path[-1], int) and key in fmt.fixed_length:
            return "list of the wrong length"
        return None
    return None


def _range_reason(fmt: FileFormat, key: str, value) -> str | None:
    if key in fmt.ranges and _is_num(value):
        lo, hi = fmt.ranges[key]
        if not lo <= value <= hi:
            return f"out of its range [{lo}, {hi}]"
    return None


def names_for(fmt: FileFormat, m: Mutation) -> set[str]:
    """The key names a message may name for ``m``: the key, any key inside the mutated value
    (a table replaced or deleted), and the keys its constraints couple it with."""
    names = {m.key} | set(fmt.related.get(m.key, ()))
    if m.kind != "unknown":
        old = get(fmt.base, m.path)

        def inner(v):
            if isinstance(v, dict):
                for k, x in v.items():
                    names.add(k)
                    inner(x)
            elif isinstance(v, list):
                for x in v:
                    inner(x)

        inner(old)
    return names
