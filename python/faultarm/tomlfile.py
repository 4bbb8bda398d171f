"""Where a key stands in a TOML file, and what each key may hold: the one validation layer of
the package's file formats (scenarios, campaign specs, FMECA charts).

``tomllib`` gives values, not positions, so the line of a key is found by a plain scan of the
text: the ``key = ...`` line inside a table (the ``index``-th occurrence of an array of
tables), else the table's header. Every file format of the package reports its errors through
:func:`line_of` and :func:`where`.

What a key may hold is a :class:`Key`: its type, unit, range, length, default and meaning. A
file format declares its keys as tables of :class:`Key` (``faultarm.scenario.keys``, the
campaign spec's ``SPEC_KEYS``); :func:`check` validates one value against its key (type
first, then sign, range and length) and :class:`FileContext` turns a problem into one line
naming the file, the line and the key. The same tables can generate the file reference.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from faultarm.errors import ScenarioError


def line_of(text: str, key: str, table: str | None = None, index: int = 0) -> int | None:
    """1-based line of ``key = ...`` inside table ``table`` (its ``index``-th occurrence for an
    array of tables), or of the table header; None when neither is found.

    ``table=None`` looks before the first table header. Subtables of an array of tables
    (``[rows.joint_overrides.2]`` after the ``index``-th ``[[rows]]``) are looked up inside that
    occurrence: ``table="rows.joint_overrides.2"`` with the row's ``index``.
    """
    if not text:
        return None
    head, dot, _ = (table or "").partition(".")
    current, count, header_line = None, -1, None
    parent_count = -1
    for k, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#")[0].strip()
        if line.startswith("["):
            name = line.strip("[]").strip()
            current = name
            if line.startswith("[[") and name == head:
                parent_count += 1
            if name == table:
                count += 1
                hit = count == index or (dot and parent_count == index)
                if hit and header_line is None:
                    header_line = k
            continue
        if table is None:
            in_table = current is None
        elif current == table:
            in_table = count == index or bool(dot and parent_count == index)
        else:
            in_table = False
        if in_table and line.split("=")[0].strip().strip('"') == key:
            return k
    return header_line


def where(path: object, line: int | None) -> str:
    """``"path: line N"``, or ``"path"`` when the line is not known."""
    return f"{path}: line {line}" if line else f"{path}"


#: Largest file the package reads as text (bytes): a description is a few kilobytes.
MAX_FILE_BYTES = 16 * 2**20


def read_text(path, what: str, error_class: type[Exception] = ScenarioError) -> str:
    """The text of a regular file of at most :data:`MAX_FILE_BYTES`, UTF-8; the format's error
    otherwise (a device such as ``/dev/zero``, a folder, a binary file), on one line."""
    from pathlib import Path

    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such {what}")
    if not p.is_file():
        raise error_class(f"{p}: not a regular file (a {what} is a TOML text file)")
    size = p.stat().st_size
    if size > MAX_FILE_BYTES:
        raise error_class(
            f"{p}: {size} bytes is too large for a {what} (at most {MAX_FILE_BYTES} bytes)"
        )
    try:
        return p.read_bytes()[: MAX_FILE_BYTES + 1].decode("utf-8")
    except UnicodeDecodeError as e:
        raise error_class(f"{p}: not a UTF-8 text file (byte {e.start})") from None


# ------------------------------------------------------------------------------ key specs


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: Default of a key that must be given.
REQUIRED: Any = _Required()

#: Types a :class:`Key` may declare.
TYPES = (
    "number",  # a finite real number (int or float, not bool)
    "integer",  # an integer (not bool, not 1.0)
    "bool",  # true or false
    "string",  # a string (``choices``: one of them)
    "numbers",  # a list of finite real numbers (``length``: how many)
    "integers",  # a list of integers
    "strings",  # a list of strings (``choices``: each one of them)
    "table",  # a table (checked by its own keys)
    "any",  # checked by the reader
)


@dataclass(frozen=True)
class Key:
    """One key of a file: what it may hold and what it means.

    Attributes
    ----------
    name : the key as written in the file.
    type : one of :data:`TYPES`.
    doc : what the key means (one line).
    unit : its unit (``"s"``, ``"deg"``, ...), None if none.
    default : the value when the key is absent; :data:`REQUIRED` if it must be given.
    min, max : bounds of the number (of each element for lists); ``min_open`` / ``max_open``
        exclude the bound itself.
    length : for lists: an int, ``"n"`` (the robot's joint count) or ``"2n"``, None: any
        (``nonempty`` refuses the empty list); ``unique``: no repeated element.
    choices : the values a string (each string of a list) may take; ``noun`` names them in
        messages (``"unknown fault kind 'x'; known: ..."``).
    """

    name: str
    type: str
    doc: str = ""
    unit: str | None = None
    default: Any = REQUIRED
    min: float | None = None
    max: float | None = None
    min_open: bool = False
    max_open: bool = False
    length: int | str | None = None
    nonempty: bool = False
    unique: bool = False
    choices: tuple[Any, ...] | None = None
    noun: str = "value"

    def __post_init__(self):
        if self.type not in TYPES:
            raise ValueError(f"Key {self.name}: unknown type {self.type!r}")

    # ------------------------------------------------------------ description
    def bounds(self) -> str:
        """The range in words, e.g. ``"positive"``, ``"in [0, 1]"``, or ``""``."""
        lo, hi = self.min, self.max
        g = _num
        if lo == 0 and hi is None:
            return "positive" if self.min_open else "non-negative"
        if hi == 0 and lo is None and self.max_open:
            return "negative"
        if lo is not None and hi is not None:
            return (
                f"in {'(' if self.min_open else '['}{g(lo)}, {g(hi)}{')' if self.max_open else ']'}"
            )
        if lo is not None:
            return f"{'>' if self.min_open else '>='} {g(lo)}"
        if hi is not None:
            return f"{'<' if self.max_open else '<='} {g(hi)}"
        return ""

    def describe(self, n: int | None = None) -> str:
        """What the key holds in words (for messages and the file reference)."""
        b = self.bounds()
        unit = f" ({self.unit})" if self.unit else ""
        if self.type in ("number", "integer"):
            s = "number" if self.type == "number" else "integer"
            if b in ("positive", "non-negative", "negative"):
                return f"a {b} {s}{unit}"
            s = "a number" if self.type == "number" else "an integer"
            return f"{s}{' ' + b if b else ''}{unit}"
        if self.type == "bool":
            return "true or false"
        if self.type == "string":
            if self.choices:
                return "one of " + ", ".join(repr(c) for c in self.choices)
            return "a string"
        if self.type in ("numbers", "integers", "strings"):
            size = _length(self.length, n)
            what = {"numbers": "numbers", "integers": "integers", "strings": "strings"}[self.type]
            count = f"{size} " if size is not None else ""
            s = f"a list of {count}{what}"
            if b:
                s += f", each {b}"
            if self.choices:
                s += f", each one of {', '.join(repr(c) for c in self.choices)}"
            return s + unit
        return self.type


def _num(v: float) -> str:
    """A bound or a value in a message: integers in full, other numbers with ``:g``."""
    return str(v) if isinstance(v, int) else f"{v:g}"


def _length(length: int | str | None, n: int | None) -> int | None:
    if length is None or isinstance(length, int):
        return length
    if n is None:
        return None
    return {"n": n, "2n": 2 * n}[length]


class KeyProblem(ValueError):
    """What is wrong with one value (the message only; the caller names the file and key)."""


def is_real(x: Any) -> bool:
    """A real number: int or float (numpy's too), not bool, not complex."""
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def is_integer(x: Any) -> bool:
    """An integer (numpy's too), not bool, not a float such as 1.0."""
    return isinstance(x, numbers.Integral) and not isinstance(x, bool)


def _got(v: Any) -> str:
    r = repr(v) if not isinstance(v, (dict, list, tuple)) else _short(v)
    r = " ".join(r.split())  # one line (the repr of a numpy matrix has several)
    return r if len(r) <= 60 else r[:57] + "..."


def _short(v: Any) -> str:
    try:
        r = repr(v)
    except RecursionError:  # pragma: no cover - repr guards itself against cycles
        r = f"a {type(v).__name__}"
    return r


def _check_bounds(key: Key, v: float, what: str = "") -> None:
    lo, hi = key.min, key.max
    bad = (lo is not None and (v <= lo if key.min_open else v < lo)) or (
        hi is not None and (v >= hi if key.max_open else v > hi)
    )
    if bad:
        unit = f" ({key.unit})" if key.unit and key.unit != "1" else ""
        raise KeyProblem(f"{what}must be {key.bounds()}{unit}, got {_num(v)}")


def _scalar(key: Key, v: Any, kind: str, what: str = "") -> Any:
    if kind == "integer":
        if not is_integer(v):
            raise KeyProblem(f"{what}expected an integer, got {_got(v)}")
        v = int(v)
        _check_bounds(key, v, what)
        return v
    if kind == "number":
        if not is_real(v):
            raise KeyProblem(f"{what}expected a real number, got {_got(v)}")
        v = float(v)
        if not math.isfinite(v):
            raise KeyProblem(f"{what}must be finite, got {v}")
        _check_bounds(key, v, what)
        return v
    if kind == "string":
        if not isinstance(v, str):
            raise KeyProblem(f"{what}expected a string, got {_got(v)}")
        if key.choices is not None and v not in key.choices:
            raise KeyProblem(
                f"{what}unknown {key.noun} {v!r}; known: {', '.join(str(c) for c in key.choices)}"
            )
        return v
    raise AssertionError(kind)  # pragma: no cover


def check(key: Key, value: Any, n: int | None = None) -> Any:
    """``value`` checked against ``key`` (type, then sign and range, then length) and
    normalised: numbers as float, integers as int, lists as tuples. Raises
    :class:`KeyProblem` with what is wrong."""
    t = key.type
    if t == "any":
        return value
    if t == "bool":
        if not isinstance(value, bool):
            raise KeyProblem(f"expected true or false, got {_got(value)}")
        return value
    if t == "table":
        if not isinstance(value, Mapping):
            raise KeyProblem(f"expected a table, got {_got(value)}")
        return value
    if t in ("number", "integer", "string"):
        return _scalar(key, value, t)
    # lists
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence | _array()):
        raise KeyProblem(f"expected {key.describe(n)}, got {_got(value)}")
    items = list(value)
    size = _length(key.length, n)
    if size is not None and len(items) != size:
        raise KeyProblem(f"expected {key.describe(n)}, got {len(items)}: {_got(value)}")
    if key.nonempty and not items:
        raise KeyProblem(f"expected a non-empty list, got {_got(value)}")
    kind = t[:-1]
    out = tuple(
        _scalar(key, x, kind, f"element {i + 1}: " if len(items) > 1 else "")
        for i, x in enumerate(items)
    )
    if key.unique and len(set(out)) != len(out):
        raise KeyProblem(f"repeated element in {_got(value)}")
    return out


def argument(
    owner: str,
    name: str,
    value: Any,
    type_: str,
    error_class: type[Exception] = ValueError,
    n: int | None = None,
    **kw: Any,
) -> Any:
    """An API argument checked like a file key (:func:`check`): ``"owner: name: problem"`` as
    ``error_class`` otherwise (a string, a complex number, NaN, a wrong length)."""
    try:
        return check(Key(name, type_, **kw), value, n)
    except KeyProblem as e:
        raise error_class(f"{owner}: {name}: {e}") from None
    except RecursionError:  # pragma: no cover - a self-referencing container
        raise error_class(f"{owner}: {name}: a self-referencing container") from None


def _array() -> type:
    import numpy as np

    return np.ndarray


@dataclass
class FileContext:
    """A file being read: its path and text, for errors naming the file, the line and the key.

    ``error_class`` is the library error the format raises (:class:`ScenarioError` by default).
    Keys of an array of tables (``[[faults]]``) are named with their index: ``faults[0].kind``.
    """

    path: str
    text: str = ""
    error_class: type[Exception] = ScenarioError
    arrays: tuple[str, ...] = ()

    def full_name(self, key: str, table: str | None, index: int = 0) -> str:
        if not table:
            return key
        if table in self.arrays:
            return f"{table}[{index}].{key}" if key else f"{table}[{index}]"
        return f"{table}.{key}" if key else table

    def line(self, key: str, table: str | None = None, index: int = 0) -> int | None:
        """The line of ``key`` in ``table``; a dotted key (``magnitudes.factor``) is looked up
        in its subtable (``[faults.magnitudes]``) first, then as an inline table."""
        head, _, rest = key.partition(".")
        head = head.split("[")[0]
        if rest and self.text:
            sub = f"{table}.{head}" if table else head
            if line_of(self.text, "", sub, index) is not None:  # the subtable exists
                return line_of(self.text, rest.split(".")[0], sub, index)
        return line_of(self.text, head, table, index)

    def error(self, key: str, msg: str, table: str | None = None, index: int = 0) -> Exception:
        """The format's error: ``path: line N: key `table.key`: msg``, on one line."""
        loc = where(self.path, self.line(key, table, index) if key else self.line("", table, index))
        msg = " ".join(str(msg).split())
        return self.error_class(f"{loc}: key `{self.full_name(key, table, index)}`: {msg}")

    def check_keys(
        self, d: Any, allowed: Any, table: str | None, index: int = 0
    ) -> Mapping[str, Any]:
        """``d`` is a table whose keys are all in ``allowed``."""
        if not isinstance(d, Mapping):
            raise self.error("", f"expected a table, got {_got(d)}", table, index)
        for k in d:
            if k not in allowed:
                raise self.error(
                    str(k), f"unknown key; allowed: {', '.join(sorted(allowed))}", table, index
                )
        return d

    def read(
        self,
        d: Mapping[str, Any],
        key: Key,
        table: str | None = None,
        index: int = 0,
        n: int | None = None,
    ) -> Any:
        """The value of ``key`` in table ``d``, checked (see :func:`check`), or its default."""
        if key.name not in d:
            if key.default is REQUIRED:
                raise self.error(key.name, f"missing: {key.describe(n)}", table, index)
            return key.default
        try:
            return check(key, d[key.name], n)
        except KeyProblem as e:
            raise self.error(key.name, str(e), table, index) from None


__all__ = [
    "line_of",
    "where",
    "Key",
    "KeyProblem",
    "REQUIRED",
    "TYPES",
    "check",
    "is_real",
    "is_integer",
    "FileContext",
    "read_text",
    "argument",
    "MAX_FILE_BYTES",
]
