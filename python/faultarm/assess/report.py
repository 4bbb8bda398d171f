"""The assessment's outputs: its figures (PNG), ``report.md``, ``report.html``,
``summary.json`` and the campaign's tables (``campaign/``), written whole or not at all.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from faultarm.assess.run import Assessment
from faultarm.assess.summary import summary_rows
from faultarm.campaign import (
    confusion_figure,
    delay_figure,
    example_residuals_figure,
    roc_figure,
)
from faultarm.faults import FAULT_MODELS
from faultarm.output import figure_png, nan_to_none, report_html, report_markdown, staged_folder

#: The figures of the report, by file stem, in the order they are drawn.
FIGURES: tuple[str, ...] = (
    "operating_point",
    "trajectories",
    "residuals",
    "confusion",
    "delays",
    "roc",
    "locked_joints",
)


def _detectable_text(c: dict) -> str:
    """The detection over the structurally detectable modes, and the modes that are not."""
    d = c.get("structurally_detectable")
    if not d or d["detection_probability"] is None:
        return ""
    n = d["detected"] + d["missed"]
    out = f" ({_f(d['detection_probability'])}, {d['detected']}/{n}, over the {d['modes']} "
    out += "structurally detectable modes"
    if d["not_detectable"]:
        names = "; ".join(
            f"{m['fault_model']} on joint {m['joint']} at {m['onset_s']:g} s"
            for m in d["not_detectable"]
        )
        out += f"; predicted undetectable (no residual answers it in the linearized generators): {names}"
    return out + ")"


def locked_joint_figure(run: Assessment):
    """The locked-joint table as a figure: per locked joint, the position error (mm) and the
    orientation error (deg) of the best configuration for the operating pose, and the table."""
    from matplotlib.figure import Figure  # here: importing faultarm stays fast

    rows = run.summary["locked_joints"]["table"]
    joints = [r["joint"] for r in rows]
    pos = [1000.0 * r["position_error_m"] for r in rows]
    ori = [r["orientation_error_deg"] for r in rows]
    fig = Figure(figsize=(9.0, 3.2 + 0.28 * len(rows)), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.0, 0.35 + 0.1 * len(rows)])
    ax1, ax2 = top.subplots(1, 2)
    ax1.bar(joints, pos, color="tab:blue")
    ax1.set_xlabel("locked joint")
    ax1.set_ylabel("position error (mm)")
    ax2.bar(joints, ori, color="tab:orange")
    ax2.set_xlabel("locked joint")
    ax2.set_ylabel("orientation error (deg)")
    for ax in (ax1, ax2):
        ax.set_xticks(joints)
        ax.grid(alpha=0.3, axis="y")
    ax = bottom.subplots()
    ax.axis("off")
    cells = [
        [
            str(r["joint"]),
            f"{r['lock_angle_deg']:.2f}",
            f"{1000 * r['position_error_m']:.3g}",
            f"{r['orientation_error_deg']:.3g}",
            ", ".join(map(str, r["compensating_joints"])) or "none",
            "yes" if r["reached"] else "no",
        ]
        for r in rows
    ]
    table = ax.table(
        cellText=cells,
        colLabels=[
            "joint",
            "locked at (deg)",
            "|ΔP| (mm)",
            "ΔR (deg)",
            "compensating",
            "pose kept",
        ],
        loc="center",
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    top.suptitle(
        f"{run.robot.name}: each joint locked at its start angle, the operating pose kept "
        "(position first)",
        fontsize=10,
    )
    return fig


def figures(run: Assessment) -> dict[str, Any]:
    """Every figure of the assessment, by file stem (``FIGURES``)."""
    from faultarm import plotting  # imports matplotlib: only when figures are drawn

    q = run.operating_point.q
    qd = ", ".join(f"{v:.1f}" for v in np.degrees(q))
    figs = {
        "operating_point": plotting.plot_arm(
            run.robot,
            q,
            target=run.operating_point.pose[:3, 3],
            title=f"{run.robot.name} at the operating point q = ({qd})°",
        ),
        "trajectories": plotting.trajectory_figure(
            run.fault_free, q_ref=q, title="A fault-free run: from the start to the operating point"
        ),
        "residuals": example_residuals_figure(
            run.fault_free,
            {k: np.asarray(v) for k, v in run.thresholds.values.items()},
            families=run.campaign.spec.families,
            title="The fault-free run's residuals over their calibrated thresholds (±1)",
        ),
        "confusion": confusion_figure(run.campaign),
        "delays": delay_figure(run.campaign),
        "roc": roc_figure(run.campaign),
        "locked_joints": locked_joint_figure(run),
    }
    figs.update(run.extras.get("figures", {}))
    return figs


def write_outputs(
    run: Assessment, out: str | Path, *, force: bool = False, hint: str = "force=True"
) -> dict[str, Path]:
    """Write the figures (PNG), report.md, report.html, summary.json and the campaign's tables
    (``campaign/``) into ``out``, whole or not at all (:func:`faultarm.output.staged_folder`):
    an existing non-empty ``out`` is refused unless ``force`` is given (``hint`` names it)."""
    out = Path(out)
    figs = figures(run)  # drawn before anything is written: a failing figure writes nothing
    with staged_folder(out, force=force, hint=hint) as d:
        names = _write_into(run, figs, d)
    return {key: out / name for key, name in names.items()}


def _write_into(run: Assessment, figs: dict[str, Any], d: Path) -> dict[str, str]:
    written: dict[str, str] = {}
    pngs: dict[str, bytes] = {}
    for stem, fig in figs.items():
        data = figure_png(fig)
        pngs[stem] = data
        (d / f"{stem}.png").write_bytes(data)
        written[stem] = f"{stem}.png"
    run.campaign.save(d / "campaign")
    written["campaign"] = "campaign"
    (d / "summary.json").write_text(json.dumps(nan_to_none(run.summary), indent=2, allow_nan=False))
    written["summary"] = "summary.json"
    title = f"faultarm assess: {run.robot.name}"
    rows = summary_rows(run.summary)
    secs = sections(run)
    (d / "report.md").write_text(report_markdown(title, rows, secs, {k: f"{k}.png" for k in pngs}))
    written["report_md"] = "report.md"
    (d / "report.html").write_text(report_html(title, rows, secs, pngs))
    written["report_html"] = "report.html"
    return written


def _magnitude(row: dict) -> str:
    """A campaign row's magnitude with its unit (the registry's), "—" for a model without."""
    if not row["parameter"]:
        return "—"
    unit = FAULT_MODELS[row["fault_model"]].unit
    return f"{row['value']:g}" + ("" if unit in (None, "1") else f" {unit}")


def _f(x, fmt: str = ".2f", none: str = "—") -> str:
    return none if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def sections(run: Assessment) -> list[tuple]:
    """The report's sections: (title, text, figure stems, tables)."""
    s = run.summary
    op, de, thr, c = s["operating_point"], s["design"], s["thresholds"], s["campaign"]
    n = s["n"]
    joints = [f"J{j}" for j in range(1, n + 1)]
    how = {
        "configuration": f"the robot's configuration {op['name']!r}",
        "angles": "the angles given",
        "fallback": "the middle of the joint limits (0 for a joint without limits): the robot "
        "names no operating point",
        "pose": f"the inverse kinematics of the pose asked for, started from {op['name']!r}",
    }[op["how"]]
    op_text = (
        f"The operating point is {how}: q = ({', '.join(f'{v:.2f}' for v in op['q_deg'])})°, "
        f"the end effector at ({', '.join(f'{v:.4f}' for v in op['position_m'])}) m with roll, "
        f"pitch, yaw ({', '.join(f'{v:.2f}' for v in op['rpy_deg'])})°. The campaign's runs "
        f"start at rest at {s['start']['name']} "
        f"({', '.join(f'{v:.1f}' for v in s['start']['q_deg'])})° and move to it."
    )
    if "ik" in op:
        op_text += (
            f" Inverse kinematics: position error {op['ik']['position_error_m']:.2e} m, "
            f"orientation error {op['ik']['orientation_error_deg']:.2e}° ({op['ik']['method']})."
        )
    design_text = (
        f"Controller poles {', '.join(f'{v:g}' for v in de['controller_poles'])} 1/s, observer "
        f"poles {', '.join(f'{v:g}' for v in de['observer_poles'])} 1/s, step {de['dt_s']:g} s; "
        f"a fault-free run settles at the operating point (2 %) after "
        f"{_f(de['settling_time_s'], '.3f')} s."
    )
    thr_text = (
        f"Per residual family and joint: {thr['rule']} (margin {thr['margin']:g}); the families "
        f"{', '.join(thr['families'])} take part in the decision. A recorded fault-free run "
        f"(noise of its own) crosses them {s['fault_free_run']['false_alarms']} times (the "
        "figure: |r| / threshold)."
    )
    thr_table = (
        ("family", *joints),
        [(fam, *(f"{v:.3g}" for v in vals)) for fam, vals in thr["values"].items()],
    )
    o = c["overall"]
    camp_text = (
        f"Every fault model on every joint at its nominal magnitude, {c['repeats']} noise "
        f"realisations each, onsets {', '.join(f'{k} {v[0]:g} s' for k, v in c['onsets_s'].items())}; "
        f"{c['faulty_runs']} faulty and {c['fault_free_runs']} fault-free runs of "
        f"{c['run_length_s']:g} s. Detection probability {_f(o['detection_probability'])}"
        f"{_detectable_text(c)}, "
        f"isolation accuracy {_f(o['isolation_accuracy'])} (class and joint), median delay "
        f"{_f(1000 * o['delay_median_s'] if o['delay_median_s'] is not None else None, '.1f')} ms, "
        f"{o['false_alarms']} false alarms in {o['fault_free_hours'] * 3600:.0f} s of fault-free "
        f"operation (95 % bound {_f(o['false_alarm_rate_upper95_per_h'], '.3g')} per hour)."
    )
    camp_table = (
        (
            "fault",
            "joint",
            "magnitude",
            "P_D",
            "isolated",
            "median delay (ms)",
            "p95 (ms)",
            "false alarm before onset",
        ),
        [
            (
                r["fault_model"],
                str(r["joint"]),
                _magnitude(r),
                _f(r["detection_probability"]),
                _f(r["isolation_accuracy"]),
                _f(None if r["delay_median_s"] is None else 1000 * r["delay_median_s"], ".1f"),
                _f(None if r["delay_p95_s"] is None else 1000 * r["delay_p95_s"], ".1f"),
                str(r["masked"]),
            )
            for r in c["table"]
        ],
    )
    lk = s["locked_joints"]
    lock_text = (
        "Each joint locked at its angle in the start configuration (it jams before the motion): "
        "the configuration of the other joints that keeps the operating pose, the position "
        "first, then the orientation (faultarm.kinematics.locked_configuration, started from the "
        "operating point); the errors are measured by the forward kinematics. 'local' is the "
        "post-failure Jacobian at the operating point with the joint locked there: rank / task "
        "dimension for the position and for the whole pose (healthy arm: "
        + ", ".join(f"{t} {h['rank']}/{h['task_dim']}" for t, h in lk["healthy"].items())
        + ")."
    )
    lock_table = (
        (
            "joint",
            "locked at (deg)",
            "|ΔP| (mm)",
            "ΔR (deg)",
            "compensating",
            "pose kept",
            "local rank",
        ),
        [
            (
                str(r["joint"]),
                f"{r['lock_angle_deg']:.2f}",
                f"{1000 * r['position_error_m']:.3g}",
                f"{r['orientation_error_deg']:.3g}",
                ", ".join(map(str, r["compensating_joints"])) or "none",
                "yes" if r["reached"] else "no",
                "; ".join(f"{t} {v['rank']}/{v['task_dim']}" for t, v in r["local"].items()),
            )
            for r in lk["table"]
        ],
    )
    secs: list[tuple] = [
        ("Operating point", op_text, ["operating_point"], []),
        ("Design", design_text, ["trajectories"], []),
        ("Thresholds (calibrated on this robot)", thr_text, ["residuals"], [thr_table]),
        (
            "Fault detection and isolation campaign",
            camp_text,
            ["confusion", "delays", "roc"],
            [camp_table],
        ),
        ("Locked joints", lock_text, ["locked_joints"], [lock_table]),
    ]
    secs += run.extras.get("sections", [])
    return secs
