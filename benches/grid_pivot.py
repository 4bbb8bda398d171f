"""The mismatch grid as compact tables (docs/mismatch.md, "Measured: the whole grid"): per arm,
one row per plant friction, residual model and decision, one column per model error, each
entry detection probability over the structurally detectable modes / isolation accuracy over
the isolable modes / 95th-percentile delay (ms), read from the grid's ``summary.json``.

Usage: ``python benches/grid_pivot.py SUMMARY.json [SUMMARY.json ...]`` (written by
``faultarm grid python/faultarm/models/grid_example.toml``); prints Markdown. Cells reported
``same_as`` another (paper5's ``published`` column, the same plant as ``none``) are left out.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _entry(m: dict) -> str:
    return (
        f"{m['detection_probability_detectable']:.2f} / {m['isolation_accuracy']:.2f} / "
        f"{1e3 * m['delay_p95_s']:.0f}"
    )


def pivot(cells: list[dict]) -> str:
    """The Markdown tables of ``cells`` (the grid summary's ``cells``), one per arm."""
    out = []
    for arm in dict.fromkeys(c["robot"] for c in cells):
        mine = [c for c in cells if c["robot"] == arm and c["metrics"]]
        mine = [c for c in mine if not c["status"].startswith("same_as")]
        errors = sorted({c["model_error"] for c in mine})
        rows: dict[tuple[str, str, str], dict[float, str]] = {}
        for c in mine:
            key = (c["plant_friction"], c["residual_model"], c["decision"])
            rows.setdefault(key, {})[c["model_error"]] = _entry(c["metrics"])
        m0 = mine[0]["metrics"]
        out.append(
            f"**{arm}** ({m0['faulty_runs']} faulty runs per cell, {m0['detectable_modes']} "
            f"structurally detectable modes, {m0['isolable_modes']} isolable); each entry "
            "P_D (detectable) / isolation / p95 delay (ms):\n"
        )
        head = ["plant Coulomb", "residual model", "decision"] + [f"{100 * e:g} %" for e in errors]
        out.append("| " + " | ".join(head) + " |")
        out.append("|" + "---|" * len(head))
        for (pf, rm, dn), by_e in rows.items():
            vals = [by_e.get(e, "") for e in errors]
            out.append("| " + " | ".join([pf, rm, dn, *vals]) + " |")
        out.append("")
    return "\n".join(out)


if __name__ == "__main__":
    cells = [c for p in sys.argv[1:] for c in json.loads(Path(p).read_text())["cells"]]
    print(pivot(cells))
