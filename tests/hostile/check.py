"""The contract of issue 17, as checks on one case's outcome, and the record of every case.

Each check returns violations ``(class, detail)``; a case passes with none. The classes:

* ``crash``: the process died (an abort is -6: "memory allocation failed"; a segfault -11);
* ``hang``: it ran past its timeout and did not stop within a second of SIGINT;
* ``slow``: it ran past its timeout on input that describes a short run (it stopped on SIGINT);
* ``foreign exception``: an exception that is not one of ``faultarm.errors`` (a traceback);
* ``plain ValueError``: a bare ``ValueError`` instead of the library's class (the message is
  checked too);
* ``several lines``: a library error whose message is not one line;
* ``message misses the file`` / ``message misses the key`` / ``message names the wrong key``
  (the key inside another table);
* ``accepted``: input the formats promise to refuse ran as valid;
* ``silent divergence``: a valid run whose states or residuals are not finite;
* ``exit code``: the command line exited with neither 0 nor 2 (or 0 on refused input);
* ``stderr``: an error without exactly one line on stderr;
* ``wrote files``: an error that left files in the output folder.

``HOSTILE_SURVEY=1`` records the violations without failing, so that a run generates all its
examples and the session's summary lists every class found (see :func:`summary`).
"""

from __future__ import annotations

import json
import os
import re
from collections import Counter, defaultdict
from pathlib import Path

SURVEY = os.environ.get("HOSTILE_SURVEY") == "1"

#: every case of the session: test -> list of (case, violations)
CASES: dict[str, list[tuple[str, list[tuple[str, str]]]]] = defaultdict(list)


class Violation(AssertionError):
    """A case broke the contract; one subclass per class, so that Hypothesis reports each
    class of failure as its own bug (with its own minimal example)."""


_CLASSES: dict[str, type[Violation]] = {}


def violation_type(cls: str) -> type[Violation]:
    if cls not in _CLASSES:
        name = "".join(w.capitalize() for w in re.split(r"\W+", cls) if w)
        _CLASSES[cls] = type(name, (Violation,), {})
    return _CLASSES[cls]


def record(test: str, case: str, violations: list[tuple[str, str]]) -> None:
    """Record one case; raise the first violation unless surveying."""
    CASES[test].append((case, violations))
    if violations and not SURVEY:
        cls, detail = violations[0]
        more = "".join(f"\n  also {c}: {d}" for c, d in violations[1:])
        raise violation_type(cls)(f"{cls}: {detail}\n  case: {case}{more}")


def _one_line(msg: str) -> bool:
    return len([ln for ln in msg.splitlines() if ln.strip()]) == 1


def _names(msg: str, names) -> bool:
    return any(re.search(rf"(?<![A-Za-z0-9]){re.escape(n)}(?![A-Za-z0-9])", msg) for n in names)


def message_violations(msg: str, file: Path | None, names, tables=None) -> list[tuple[str, str]]:
    """``tables``: the tables around the mutated key; a message that names the key inside
    another table (``controller.poles`` for a pole of the observer) blames the wrong key."""
    out = []
    if tables:
        leaf = tables[-1]
        quals = re.findall(rf"([A-Za-z_]+)\.{re.escape(leaf)}(?![A-Za-z0-9_])", msg)
        if quals and not any(q in tables[:-1] for q in quals):
            out.append(("message names the wrong key", f"{quals[0]}.{leaf}: {msg[:300]!r}"))
    if not _one_line(msg):
        out.append(("several lines", repr(msg[:300])))
    if file is not None and str(file) not in msg and file.name not in msg:
        out.append(("message misses the file", repr(msg[:300])))
    if names is not None and not _names(msg, names):
        out.append(("message misses the key", f"wanted one of {sorted(names)}: {msg[:300]!r}"))
    return out


def _long_or_slow(ans: dict, long_ok: bool) -> list[tuple[str, str]]:
    if ans["status"] == "hung":
        return [("hang", f"no answer in {ans['timeout_s']} s, and none within a second of SIGINT")]
    if ans.get("late"):
        if long_ok:
            return []
        return [("slow", f"still running after {ans['timeout_s']} s on a short run")]
    return []


def library_violations(
    ans: dict, *, file, names, must_refuse, long_ok, tables=None
) -> list[tuple[str, str]]:
    """A library call: a valid result or one library error naming the file and a key."""
    s = ans["status"]
    if s == "crashed":
        return [("crash", f"the process died with {ans['returncode']}: {ans['stderr'][-300:]}")]
    if s in ("hung",) or ans.get("late"):
        return _long_or_slow(ans, long_ok)
    if s == "raised":
        if not ans["library"]:
            last = ans["traceback"].strip().splitlines()[-1]
            if ans["type"] == "ValueError" and ans["module"] == "builtins":
                # the right built-in, but not the library's class: a class of its own, so
                # that it is told apart from a TypeError or an OverflowError from deep inside
                v = [("plain ValueError", f"{last[:300]}")]
                return v + message_violations(ans["message"], file, names, tables)
            return [("foreign exception", f"{ans['module']}.{ans['type']}: {last}")]
        return message_violations(ans["message"], file, names, tables)
    if s == "ok":
        out = []
        if must_refuse:
            out.append(("accepted", f"ran as valid ({must_refuse})"))
        if ans.get("not_finite"):
            out.append(("silent divergence", f"not finite: {ans['not_finite']}"))
        return out
    return [("unknown answer", json.dumps(ans)[:300])]


def cli_violations(
    ans: dict, *, file, names, must_refuse, long_ok, out_dir: Path | None, tables=None
):
    """A command line run: exit 0, or exit 2 with one line on stderr naming the file and a
    key, nothing in the output folder."""
    s = ans["status"]
    if s == "crashed":
        return [("crash", f"the process died with {ans['returncode']}: {ans['stderr'][-300:]}")]
    if s == "hung" or ans.get("late"):
        v = _long_or_slow(ans, long_ok)
        return v + _written(out_dir)
    if s == "raised":  # outside the command: the harness's own error
        return [("foreign exception", f"{ans['module']}.{ans['type']}: {ans['message'][:300]}")]
    code, err = ans["exit_code"], ans.get("stderr", "")
    if ans.get("exception"):
        e = ans["exception"]
        last = e["traceback"].strip().splitlines()[-1]
        return [("foreign exception", f"{e['module']}.{e['type']} (exit {code}): {last}")]
    out = []
    if code == 0:
        if must_refuse:
            out.append(("accepted", f"exit 0 ({must_refuse})"))
        return out
    if code != 2:
        out.append(("exit code", f"exit {code}: {err[-300:]!r}"))
    lines = [ln for ln in err.splitlines() if ln.strip()]
    count = ans.get("stderr_lines", len(lines))
    if count != 1:
        out.append(("stderr", f"{count} lines on stderr: {err[:300]!r}"))
    msg = lines[0] if lines else ""
    out += [v for v in message_violations(msg, file, names, tables) if v[0] != "several lines"]
    return out + _written(out_dir)


def _written(out_dir: Path | None) -> list[tuple[str, str]]:
    if out_dir is None or not out_dir.exists():
        return []
    if out_dir.is_dir():
        files = sorted(p.name for p in out_dir.iterdir())
        return [("wrote files", f"{out_dir.name}/: {files}")] if files else []
    return [("wrote files", f"{out_dir} (a file)")]


def summary() -> list[str]:
    """Lines for the end of the session: cases per test, and per class of violation the count
    and the shortest case."""
    if not CASES:
        return []
    lines = ["hostile input: generated cases per test"]
    total = 0
    classes: dict[str, list[tuple[str, str, str]]] = defaultdict(list)
    for test, cases in sorted(CASES.items()):
        bad = sum(1 for _, v in cases if v)
        total += len(cases)
        lines.append(f"  {test}: {len(cases)} cases, {bad} broke the contract")
        for case, vs in cases:
            for cls, detail in vs:
                classes[cls].append((test, case, detail))
    lines.append(f"  total: {total} cases")
    for cls, items in sorted(classes.items(), key=lambda kv: -len(kv[1])):
        per_test = Counter(t for t, _, _ in items)
        lines.append(f"violation '{cls}': {len(items)} ({dict(per_test)})")
        seen = set()
        for test, case, detail in sorted(items, key=lambda x: len(x[1])):
            # one example per test and place (the mutation's kind and key, indices dropped)
            sig = (test, re.sub(r"\[\d+\]", "", case.split(" = ")[0]))
            if sig in seen:
                continue
            seen.add(sig)
            lines.append(f"    {test}: {case}  ->  {detail[:220]}")
            if len(seen) >= 12:
                break
    return lines


def write_report(path: str) -> None:
    data = {t: [{"case": c, "violations": v} for c, v in cases] for t, cases in CASES.items()}
    Path(path).write_text(json.dumps(data, indent=1))
