"""The FMECA chart file: its vocabulary, its format, and the parsing and validation of it.

The chart is data (a TOML file shipped as ``faultarm/models/fmeca.toml``): each failure mode
names the simulator's fault model that represents it (or says why it is not simulated) and the
residual expected to detect it. The fault models and their parameters are those of the
registry (:data:`faultarm.faults.FAULT_MODELS`).

Scales
------
severity S (1-10)
    10 uncontrolled motion or fall of a link without warning (harm to people possible);
    9 uncontrolled motion of a joint, bounded by limits, brakes or a stop; 8 loss of the task
    (the arm stops, possible sag); 7 one joint immobile (the task continues only after
    reconfiguration); 6 tool position error beyond the task tolerance, unnoticed by the
    controller; 5 tracking or position error within safety limits; 4 degraded performance
    (slower, more control effort); 3 minor, seen by maintenance only; 2 very minor; 1 none.
occurrence O (1-10)
    derived from the failure rate λ by :data:`OCCURRENCE_THRESHOLDS_FIT` (half-decade steps in
    FIT, 1 FIT = 1e-9 per hour): rank k covers ``thresholds[k-2] <= λ < thresholds[k-1]``, i.e.
    O = 1 below 1 FIT, 2 in [1, 3), 3 in [3, 10), 4 in [10, 30), 5 in [30, 100), 6 in [100, 300),
    7 in [300, 1000), 8 in [1000, 3000), 9 in [3000, 10000), 10 at 10,000 FIT (1e-5/h) and above.
    A chart file may replace the table (``occurrence_rank_thresholds_fit``, 9 ascending numbers).
detectability D (1-10)
    the analyst's prior judgement of how surely the planned diagnostics (the row's residual and
    the monitors it lists) detect the mode before its system effect: 1 almost certain, 10 no
    means of detection. The campaign measures the detection probability; D is not changed by it.
criticality
    the risk priority number RPN = S × O × D (1-1000). Charts render sorted by RPN, highest
    first.

File format
-----------
Top level: ``n_joints`` (int in 1..7, required; the embedded robot's joint count when ``robot``
names one), ``title``, ``robot``, ``description`` (strings, optional),
``occurrence_rank_thresholds_fit`` (optional), and ``[[rows]]``. Each row holds the fields of
:data:`REQUIRED_FIELDS` (``causes`` a non-empty list of strings); the rate as exactly one of
``rate_fit`` (FIT) or ``rate_per_hour`` (1/h); ``parameters`` (a table) when the fault model has
parameters, each value a number or a list of numbers (magnitudes, one campaign scenario each);
``reason`` when ``fault_model = "not_simulated"``. Per-joint components
(:data:`PER_JOINT_COMPONENTS`) take ``joints`` (a list, default all joints) or ``joint``; the
chart is expanded into one row per joint, and ``[rows.joint_overrides.N]`` replaces fields for
joint N. System components (:data:`SYSTEM_COMPONENTS`) have no joint.

Errors are :class:`FMECAError` naming the file, the row (its index in ``rows``, component and
failure mode, and the joint of a per-joint override) and the field.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from faultarm.errors import FMECAError
from faultarm.faults import FAULT_MODELS as _REGISTRY
from faultarm.robot import EMBEDDED, Robot
from faultarm.tomlfile import line_of, where

# ------------------------------------------------------------------------------- vocabulary

#: Fault models of the simulator and the names of their parameters (from the registry).
FAULT_PARAMETERS: dict[str, tuple[str, ...]] = {
    k: () if m.parameter is None else (m.parameter,) for k, m in _REGISTRY.items()
}

#: Units of the fault-model parameters ("1" is dimensionless), from the registry.
PARAMETER_UNITS: dict[str, str] = {
    m.parameter: m.unit for m in _REGISTRY.values() if m.parameter is not None
}

#: The ``fault_model`` value of a row that the simulator cannot represent.
NOT_SIMULATED = "not_simulated"

#: Residuals a row may name as the one expected to detect it.
RESIDUALS: tuple[str, ...] = ("luenberger", "momentum", "observer_bank", "none")

#: Components present once per joint.
PER_JOINT_COMPONENTS: tuple[str, ...] = (
    "encoder",
    "dc_motor",
    "servo_amplifier",
    "gearbox",
    "brake",
    "cabling",
    "connectors",
)

#: Components present once in the arm.
SYSTEM_COMPONENTS: tuple[str, ...] = ("controller", "power_supply")

COMPONENT_KINDS: tuple[str, ...] = PER_JOINT_COMPONENTS + SYSTEM_COMPONENTS

#: Upper bounds (FIT, exclusive) of occurrence ranks 1..9; rank 10 at and above the last one.
OCCURRENCE_THRESHOLDS_FIT: tuple[float, ...] = (1, 3, 10, 30, 100, 300, 1000, 3000, 10000)

#: Fields every row must give (the rate is checked separately: ``rate_fit`` or ``rate_per_hour``).
REQUIRED_FIELDS: tuple[str, ...] = (
    "id",
    "component",
    "failure_mode",
    "causes",
    "local_effect",
    "system_effect",
    "severity",
    "rate_source",
    "detectability",
    "dangerous",
    "design_adaptation",
    "fault_model",
    "residual",
)

OPTIONAL_FIELDS: tuple[str, ...] = (
    "rate_fit",
    "rate_per_hour",
    "parameters",
    "reason",
    "joints",
    "joint",
    "joint_overrides",
    "assumed_detection",
    "assumed_detection_basis",
    "notes",
)

_NOT_OVERRIDABLE = ("id", "component", "joints", "joint", "joint_overrides")

_TOP_LEVEL = ("title", "robot", "description", "n_joints", "occurrence_rank_thresholds_fit", "rows")

#: Measured columns a campaign record brings, in chart order.
MEASURED_COLUMNS: tuple[str, ...] = (
    "detection_probability",
    "false_alarm_rate_per_h",
    "delay_median_s",
    "delay_p95_s",
    "isolation_accuracy",
)


# ------------------------------------------------------------------------------- parsing


#: Most joints of a chart: the core simulates serial chains of 1 to 7 revolute joints.
MAX_JOINTS = 7


def _embedded_joints(name: Any) -> int | None:
    """The joint count of the embedded robot ``name`` (``"paper5"``), None for any other name
    (a chart's ``robot`` may be a free label)."""
    if not isinstance(name, str) or name not in EMBEDDED:
        return None
    return Robot.load(name).n


def _got(v: Any) -> str:
    r = " ".join(repr(v).split())
    return r if len(r) <= 60 else r[:57] + "..."


def is_num(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _at(source: str, text: str, key: str, table: str | None = None, index: int = 0) -> str:
    """``source: line N`` of ``key`` (in ``table``'s ``index``-th occurrence), or ``source``."""
    return where(source, line_of(text, key, table, index) if text else None)


def parse_chart(data: Mapping[str, Any], source: str, text: str = "") -> dict[str, Any]:
    """Validate a chart given as the structure of a chart file (``text``: the file's text, for
    the line of each error).

    Returns the header (``title``, ``robot``, ``description``, ``n_joints``,
    ``occurrence_thresholds_fit``) and ``rows``: one dict of :class:`~faultarm.fmeca.FMECARow`
    fields per row and joint (all but ``occurrence``), in file order, joints ascending.
    Raises :class:`FMECAError` on the first problem found.
    """
    if not isinstance(data, Mapping):
        raise FMECAError(f"{source}: a chart is a table of keys, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_TOP_LEVEL))
    if unknown:
        raise FMECAError(
            f"{_at(source, text, str(unknown[0]))}: unknown top-level key(s) {unknown}; "
            f"allowed: {', '.join(_TOP_LEVEL)}"
        )
    n = data.get("n_joints")
    if not (isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= MAX_JOINTS):
        raise FMECAError(
            f"{_at(source, text, 'n_joints')}: n_joints: required, an integer in "
            f"1..{MAX_JOINTS} (a serial chain of the core), got {_got(n)}"
        )
    for k in ("title", "robot", "description"):
        if k in data and not isinstance(data[k], str):
            raise FMECAError(f"{_at(source, text, k)}: {k}: expected a string, got {_got(data[k])}")
    robot_n = _embedded_joints(data.get("robot", ""))
    if robot_n is not None and n != robot_n:
        raise FMECAError(
            f"{_at(source, text, 'n_joints')}: n_joints: {n}, but the robot "
            f"{data['robot']!r} has {robot_n} joints"
        )
    thr = data.get("occurrence_rank_thresholds_fit", OCCURRENCE_THRESHOLDS_FIT)
    if (
        not isinstance(thr, (list, tuple))
        or len(thr) != 9
        or not all(is_num(t) and t > 0 and math.isfinite(t) for t in thr)
        or any(b <= a for a, b in zip(thr, thr[1:], strict=False))
    ):
        raise FMECAError(
            f"{_at(source, text, 'occurrence_rank_thresholds_fit')}: "
            "occurrence_rank_thresholds_fit: expected 9 positive, strictly "
            f"ascending numbers (FIT), got {thr!r}"
        )
    thr = tuple(float(t) for t in thr)
    entries = data.get("rows")
    if not isinstance(entries, list) or not entries:
        raise FMECAError(
            f"{_at(source, text, 'rows')}: rows: required, a non-empty array of tables ([[rows]])"
        )
    rows: list[dict[str, Any]] = []
    ids: dict[str, int] = {}
    for i, entry in enumerate(entries):
        expanded = _parse_entry(entry, i, n, source, text)
        rid = expanded[0]["id"]
        if rid in ids:
            raise FMECAError(
                f"{_at(source, text, 'id', 'rows', i)}: rows[{i}] ({_label(entry)}): id: "
                f"{rid!r} already used by rows[{ids[rid]}]"
            )
        ids[rid] = i
        rows.extend(expanded)
    return {
        "rows": rows,
        "title": data.get("title", "FMECA"),
        "robot": data.get("robot", ""),
        "description": data.get("description", ""),
        "n_joints": n,
        "occurrence_thresholds_fit": thr,
    }


def _label(entry: Any) -> str:
    if not isinstance(entry, Mapping):
        return "?"
    return f"{entry.get('component', '?')} / {entry.get('failure_mode', '?')}"


def _parse_entry(
    entry: Any, i: int, n_joints: int, source: str, text: str = ""
) -> list[dict[str, Any]]:
    row = f"rows[{i}] ({_label(entry)})"

    def fail(fld: str, msg: str) -> FMECAError:
        head, _, rest = fld.partition(".")
        if head == "joint_overrides" and rest:
            j, _, sub = rest.partition(".")
            at = _at(source, text, sub or "", f"rows.joint_overrides.{j}", i)
        else:
            at = _at(source, text, head, "rows", i)
        return FMECAError(f"{at}: {row}: {fld}: {msg}")

    if not isinstance(entry, Mapping):
        raise FMECAError(
            f"{_at(source, text, '', 'rows', i)}: {row}: a row is a table, got {type(entry).__name__}"
        )
    unknown = sorted(set(entry) - set(REQUIRED_FIELDS) - set(OPTIONAL_FIELDS))
    if unknown:
        raise fail(
            unknown[0], f"unknown field (known: {', '.join(REQUIRED_FIELDS + OPTIONAL_FIELDS)})"
        )
    for k in ("id", "component"):
        if k not in entry:
            raise fail(k, "required field missing")
    rid = entry["id"]
    if not isinstance(rid, str) or not rid or any(c.isspace() or c == "@" for c in rid):
        raise fail("id", f"expected a non-empty string without spaces or '@', got {rid!r}")
    comp = entry["component"]
    if comp not in COMPONENT_KINDS:
        raise fail("component", f"unknown component {comp!r}; known: {', '.join(COMPONENT_KINDS)}")

    # joints
    if comp in SYSTEM_COMPONENTS:
        for k in ("joints", "joint", "joint_overrides"):
            if k in entry:
                raise fail(k, f"{comp} is a system component and has no joint")
        joints: list[int | None] = [None]
    else:
        if "joints" in entry and "joint" in entry:
            raise fail("joints", "give either joints or joint, not both")
        if "joint" in entry:
            js = [entry["joint"]]
            fname = "joint"
        else:
            js = entry.get("joints", list(range(1, n_joints + 1)))
            fname = "joints"
        if not isinstance(js, list) or not js:
            raise fail(fname, f"expected a non-empty list of joint numbers, got {js!r}")
        for j in js:
            if not (isinstance(j, int) and not isinstance(j, bool) and 1 <= j <= n_joints):
                raise fail(fname, f"joint {j!r} is not an integer in 1..{n_joints}")
        if len(set(js)) != len(js):
            raise fail(fname, f"repeated joint in {js}")
        joints = sorted(js)

    overrides_raw = entry.get("joint_overrides", {})
    if not isinstance(overrides_raw, Mapping):
        raise fail("joint_overrides", "expected a table keyed by joint number")
    overrides: dict[int, Mapping[str, Any]] = {}
    for k, v in overrides_raw.items():
        try:
            j = int(k)
        except (TypeError, ValueError):
            raise fail("joint_overrides", f"key {k!r} is not a joint number") from None
        if j not in joints:
            raise fail("joint_overrides", f"joint {j} is not among the row's joints {joints}")
        if not isinstance(v, Mapping):
            raise fail(f"joint_overrides.{k}", "expected a table of fields")
        bad = sorted(set(v) & set(_NOT_OVERRIDABLE)) + sorted(
            set(v) - set(REQUIRED_FIELDS) - set(OPTIONAL_FIELDS)
        )
        if bad:
            raise fail(f"joint_overrides.{k}.{bad[0]}", "cannot be overridden per joint")
        overrides[j] = v

    rows = []
    for j in joints:
        merged = dict(entry)
        if j in overrides:
            ov = overrides[j]
            if "rate_fit" in ov or "rate_per_hour" in ov:
                merged.pop("rate_fit", None)
                merged.pop("rate_per_hour", None)
            merged.update(ov)
            jrow = f"{row}, joint {j} (joint_overrides.{j})"
        else:
            ov, jrow = {}, row

        def locate(fld: str, j=j, ov=ov) -> str:
            head = fld.split(".")[0]
            if head in ov:
                return _at(source, text, head, f"rows.joint_overrides.{j}", i)
            return _at(source, text, head, "rows", i)

        rows.append(_build_row(merged, i, j, jrow, locate))
    return rows


def _build_row(
    d: Mapping[str, Any], i: int, joint: int | None, where: str, locate=None
) -> dict[str, Any]:
    def fail(fld: str, msg: str) -> FMECAError:
        at = locate(fld) if locate is not None else ""
        return FMECAError(f"{at}: {where}: {fld}: {msg}" if at else f"{where}: {fld}: {msg}")

    for k in REQUIRED_FIELDS:
        if k not in d:
            raise fail(k, "required field missing")

    def text(k: str) -> str:
        v = d[k]
        if not isinstance(v, str) or not v.strip():
            raise fail(k, f"expected a non-empty string, got {v!r}")
        return v.strip()

    def rank(k: str) -> int:
        v = d[k]
        if not (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 10):
            raise fail(k, f"expected an integer in 1..10, got {v!r}")
        return v

    causes_raw = d["causes"]
    if (
        not isinstance(causes_raw, list)
        or not causes_raw
        or not all(isinstance(c, str) and c.strip() for c in causes_raw)
    ):
        # a string is refused too: "home" is not a list of causes
        raise fail("causes", f"expected a non-empty list of strings, got {_got(d['causes'])}")
    causes = tuple(c.strip() for c in causes_raw)

    # failure rate
    has_fit, has_h = "rate_fit" in d, "rate_per_hour" in d
    if has_fit == has_h:
        raise fail(
            "rate_fit",
            "give exactly one of rate_fit (FIT) or rate_per_hour (1/h)"
            + (" (both given)" if has_fit else " (required field missing)"),
        )
    rk = "rate_fit" if has_fit else "rate_per_hour"
    rv = d[rk]
    if not (is_num(rv) and math.isfinite(rv) and rv > 0):
        raise fail(rk, f"expected a positive finite number, got {rv!r}")
    # per hour -> FIT rounded to 12 significant digits, so 3e-7 /h is exactly 300 FIT
    rate_fit = float(rv) if has_fit else float(f"{rv * 1e9:.12g}")

    dangerous = d["dangerous"]
    if not isinstance(dangerous, bool):
        raise fail("dangerous", f"expected true or false, got {dangerous!r}")

    residual = d["residual"]
    if residual not in RESIDUALS:
        raise fail("residual", f"unknown residual {residual!r}; known: {', '.join(RESIDUALS)}")

    fm = d["fault_model"]
    if fm != NOT_SIMULATED and fm not in FAULT_PARAMETERS:
        raise fail(
            "fault_model",
            f"unknown fault model {fm!r}; known: {', '.join(FAULT_PARAMETERS)}, or {NOT_SIMULATED!r}",
        )
    params_raw = d.get("parameters", {})
    if not isinstance(params_raw, Mapping):
        raise fail("parameters", f"expected a table, got {params_raw!r}")
    reason = d.get("reason")
    params: dict[str, tuple[float, ...]] = {}
    if fm == NOT_SIMULATED:
        if params_raw:
            raise fail("parameters", "a not_simulated row takes no parameters")
        if not isinstance(reason, str) or not reason.strip():
            raise fail("reason", "required for a not_simulated row: say why it is not simulated")
        reason = reason.strip()
    else:
        if reason is not None:
            raise fail("reason", f"only a not_simulated row has a reason (fault model {fm!r})")
        if joint is None:
            raise fail(
                "fault_model",
                "a system component (no joint) cannot be simulated; use not_simulated",
            )
        names = FAULT_PARAMETERS[fm]
        if set(params_raw) != set(names):
            raise fail(
                "parameters",
                f"fault model {fm!r} takes {list(names) or 'no parameters'}, got {sorted(params_raw)}",
            )
        for name in names:
            params[name] = _check_parameter(fm, name, params_raw[name], fail)

    ad = d.get("assumed_detection")
    basis = d.get("assumed_detection_basis")
    if ad is not None or basis is not None:
        if fm != NOT_SIMULATED:
            raise fail(
                "assumed_detection",
                "only for not_simulated rows; a simulated row's detection is measured",
            )
        if not (is_num(ad) and 0.0 <= ad <= 1.0):
            raise fail("assumed_detection", f"expected a probability in [0, 1], got {ad!r}")
        if not isinstance(basis, str) or not basis.strip():
            raise fail(
                "assumed_detection_basis", "required with assumed_detection: state its basis"
            )
        ad, basis = float(ad), basis.strip()

    notes = d.get("notes")
    if notes is not None and not isinstance(notes, str):
        raise fail("notes", f"expected a string, got {notes!r}")

    return dict(
        id=d["id"],
        component=d["component"],
        joint=joint,
        failure_mode=text("failure_mode"),
        causes=causes,
        local_effect=text("local_effect"),
        system_effect=text("system_effect"),
        severity=rank("severity"),
        rate_fit=rate_fit,
        rate_source=text("rate_source"),
        detectability=rank("detectability"),
        dangerous=dangerous,
        design_adaptation=text("design_adaptation"),
        fault_model=fm,
        parameters=params,
        reason=reason,
        residual=residual,
        assumed_detection=ad,
        assumed_detection_basis=basis,
        notes=notes.strip() if isinstance(notes, str) else None,
        index=i,
    )


def _check_parameter(fm: str, name: str, raw: Any, fail) -> tuple[float, ...]:
    vals = raw if isinstance(raw, list) else [raw]
    fld = f"parameters.{name}"
    if not vals:
        raise fail(fld, "expected a number or a non-empty list of numbers")
    out = []
    for v in vals:
        if not (is_num(v) and math.isfinite(v)):
            raise fail(fld, f"expected finite numbers ({PARAMETER_UNITS[name]}), got {v!r}")
        v = float(v)
        model = _REGISTRY[fm]  # the range and the no-fault value of the model's parameter
        lo, hi = model.bounds
        if not lo <= v <= hi:
            raise fail(fld, f"{name} must be in [{lo:g}, {hi:g}] ({model.unit}), got {v!r}")
        if v == model.identity:
            raise fail(fld, f"{fm} with {name} = {v:g} is no fault")
        out.append(v)
    if len(set(out)) != len(out):
        raise fail(fld, f"repeated magnitude in {out}")
    return tuple(out)
