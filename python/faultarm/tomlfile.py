"""Where a key stands in a TOML file, for error messages that name the file, line and key.

``tomllib`` gives values, not positions, so the line of a key is found by a plain scan of the
text: the ``key = ...`` line inside a table (the ``index``-th occurrence of an array of
tables), else the table's header. Every file format of the package (scenarios, campaign specs,
FMECA charts) reports its errors through :func:`line_of` and :func:`where`.
"""

from __future__ import annotations


def line_of(text: str, key: str, table: str | None = None, index: int = 0) -> int | None:
    """1-based line of ``key = ...`` inside table ``table`` (its ``index``-th occurrence for an
    array of tables), or of the table header; None when neither is found.

    ``table=None`` looks before the first table header.
    """
    current, count, header_line = None, -1, None
    for k, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#")[0].strip()
        if line.startswith("["):
            name = line.strip("[]").strip()
            current = name
            if name == table:
                count += 1
                if count == index and header_line is None:
                    header_line = k
            continue
        in_table = current == table and (table is None or count == index)
        if in_table and line.split("=")[0].strip() == key:
            return k
    return header_line


def first_line_of(text: str, key: str) -> int | None:
    """1-based line of the first ``key = ...`` in any table; None when there is none (for
    messages that know the key but not its table)."""
    for k, raw in enumerate(text.splitlines(), start=1):
        if raw.split("#")[0].split("=")[0].strip() == key:
            return k
    return None


def where(path: object, line: int | None) -> str:
    """``"path: line N"``, or ``"path"`` when the line is not known."""
    return f"{path}: line {line}" if line else f"{path}"


__all__ = ["line_of", "first_line_of", "where"]
