"""The FMECA chart as text: Markdown and HTML tables sorted by criticality, CSV, flat records
and the one-paragraph summary.

These are the bodies of :meth:`FMECAChart.to_markdown <faultarm.fmeca.FMECAChart.to_markdown>`
and its siblings; the chart's methods call them.
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from faultarm.fmeca.schema import MEASURED_COLUMNS, PARAMETER_UNITS

if TYPE_CHECKING:
    from faultarm.fmeca.chart import FMECAChart, FMECARow


def records(chart: FMECAChart) -> list[dict[str, Any]]:
    """See :meth:`FMECAChart.to_records <faultarm.fmeca.FMECAChart.to_records>`."""
    out = []
    for r in chart.sorted_rows():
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


def to_csv(chart: FMECAChart, path: str | Path | None = None) -> str | None:
    """See :meth:`FMECAChart.to_csv <faultarm.fmeca.FMECAChart.to_csv>`."""
    recs = records(chart)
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


def columns(chart: FMECAChart, measured: bool | None) -> list[tuple[str, Any]]:
    """The table's columns: (header, cell of a row); the measured ones when ``measured`` (by
    default when some row has measurements)."""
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
        measured = chart.has_measurements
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


def summary(chart: FMECAChart) -> str:
    """See :meth:`FMECAChart.summary <faultarm.fmeca.FMECAChart.summary>`."""
    dc = chart.diagnostic_coverage()
    n_sim = sum(r.simulated for r in chart.rows)
    n_dang = sum(r.dangerous for r in chart.rows)
    lam = sum(r.rate_fit for r in chart.rows)
    text = (
        f"{len(chart.rows)} rows ({n_sim} simulated, {n_dang} dangerous); "
        f"λ = {lam:g} FIT, λ_d = {dc.lambda_d_per_h * 1e9:g} FIT; "
        f"diagnostic coverage DC = λ_dd/λ_d = {pct(dc.overall)} ({dc.band}), "
        f"at most {pct(dc.ceiling)} if every simulated row were detected"
    )
    if dc.unmeasured:
        text += f"; {len(dc.unmeasured)} dangerous simulated rows not measured yet (counted as undetected)"
    if dc.assumed:
        text += f"; assumed detection credited to {', '.join(dc.assumed)}"
    return text + "."


def to_markdown(chart: FMECAChart, measured: bool | None = None, with_summary: bool = True) -> str:
    """See :meth:`FMECAChart.to_markdown <faultarm.fmeca.FMECAChart.to_markdown>`."""
    cols = columns(chart, measured)
    lines = []
    if with_summary:
        lines += [f"# {chart.title}", "", summary(chart), ""]
    lines.append("| " + " | ".join(h for h, _ in cols) + " |")
    lines.append("|" + "|".join("---" for _ in cols) + "|")
    for r in chart.sorted_rows():
        lines.append("| " + " | ".join(_md_cell(f(r)) for _, f in cols) + " |")
    return "\n".join(lines) + "\n"


def to_html(chart: FMECAChart, measured: bool | None = None, with_summary: bool = True) -> str:
    """See :meth:`FMECAChart.to_html <faultarm.fmeca.FMECAChart.to_html>`."""
    cols = columns(chart, measured)
    e = html.escape
    head = "".join(f"<th>{e(h)}</th>" for h, _ in cols)
    body = []
    for r in chart.sorted_rows():
        cls = ' class="dangerous"' if r.dangerous else ""
        cells = "".join(f"<td>{e(f(r))}</td>" for _, f in cols)
        body.append(f"<tr{cls}>{cells}</tr>")
    intro = f"<h1>{e(chart.title)}</h1>\n<p>{e(summary(chart))}</p>\n" if with_summary else ""
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{e(chart.title)}</title>\n<style>\n{_CSS}</style>\n</head>\n<body>\n"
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


def pct(x: float) -> str:
    """A fraction as a percentage with one decimal, ``n/a`` for NaN."""
    return "n/a" if math.isnan(x) else f"{100 * x:.1f} %"
