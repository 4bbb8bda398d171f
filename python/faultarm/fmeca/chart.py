"""FMECA chart of the arm, linked to the simulator's fault models, with measured diagnostic coverage.

Section 2.2 of the paper asks for a Failure Mode, Effects and Criticality Analysis (FMECA) of the
arm: failure modes, causes, effects and recommended design adaptations, as a chart. Here the chart
is data (a TOML file shipped as ``faultarm/models/fmeca.toml``): each failure mode names the
simulator's fault model that represents it (or says why it is not simulated) and the residual
expected to detect it, so a campaign can measure whether it does.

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

Diagnostic coverage
-------------------
DC = λ_dd / λ_d (ISO 13849-1): λ_d is the sum of the failure rates of the rows marked
``dangerous``; λ_dd the sum over those rows of rate × detection probability. A simulated row uses
its measured ``detection_probability`` (:meth:`FMECAChart.with_measurements`); until it has one it
counts as undetected and is listed in :attr:`DiagnosticCoverage.unmeasured`. A not-simulated row
counts as undetected unless it carries ``assumed_detection`` (a probability in [0, 1]) with an
``assumed_detection_basis`` text stating where the credit comes from (for example a hardware
watchdog credited after ISO 13849-1 Annex E); such credits are listed in
:attr:`DiagnosticCoverage.assumed` and can be switched off with ``include_assumed=False``.
Bands: none below 60 %, low 60-90 %, medium 90-99 %, high at 99 % and above.

File format
-----------
Top level: ``n_joints`` (int, required), ``title``, ``robot``, ``description`` (strings,
optional), ``occurrence_rank_thresholds_fit`` (optional), and ``[[rows]]``. Each row holds the
fields of :data:`REQUIRED_FIELDS`; the rate as exactly one of ``rate_fit`` (FIT) or
``rate_per_hour`` (1/h); ``parameters`` (a table) when the fault model has parameters, each
value a number or a list of numbers (magnitudes, one campaign scenario each); ``reason`` when
``fault_model = "not_simulated"``. Per-joint components (:data:`PER_JOINT_COMPONENTS`) take
``joints`` (a list, default all joints) or ``joint``; the chart is expanded into one row per
joint, and ``[rows.joint_overrides.N]`` replaces fields for joint N. System components
(:data:`SYSTEM_COMPONENTS`) have no joint.
"""

from __future__ import annotations

import csv
import html
import importlib.resources
import io
import itertools
import json
import math
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

# ------------------------------------------------------------------------------- vocabulary

#: Fault models of the simulator and the names of their parameters.
FAULT_MODELS: dict[str, tuple[str, ...]] = {
    "sensor_offset": ("offset",),
    "sensor_drift": ("rate",),
    "sensor_stuck": (),
    "actuator_torque": ("torque",),
    "amplifier_saturation": ("voltage",),
    "actuator_effectiveness": ("factor",),
    "joint_locked": (),
}

#: Units of the fault-model parameters ("1" is dimensionless).
PARAMETER_UNITS: dict[str, str] = {
    "offset": "rad",
    "rate": "rad/s",
    "torque": "N m",
    "voltage": "V",
    "factor": "1",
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

#: Diagnostic-coverage bands of ISO 13849-1: (lower bound, name), highest first.
DC_BANDS: tuple[tuple[float, str], ...] = ((0.99, "high"), (0.90, "medium"), (0.60, "low"))

_DC_TOL = 1e-12  # a DC that equals a band edge up to rounding belongs to the upper band


class FMECAError(ValueError):
    """An FMECA chart or a set of campaign records is invalid.

    The message names the file, the row (its index in ``rows`` and its component / failure mode,
    and the joint when a per-joint override is involved) and the field.
    """


# ------------------------------------------------------------------------------- rows


@dataclass(frozen=True)
class Measurement:
    """Campaign results attached to one chart row (means over the matching records).

    Attributes
    ----------
    detection_probability : float
        Share of faulty runs in which the fault was detected (0..1).
    false_alarm_rate_per_h : float
        False alarms per hour of fault-free operation (1/h).
    delay_median_s, delay_p95_s : float
        Median and 95th percentile of the detection delay (s), means of the per-record values
        (NaN when no record has one, e.g. nothing was detected).
    isolation_accuracy : float
        Share of detections isolated to the right joint and fault class (0..1).
    n_records : int
        Number of campaign records averaged (one per magnitude, typically).
    """

    detection_probability: float
    false_alarm_rate_per_h: float
    delay_median_s: float
    delay_p95_s: float
    isolation_accuracy: float
    n_records: int


@dataclass(frozen=True)
class FMECARow:
    """One failure mode of one component (of one joint, for per-joint components).

    Attributes
    ----------
    id : str
        Identifier of the failure mode in the chart file (shared by the joints it expands to).
    component : str
        Component kind, one of :data:`COMPONENT_KINDS`.
    joint : int or None
        Joint (1-based) for per-joint components, None for the controller and power supply.
    failure_mode, local_effect, system_effect, design_adaptation : str
        The FMECA columns; ``design_adaptation`` is the recommended design adaptation.
    causes : tuple of str
        Causes of the failure mode.
    severity : int
        S, 1-10 (see the module docstring).
    rate_fit : float
        Failure rate λ (FIT, failures per 1e9 h); :attr:`rate_per_hour` gives 1/h.
    rate_source : str
        Where the rate comes from, or the assumption behind it.
    occurrence : int
        O, 1-10, derived from ``rate_fit`` by the chart's occurrence table.
    detectability : int
        D, 1-10 (1 almost certain detection, 10 none).
    dangerous : bool
        Whether the failure mode is dangerous (counts in λ_d of the diagnostic coverage).
    fault_model : str
        A key of :data:`FAULT_MODELS`, or ``"not_simulated"``.
    parameters : dict of str to tuple of float
        Magnitudes of each fault-model parameter (units in :data:`PARAMETER_UNITS`); several
        magnitudes mean several campaign scenarios.
    reason : str or None
        Why the row is not simulated (``fault_model == "not_simulated"`` only).
    residual : str
        The residual expected to detect the mode, one of :data:`RESIDUALS`.
    assumed_detection : float or None
        Detection probability credited to a not-simulated row (0..1), with
        ``assumed_detection_basis`` saying why.
    notes : str or None
        Free text.
    measured : Measurement or None
        Campaign results, set by :meth:`FMECAChart.with_measurements`.
    index : int
        Position of the row's entry in the file's ``rows`` (0-based).
    """

    id: str
    component: str
    joint: int | None
    failure_mode: str
    causes: tuple[str, ...]
    local_effect: str
    system_effect: str
    severity: int
    rate_fit: float
    rate_source: str
    occurrence: int
    detectability: int
    dangerous: bool
    design_adaptation: str
    fault_model: str
    parameters: dict[str, tuple[float, ...]]
    reason: str | None
    residual: str
    assumed_detection: float | None = None
    assumed_detection_basis: str | None = None
    notes: str | None = None
    measured: Measurement | None = None
    index: int = 0

    @property
    def key(self) -> str:
        """Unique key of the row in the chart: ``id`` plus ``@J<joint>`` for per-joint rows."""
        return self.id if self.joint is None else f"{self.id}@J{self.joint}"

    @property
    def rate_per_hour(self) -> float:
        """Failure rate λ (1/h), rounded to 12 significant digits (100 FIT is exactly 1e-7)."""
        return float(f"{self.rate_fit * 1e-9:.12g}")

    @property
    def rpn(self) -> int:
        """Risk priority number S × O × D (1-1000), the chart's criticality."""
        return self.severity * self.occurrence * self.detectability

    @property
    def simulated(self) -> bool:
        """Whether a fault model of the simulator represents this row."""
        return self.fault_model != NOT_SIMULATED

    def scenarios(self) -> list[dict[str, Any]]:
        """Campaign scenarios of this row: one dict per combination of parameter magnitudes.

        Returns
        -------
        list of dict
            ``{"fault_model": str, "joint": int, "parameters": {name: float}}``; empty for a
            row that is not simulated.
        """
        if not self.simulated or self.joint is None:
            return []
        names = FAULT_MODELS[self.fault_model]
        combos = itertools.product(*(self.parameters[n] for n in names))
        return [
            {
                "fault_model": self.fault_model,
                "joint": self.joint,
                "parameters": dict(zip(names, c, strict=True)),
            }
            for c in combos
        ]


# ------------------------------------------------------------------------------- coverage


def dc_band(dc: float) -> str:
    """ISO 13849-1 band of a diagnostic coverage ``dc`` (a fraction, 0..1).

    Returns ``"none"`` below 0.60, ``"low"`` in [0.60, 0.90), ``"medium"`` in [0.90, 0.99),
    ``"high"`` at 0.99 and above, and ``"n/a"`` for NaN (no dangerous failure rate).
    """
    if math.isnan(dc):
        return "n/a"
    for lower, name in DC_BANDS:
        if dc >= lower - _DC_TOL:
            return name
    return "none"


@dataclass(frozen=True)
class DiagnosticCoverage:
    """Diagnostic coverage DC = λ_dd / λ_d of a chart, overall and per joint.

    Attributes
    ----------
    overall : float
        DC of all dangerous rows (fraction, 0..1; NaN when λ_d = 0).
    band : str
        ISO 13849-1 band of ``overall`` (see :func:`dc_band`).
    lambda_d_per_h, lambda_dd_per_h : float
        Dangerous and detected-dangerous failure rates of the whole chart (1/h).
    per_joint : dict of int to float
        DC of the dangerous rows of each joint (1-based keys; rows of the controller and power
        supply have no joint and count only in ``overall`` and ``system``).
    per_joint_band : dict of int to str
        Band of each ``per_joint`` value.
    system : float
        DC of the dangerous rows without a joint (controller, power supply).
    ceiling : float
        The overall DC if every dangerous simulated row were detected with probability 1: the
        most the residuals can earn, capped by the not-simulated rows.
    unmeasured : tuple of str
        Keys of dangerous simulated rows without a measured detection probability (counted as
        undetected).
    assumed : tuple of str
        Keys of dangerous not-simulated rows credited with their ``assumed_detection``.
    include_assumed : bool
        Whether ``assumed_detection`` credits were counted.
    """

    overall: float
    band: str
    lambda_d_per_h: float
    lambda_dd_per_h: float
    per_joint: dict[int, float]
    per_joint_band: dict[int, str]
    system: float
    ceiling: float = math.nan
    unmeasured: tuple[str, ...] = ()
    assumed: tuple[str, ...] = ()
    include_assumed: bool = True

    def __str__(self) -> str:
        joints = ", ".join(
            f"J{j} {_pct(v)} ({self.per_joint_band[j]})" for j, v in self.per_joint.items()
        )
        return (
            f"DC = {_pct(self.overall)} ({self.band}); λ_d = {self.lambda_d_per_h:.3g} /h, "
            f"λ_dd = {self.lambda_dd_per_h:.3g} /h; per joint: {joints}; "
            f"system: {_pct(self.system)}; ceiling: {_pct(self.ceiling)}"
        )


def _pct(x: float) -> str:
    return "n/a" if math.isnan(x) else f"{100 * x:.1f} %"


def _ratio(num: float, den: float) -> float:
    return num / den if den > 0 else math.nan


# ------------------------------------------------------------------------------- chart


class FMECAChart:
    """An FMECA chart: rows expanded per joint, validated, optionally with measurements.

    Build one with :func:`load_fmeca`, :meth:`from_toml` or :meth:`from_dict`.

    Attributes
    ----------
    rows : tuple of FMECARow
        The rows in file order (per-joint entries expanded, joints ascending).
    source : str
        File name or label used in error messages.
    title, robot, description : str
        Header of the chart file.
    n_joints : int
        Number of joints of the arm.
    occurrence_thresholds_fit : tuple of float
        The occurrence-rank table in use (FIT).
    unmatched_records : tuple of dict
        Campaign records that matched no row in the last :meth:`with_measurements`.
    """

    def __init__(
        self,
        rows: Iterable[FMECARow],
        *,
        source: str = "<chart>",
        title: str = "FMECA",
        robot: str = "",
        description: str = "",
        n_joints: int = 0,
        occurrence_thresholds_fit: tuple[float, ...] = OCCURRENCE_THRESHOLDS_FIT,
        unmatched_records: tuple[dict[str, Any], ...] = (),
    ):
        self.rows: tuple[FMECARow, ...] = tuple(rows)
        self.source = source
        self.title = title
        self.robot = robot
        self.description = description
        self.n_joints = n_joints
        self.occurrence_thresholds_fit = tuple(occurrence_thresholds_fit)
        self.unmatched_records = tuple(unmatched_records)

    def _replace_rows(self, rows: Iterable[FMECARow], **kw: Any) -> FMECAChart:
        return FMECAChart(
            rows,
            source=self.source,
            title=self.title,
            robot=self.robot,
            description=self.description,
            n_joints=self.n_joints,
            occurrence_thresholds_fit=self.occurrence_thresholds_fit,
            **kw,
        )

    # ------------------------------------------------------------ construction
    @classmethod
    def from_toml(cls, text: str, source: str = "<toml>") -> FMECAChart:
        """Parse and validate a chart from TOML text.

        Raises
        ------
        FMECAError
            On a TOML syntax error (with its line and column) or any invalid field.
        """
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise FMECAError(f"{source}: not valid TOML: {e}") from None
        return cls.from_dict(data, source)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<dict>") -> FMECAChart:
        """Validate a chart given as the structure of a chart file (a dict).

        Raises
        ------
        FMECAError
            Naming ``source``, the row and the field of the first problem found.
        """
        return _parse_chart(data, source)

    # ------------------------------------------------------------ access
    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __repr__(self) -> str:
        n_meas = sum(r.measured is not None for r in self.rows)
        return f"FMECAChart({self.source!r}, rows={len(self.rows)}, measured={n_meas})"

    def row(self, key: str) -> FMECARow:
        """The row with :attr:`FMECARow.key` ``key`` (e.g. ``"amplifier-saturation@J3"``)."""
        for r in self.rows:
            if r.key == key:
                return r
        raise KeyError(key)

    def sorted_rows(self) -> list[FMECARow]:
        """Rows by criticality: RPN descending, then severity, rate, file order, joint."""
        return sorted(
            self.rows,
            key=lambda r: (-r.rpn, -r.severity, -r.rate_fit, r.index, r.joint or 0),
        )

    @property
    def has_measurements(self) -> bool:
        """Whether any row carries campaign results."""
        return any(r.measured is not None for r in self.rows)

    # ------------------------------------------------------------ campaign link
    def simulated_scenarios(self) -> list[dict[str, Any]]:
        """The campaign scenarios the chart asks for, one per distinct fault and magnitude.

        Returns
        -------
        list of dict
            ``{"fault_model": str, "joint": int (1-based), "parameters": {name: float}}``
            (parameter units in :data:`PARAMETER_UNITS`), in file order, duplicates removed
            (several failure modes can share one simulated fault, e.g. every open motor
            circuit is ``actuator_effectiveness`` with ``factor = 0``).
        """
        seen: set[tuple] = set()
        out: list[dict[str, Any]] = []
        for r in self.rows:
            for s in r.scenarios():
                k = (s["fault_model"], s["joint"], tuple(sorted(s["parameters"].items())))
                if k not in seen:
                    seen.add(k)
                    out.append(s)
        return out

    def with_measurements(self, records: Any) -> FMECAChart:
        """A new chart whose simulated rows carry the campaign's measured results.

        Parameters
        ----------
        records : list of dict, or pandas.DataFrame
            One record per campaign cell, with keys ``fault_model``, ``joint`` (1-based),
            ``detection_probability`` (0..1), and optionally ``false_alarm_rate_per_h`` (1/h),
            ``delay_median_s``, ``delay_p95_s`` (s), ``isolation_accuracy`` (0..1) (NaN when
            absent). A record may name its magnitude, either as ``parameters`` (a dict) or as
            a top-level key named like the fault model's parameter (``offset``, ``factor``,
            ...; NaN or None means not given).

        Returns
        -------
        FMECAChart
            A copy whose simulated rows get a :class:`Measurement`: the mean, column by column
            (NaN values skipped), of the records with the row's fault model and joint and, when
            a record names a magnitude, one of the row's magnitudes. A record without
            magnitude matches every row of its fault model and joint. Earlier measurements are
            replaced; rows without a matching record get none. Records that match no row are
            kept in :attr:`unmatched_records`.

        Raises
        ------
        FMECAError
            When a record misses a required key or holds an out-of-range value.
        """
        recs = _normalize_records(records)
        matched = [False] * len(recs)
        rows = []
        for r in self.rows:
            hits = []
            if r.simulated and r.joint is not None:
                for i, rec in enumerate(recs):
                    if _record_matches(rec, r):
                        hits.append(rec)
                        matched[i] = True
            rows.append(replace(r, measured=_mean_measurement(hits) if hits else None))
        unmatched = tuple(rec["_raw"] for rec, m in zip(recs, matched, strict=True) if not m)
        return self._replace_rows(rows, unmatched_records=unmatched)

    def diagnostic_coverage(self, include_assumed: bool = True) -> DiagnosticCoverage:
        """Diagnostic coverage DC = λ_dd / λ_d (ISO 13849-1), overall and per joint.

        Parameters
        ----------
        include_assumed : bool
            Count the ``assumed_detection`` of not-simulated rows (default). With False those
            rows count as undetected, which gives the coverage the residuals earn alone.

        Returns
        -------
        DiagnosticCoverage
            λ_d = Σ λ of dangerous rows; λ_dd = Σ λ × p over them, p being the measured
            detection probability of a simulated row (0 without measurement), the assumed
            detection of a not-simulated row (0 without one or with ``include_assumed=False``).
        """
        tot_d = tot_dd = sys_d = sys_dd = tot_best = 0.0
        per_d = {j: 0.0 for j in self._joints()}
        per_dd = {j: 0.0 for j in self._joints()}
        unmeasured: list[str] = []
        assumed: list[str] = []
        for r in self.rows:
            if not r.dangerous:
                continue
            if r.simulated:
                m = r.measured
                if m is None or math.isnan(m.detection_probability):
                    p = 0.0
                    unmeasured.append(r.key)
                else:
                    p = m.detection_probability
            elif include_assumed and r.assumed_detection is not None:
                p = r.assumed_detection
                assumed.append(r.key)
            else:
                p = 0.0
            lam = r.rate_fit
            tot_d += lam
            tot_dd += lam * p
            tot_best += lam * (1.0 if r.simulated else p)
            if r.joint is None:
                sys_d += lam
                sys_dd += lam * p
            else:
                per_d[r.joint] = per_d.get(r.joint, 0.0) + lam
                per_dd[r.joint] = per_dd.get(r.joint, 0.0) + lam * p
        overall = _ratio(tot_dd, tot_d)
        per_joint = {j: _ratio(per_dd[j], per_d[j]) for j in sorted(per_d)}
        return DiagnosticCoverage(
            overall=overall,
            band=dc_band(overall),
            lambda_d_per_h=tot_d * 1e-9,
            lambda_dd_per_h=tot_dd * 1e-9,
            per_joint=per_joint,
            per_joint_band={j: dc_band(v) for j, v in per_joint.items()},
            system=_ratio(sys_dd, sys_d),
            ceiling=_ratio(tot_best, tot_d),
            unmeasured=tuple(unmeasured),
            assumed=tuple(assumed),
            include_assumed=include_assumed,
        )

    def _joints(self) -> list[int]:
        js = {r.joint for r in self.rows if r.joint is not None}
        return sorted(js | set(range(1, self.n_joints + 1)))

    # ------------------------------------------------------------ outputs
    def to_records(self) -> list[dict[str, Any]]:
        """The chart as a list of flat dicts, sorted by RPN (the columns of :meth:`to_csv`).

        ``parameters`` stays a dict of tuples; ``causes`` a tuple; missing values are None.
        """
        out = []
        for r in self.sorted_rows():
            m = r.measured
            d: dict[str, Any] = {
                "key": r.key,
                "id": r.id,
                "joint": r.joint,
                "component": r.component,
                "failure_mode": r.failure_mode,
                "causes": r.causes,
                "local_effect": r.local_effect,
                "system_effect": r.system_effect,
                "severity": r.severity,
                "rate_fit": r.rate_fit,
                "rate_per_hour": r.rate_per_hour,
                "rate_source": r.rate_source,
                "occurrence": r.occurrence,
                "detectability": r.detectability,
                "rpn": r.rpn,
                "dangerous": r.dangerous,
                "design_adaptation": r.design_adaptation,
                "fault_model": r.fault_model,
                "parameters": r.parameters,
                "reason": r.reason,
                "residual": r.residual,
                "assumed_detection": r.assumed_detection,
                "assumed_detection_basis": r.assumed_detection_basis,
            }
            for c in MEASURED_COLUMNS:
                d[c] = None if m is None else getattr(m, c)
            d["n_records"] = None if m is None else m.n_records
            d["notes"] = r.notes
            out.append(d)
        return out

    def to_dataframe(self):
        """The chart as a pandas DataFrame, sorted by RPN (needs the optional ``pandas``)."""
        import pandas as pd

        return pd.DataFrame(self.to_records())

    def to_csv(self, path: str | Path | None = None) -> str | None:
        """The chart as CSV, sorted by RPN descending.

        Columns are those of :meth:`to_records`; ``causes`` joined by ``"; "``, ``parameters``
        as JSON (units in :data:`PARAMETER_UNITS`), empty cells for missing values, rates in
        FIT and 1/h.

        Parameters
        ----------
        path : str or Path, optional
            File to write. Without it the CSV text is returned.

        Returns
        -------
        str or None
            The CSV text when ``path`` is None, else None.
        """
        recs = self.to_records()
        header = list(recs[0]) if recs else ["key"]
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(header)
        for d in recs:
            w.writerow([_csv_cell(k, d[k]) for k in header])
        text = buf.getvalue()
        if path is None:
            return text
        Path(path).write_text(text, encoding="utf-8")
        return None

    def _columns(self, measured: bool | None) -> list[tuple[str, Any]]:
        cols: list[tuple[str, Any]] = [
            ("RPN", lambda r: str(r.rpn)),
            ("Row", lambda r: r.key),
            ("Joint", lambda r: "–" if r.joint is None else str(r.joint)),
            ("Component", lambda r: r.component.replace("_", " ")),
            ("Failure mode", lambda r: r.failure_mode),
            ("Causes", lambda r: "; ".join(r.causes)),
            ("Local effect", lambda r: r.local_effect),
            ("System effect", lambda r: r.system_effect),
            ("S", lambda r: str(r.severity)),
            ("λ (FIT)", lambda r: f"{r.rate_fit:g}"),
            ("O", lambda r: str(r.occurrence)),
            ("D", lambda r: str(r.detectability)),
            ("Dangerous", lambda r: "yes" if r.dangerous else "no"),
            ("Recommended design adaptation", lambda r: r.design_adaptation),
            ("Fault model", _fault_cell),
            ("Residual", lambda r: r.residual),
        ]
        if measured is None:
            measured = self.has_measurements
        if measured:
            cols += [
                ("P detect", lambda r: _meas(r, "detection_probability", "{:.3f}")),
                ("False alarms (1/h)", lambda r: _meas(r, "false_alarm_rate_per_h", "{:.3g}")),
                ("Delay median (s)", lambda r: _meas(r, "delay_median_s", "{:.4g}")),
                ("Delay p95 (s)", lambda r: _meas(r, "delay_p95_s", "{:.4g}")),
                ("Isolation", lambda r: _meas(r, "isolation_accuracy", "{:.3f}")),
            ]
        cols.append(("Rate source", lambda r: r.rate_source))
        return cols

    def summary(self) -> str:
        """One paragraph: row counts, failure rates and the diagnostic coverage (plain text)."""
        dc = self.diagnostic_coverage()
        n_sim = sum(r.simulated for r in self.rows)
        n_dang = sum(r.dangerous for r in self.rows)
        lam = sum(r.rate_fit for r in self.rows)
        text = (
            f"{len(self.rows)} rows ({n_sim} simulated, {n_dang} dangerous); "
            f"λ = {lam:g} FIT, λ_d = {dc.lambda_d_per_h * 1e9:g} FIT; "
            f"diagnostic coverage DC = λ_dd/λ_d = {_pct(dc.overall)} ({dc.band}), "
            f"at most {_pct(dc.ceiling)} if every simulated row were detected"
        )
        if dc.unmeasured:
            text += f"; {len(dc.unmeasured)} dangerous simulated rows not measured yet (counted as undetected)"
        if dc.assumed:
            text += f"; assumed detection credited to {', '.join(dc.assumed)}"
        return text + "."

    def to_markdown(self, measured: bool | None = None, summary: bool = True) -> str:
        """The chart as a Markdown table, sorted by RPN descending.

        Parameters
        ----------
        measured : bool, optional
            Include the measured columns; by default only when some row has measurements.
        summary : bool
            Start with a title and the :meth:`summary` paragraph.
        """
        cols = self._columns(measured)
        lines = []
        if summary:
            lines += [f"# {self.title}", "", self.summary(), ""]
        lines.append("| " + " | ".join(h for h, _ in cols) + " |")
        lines.append("|" + "|".join("---" for _ in cols) + "|")
        for r in self.sorted_rows():
            lines.append("| " + " | ".join(_md_cell(f(r)) for _, f in cols) + " |")
        return "\n".join(lines) + "\n"

    def to_html(self, measured: bool | None = None, summary: bool = True) -> str:
        """The chart as a standalone HTML page (a table with minimal CSS), sorted by RPN.

        Dangerous rows carry the class ``dangerous``. Parameters as in :meth:`to_markdown`.
        """
        cols = self._columns(measured)
        e = html.escape
        head = "".join(f"<th>{e(h)}</th>" for h, _ in cols)
        body = []
        for r in self.sorted_rows():
            cls = ' class="dangerous"' if r.dangerous else ""
            cells = "".join(f"<td>{e(f(r))}</td>" for _, f in cols)
            body.append(f"<tr{cls}>{cells}</tr>")
        intro = f"<h1>{e(self.title)}</h1>\n<p>{e(self.summary())}</p>\n" if summary else ""
        return (
            '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f"<title>{e(self.title)}</title>\n<style>\n{_CSS}</style>\n</head>\n<body>\n"
            f"{intro}<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n"
            + "\n".join(body)
            + "\n</tbody>\n</table>\n</body>\n</html>\n"
        )


_CSS = """body { font-family: system-ui, sans-serif; margin: 1.5em; }
table { border-collapse: collapse; font-size: 0.8em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.45em; vertical-align: top; text-align: left; }
thead th { background: #eee; position: sticky; top: 0; }
tr.dangerous td:first-child { background: #f6d2d2; font-weight: bold; }
"""


def _fault_cell(r: FMECARow) -> str:
    if not r.simulated:
        return f"not simulated: {r.reason}"
    if not r.parameters:
        return r.fault_model
    ps = ", ".join(
        f"{n} = {'; '.join(f'{v:g}' for v in vals)}{_unit(n)}" for n, vals in r.parameters.items()
    )
    return f"{r.fault_model} ({ps})"


def _unit(name: str) -> str:
    u = PARAMETER_UNITS[name]
    return "" if u == "1" else f" {u}"


def _meas(r: FMECARow, attr: str, fmt: str) -> str:
    if r.measured is None:
        return "–"
    v = getattr(r.measured, attr)
    return "–" if math.isnan(v) else fmt.format(v)


def _md_cell(s: str) -> str:
    return s.replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")


def _csv_cell(key: str, v: Any) -> Any:
    if v is None:
        return ""
    if key == "causes":
        return "; ".join(v)
    if key == "parameters":
        return json.dumps({k: list(vals) for k, vals in v.items()})
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return v


# ------------------------------------------------------------------------------- loading


def load_fmeca(path: str | Path | None = None) -> FMECAChart:
    """Load and validate an FMECA chart file.

    Parameters
    ----------
    path : str or Path, optional
        A chart TOML file. Default: the chart shipped with the package
        (``faultarm/models/fmeca.toml``, the arm ``paper5``).

    Returns
    -------
    FMECAChart

    Raises
    ------
    FMECAError
        (a ``ValueError``) naming the file, the row and the field of the first problem.
    FileNotFoundError
        When ``path`` does not exist.
    """
    if path is None:
        res = importlib.resources.files("faultarm.models").joinpath("fmeca.toml")
        return FMECAChart.from_toml(res.read_text(encoding="utf-8"), "fmeca.toml (shipped)")
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such FMECA chart file")
    return FMECAChart.from_toml(p.read_text(encoding="utf-8"), str(p))


def occurrence_rank(
    rate_fit: float, thresholds_fit: Iterable[float] = OCCURRENCE_THRESHOLDS_FIT
) -> int:
    """Occurrence rank O (1-10) of a failure rate ``rate_fit`` (FIT) by the given table.

    O = 1 + the number of thresholds at or below the rate (see the module docstring).
    """
    return 1 + sum(rate_fit >= t for t in thresholds_fit)


def _is_num(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _parse_chart(data: Mapping[str, Any], source: str) -> FMECAChart:
    if not isinstance(data, Mapping):
        raise FMECAError(f"{source}: a chart is a table of keys, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_TOP_LEVEL))
    if unknown:
        raise FMECAError(
            f"{source}: unknown top-level key(s) {unknown}; allowed: {', '.join(_TOP_LEVEL)}"
        )
    n = data.get("n_joints")
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise FMECAError(f"{source}: n_joints: required, a positive integer, got {n!r}")
    for k in ("title", "robot", "description"):
        if k in data and not isinstance(data[k], str):
            raise FMECAError(f"{source}: {k}: expected a string, got {data[k]!r}")
    thr = data.get("occurrence_rank_thresholds_fit", OCCURRENCE_THRESHOLDS_FIT)
    if (
        not isinstance(thr, (list, tuple))
        or len(thr) != 9
        or not all(_is_num(t) and t > 0 and math.isfinite(t) for t in thr)
        or any(b <= a for a, b in zip(thr, thr[1:], strict=False))
    ):
        raise FMECAError(
            f"{source}: occurrence_rank_thresholds_fit: expected 9 positive, strictly "
            f"ascending numbers (FIT), got {thr!r}"
        )
    thr = tuple(float(t) for t in thr)
    entries = data.get("rows")
    if not isinstance(entries, list) or not entries:
        raise FMECAError(f"{source}: rows: required, a non-empty array of tables ([[rows]])")
    rows: list[FMECARow] = []
    ids: dict[str, int] = {}
    for i, entry in enumerate(entries):
        expanded = _parse_entry(entry, i, n, thr, source)
        rid = expanded[0].id
        if rid in ids:
            raise FMECAError(
                f"{source}: rows[{i}] ({_label(entry)}): id: {rid!r} already used by rows[{ids[rid]}]"
            )
        ids[rid] = i
        rows.extend(expanded)
    return FMECAChart(
        rows,
        source=source,
        title=data.get("title", "FMECA"),
        robot=data.get("robot", ""),
        description=data.get("description", ""),
        n_joints=n,
        occurrence_thresholds_fit=thr,
    )


def _label(entry: Any) -> str:
    if not isinstance(entry, Mapping):
        return "?"
    return f"{entry.get('component', '?')} / {entry.get('failure_mode', '?')}"


def _parse_entry(
    entry: Any, i: int, n_joints: int, thr: tuple[float, ...], source: str
) -> list[FMECARow]:
    where = f"{source}: rows[{i}] ({_label(entry)})"

    def fail(fld: str, msg: str) -> FMECAError:
        return FMECAError(f"{where}: {fld}: {msg}")

    if not isinstance(entry, Mapping):
        raise FMECAError(f"{where}: a row is a table, got {type(entry).__name__}")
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
            jwhere = f"{where}, joint {j} (joint_overrides.{j})"
        else:
            jwhere = where
        rows.append(_build_row(merged, i, j, thr, jwhere))
    return rows


def _build_row(
    d: Mapping[str, Any], i: int, joint: int | None, thr: tuple[float, ...], where: str
) -> FMECARow:
    def fail(fld: str, msg: str) -> FMECAError:
        return FMECAError(f"{where}: {fld}: {msg}")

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
    if isinstance(causes_raw, str):
        causes_raw = [causes_raw]
    if (
        not isinstance(causes_raw, list)
        or not causes_raw
        or not all(isinstance(c, str) and c.strip() for c in causes_raw)
    ):
        raise fail(
            "causes", f"expected a string or a non-empty list of strings, got {d['causes']!r}"
        )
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
    if not (_is_num(rv) and math.isfinite(rv) and rv > 0):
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
    if fm != NOT_SIMULATED and fm not in FAULT_MODELS:
        raise fail(
            "fault_model",
            f"unknown fault model {fm!r}; known: {', '.join(FAULT_MODELS)}, or {NOT_SIMULATED!r}",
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
        names = FAULT_MODELS[fm]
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
        if not (_is_num(ad) and 0.0 <= ad <= 1.0):
            raise fail("assumed_detection", f"expected a probability in [0, 1], got {ad!r}")
        if not isinstance(basis, str) or not basis.strip():
            raise fail(
                "assumed_detection_basis", "required with assumed_detection: state its basis"
            )
        ad, basis = float(ad), basis.strip()

    notes = d.get("notes")
    if notes is not None and not isinstance(notes, str):
        raise fail("notes", f"expected a string, got {notes!r}")

    return FMECARow(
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
        occurrence=occurrence_rank(rate_fit, thr),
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
        if not (_is_num(v) and math.isfinite(v)):
            raise fail(fld, f"expected finite numbers ({PARAMETER_UNITS[name]}), got {v!r}")
        v = float(v)
        if name == "factor" and not 0.0 <= v < 1.0:
            raise fail(fld, f"loss-of-effectiveness factor must be in [0, 1), got {v!r}")
        if name in ("offset", "rate", "torque") and v == 0.0:
            raise fail(fld, f"{fm} of size 0 is no fault")
        if name == "offset" and abs(v) > math.pi:
            raise fail(fld, f"offset beyond ±π rad is not meaningful, got {v!r}")
        out.append(v)
    if len(set(out)) != len(out):
        raise fail(fld, f"repeated magnitude in {out}")
    return tuple(out)


# ------------------------------------------------------------------------------- records


def _normalize_records(records: Any) -> list[dict[str, Any]]:
    if hasattr(records, "to_dict") and hasattr(records, "columns"):  # pandas DataFrame
        records = records.to_dict(orient="records")
    if isinstance(records, Mapping):
        raise FMECAError("records: expected a list of dicts or a DataFrame, got a single dict")
    out = []
    for i, rec in enumerate(records):
        where = f"records[{i}]"
        if not isinstance(rec, Mapping):
            raise FMECAError(f"{where}: expected a dict, got {type(rec).__name__}")
        for k in ("fault_model", "joint", "detection_probability"):
            if k not in rec or _missing(rec[k]):
                raise FMECAError(f"{where}: {k}: required key missing")
        fm = rec["fault_model"]
        if fm not in FAULT_MODELS:
            raise FMECAError(f"{where}: fault_model: unknown fault model {fm!r}")
        j = rec["joint"]
        try:
            jf = float(j)
        except (TypeError, ValueError):
            raise FMECAError(f"{where}: joint: expected an integer, got {j!r}") from None
        if isinstance(j, bool) or not jf.is_integer() or jf < 1:
            raise FMECAError(f"{where}: joint: expected a 1-based integer, got {j!r}")
        vals: dict[str, float] = {}
        for c in MEASURED_COLUMNS:
            v = rec.get(c)
            v = math.nan if _missing(v) else v
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise FMECAError(f"{where}: {c}: expected a number, got {v!r}") from None
            if not math.isnan(v):
                if c in ("detection_probability", "isolation_accuracy") and not 0 <= v <= 1:
                    raise FMECAError(f"{where}: {c}: expected a probability in [0, 1], got {v!r}")
                if v < 0 or math.isinf(v):
                    raise FMECAError(f"{where}: {c}: expected a finite value >= 0, got {v!r}")
            vals[c] = v
        params: dict[str, float] = {}
        given = rec.get("parameters")
        names = FAULT_MODELS[fm]
        if isinstance(given, Mapping):
            for k, v in given.items():
                if k not in names:
                    raise FMECAError(
                        f"{where}: parameters.{k}: fault model {fm!r} takes {list(names)}"
                    )
                if not _missing(v):
                    params[k] = float(v)
        for k in names:
            if k in rec and not _missing(rec[k]):
                params[k] = float(rec[k])
        out.append(
            {"fault_model": fm, "joint": int(jf), "params": params, **vals, "_raw": dict(rec)}
        )
    return out


def _missing(v: Any) -> bool:
    if v is None:
        return True
    if isinstance(v, str):
        return False
    try:
        return bool(v != v)  # NaN (float or numpy)
    except (TypeError, ValueError):
        return True  # pandas.NA: its comparison has no truth value


def _record_matches(rec: Mapping[str, Any], row: FMECARow) -> bool:
    if rec["fault_model"] != row.fault_model or rec["joint"] != row.joint:
        return False
    for name, v in rec["params"].items():
        if not any(math.isclose(v, m, rel_tol=1e-9, abs_tol=1e-12) for m in row.parameters[name]):
            return False
    return True


def _mean_measurement(hits: list[Mapping[str, Any]]) -> Measurement:
    means = {}
    for c in MEASURED_COLUMNS:
        xs = [h[c] for h in hits if not math.isnan(h[c])]
        means[c] = math.fsum(xs) / len(xs) if xs else math.nan
    return Measurement(**means, n_records=len(hits))


__all__ = [
    "FMECAError",
    "FMECAChart",
    "FMECARow",
    "Measurement",
    "DiagnosticCoverage",
    "load_fmeca",
    "dc_band",
    "occurrence_rank",
    "FAULT_MODELS",
    "PARAMETER_UNITS",
    "RESIDUALS",
    "NOT_SIMULATED",
    "COMPONENT_KINDS",
    "PER_JOINT_COMPONENTS",
    "SYSTEM_COMPONENTS",
    "OCCURRENCE_THRESHOLDS_FIT",
    "MEASURED_COLUMNS",
]
