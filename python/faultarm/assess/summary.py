"""The assessment's ``summary.json``: every number under a fixed key (a contract the command
line, the reports and the tests read), and :func:`summary_rows`, its short table.

Keys: ``robot``, ``n``, ``operating_point`` (deg, m), ``start``, ``design`` (poles, gains, step,
settling time), ``thresholds`` (per residual family and joint, with the rule), ``campaign``
(the pooled numbers and one row per fault model and joint: detection probability, isolation
accuracy, false alarms, delays; the rows are :meth:`CampaignResult.records` with the
magnitude), ``locked_joints`` (one row per joint), ``wall_time_s``. Angles in degrees where a
key says ``_deg``, lengths in m, times in s; NaN is written as null.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from faultarm.assess.pose import matrix_rpy
from faultarm.design import design_summary
from faultarm.fdi import failure_mode
from faultarm.output import nan_to_none

if TYPE_CHECKING:
    from faultarm.assess.run import LockedJoint, OperatingPose


def _deg(x) -> list[float]:
    return [float(v) for v in np.degrees(np.asarray(x, dtype=float))]


def _floats(x) -> list[float]:
    return [float(v) for v in np.asarray(x, dtype=float)]


def operating_point_summary(robot, op: OperatingPose) -> dict[str, Any]:
    """summary.json ``operating_point``."""
    out: dict[str, Any] = {
        "how": op.how,
        "name": op.name,
        "q_deg": _deg(op.q),
        "position_m": _floats(op.pose[:3, 3]),
        "rpy_deg": [math.degrees(v) for v in matrix_rpy(op.pose[:3, :3])],
        "within_limits": bool(robot.within_limits(op.q)),
    }
    if op.requested is not None and op.ik is not None:
        out["requested"] = {
            "position_m": _floats(op.requested.position),
            "rpy_deg": None if op.requested.rpy is None else _deg(op.requested.rpy),
        }
        out["ik"] = {
            "position_error_m": float(op.ik.position_error),
            "orientation_error_deg": math.degrees(op.ik.orientation_error),
            "method": op.ik.method,
            "reason": op.ik.reason,
        }
    return out


def detectable_summary(result, detectable: set[tuple]) -> dict[str, Any]:
    """summary.json ``campaign.structurally_detectable``: detection counted over the faulty runs
    of the structurally detectable modes alone (:func:`faultarm.fdi.detectable_modes`), the
    modes (fault model, joint, magnitude, onset) whose predicted response crosses a threshold
    before the run ends. The other modes bound detection over every run: no residual answers
    them in the linearized generators."""
    mode = failure_mode
    rows = [r for r in result.faulty_runs if mode(r) in detectable]
    det = sum(1 for r in rows if r["outcome"] == "detected")
    missed = sum(1 for r in rows if r["outcome"] == "missed")
    others = sorted({mode(r) for r in result.faulty_runs} - set(detectable))
    return {
        "modes": len(detectable),
        "runs": len(rows),
        "detected": det,
        "missed": missed,
        "detection_probability": det / (det + missed) if det + missed else math.nan,
        "not_detectable": [
            {"fault_model": k, "joint": j, "magnitude": v, "onset_s": t} for k, j, v, t in others
        ],
    }


def campaign_summary(result, detectable: set[tuple] | None = None) -> dict[str, Any]:
    """summary.json ``campaign``: the spec's sizes, the pooled numbers and the cells, and with
    ``detectable`` (the structurally detectable modes) detection over those modes."""
    spec = result.spec
    s = result.summary()
    return {
        "runs": len(result.runs),
        "faulty_runs": len(result.faulty_runs),
        "fault_free_runs": len(result.fault_free_runs),
        "calibration_runs": spec.calibration_runs,
        "run_length_s": spec.duration,
        "repeats": spec.repeats,
        "onsets_s": {k: list(spec.onsets_of(k)) for k in spec.fault_models},
        "magnitudes": {k: list(spec.magnitudes_of(k)) for k in spec.fault_models},
        "overall": s["overall"],
        "table": s["cells_by_magnitude"],
        "confusion": s["confusion"],
        "digest": s["digest"],
        "wall_time_s": result.wall_time_s,
        **(
            {}
            if detectable is None
            else {"structurally_detectable": detectable_summary(result, detectable)}
        ),
    }


def locked_summary(locked: tuple[LockedJoint, ...], healthy: dict) -> dict[str, Any]:
    """summary.json ``locked_joints``: the operating pose kept with each joint locked."""
    rows = []
    for lj in locked:
        sol = lj.solution
        rows.append(
            {
                "joint": lj.joint,
                "lock_angle_deg": math.degrees(lj.lock_angle),
                "q_deg": _deg(sol.q),
                "position_error_m": lj.position_error,
                "orientation_error_deg": math.degrees(lj.orientation_error),
                "reached": lj.reached,
                "level": int(sol.level),
                "within_limits": bool(sol.within_limits),
                "compensating_joints": list(lj.compensating),
                "method": sol.method,
                "reason": sol.reason,
                "local": {
                    t: {
                        "rank": c.rank,
                        "task_dim": c.task_dim,
                        "survives": c.survives,
                        "sigma_min": c.sigma_min,
                        "relative_manipulability": c.relative_manipulability,
                    }
                    for t, c in lj.local.items()
                },
            }
        )
    return {
        "lock_angle": "each joint locked at its angle in the start configuration",
        "target": "the operating pose: position first, then the orientation",
        "healthy": {
            t: {"rank": c.rank, "task_dim": c.task_dim, "sigma_min": c.sigma_min}
            for t, c in healthy.items()
        },
        "table": rows,
    }


def build_summary(
    robot,
    op,
    q_start,
    start_name,
    d,
    result,
    fault_free,
    settle,
    locked,
    red,
    wall,
    detectable: set[tuple] | None = None,
) -> dict[str, Any]:
    """The whole summary.json (JSON-able: NaN as None)."""
    thr = result.thresholds
    s = {
        "robot": {"name": robot.name, "source": robot.source},
        "n": robot.n,
        "operating_point": operating_point_summary(robot, op),
        "start": {"name": start_name, "q_deg": _deg(q_start)},
        "design": {**design_summary(d), "settling_time_s": settle},
        "thresholds": {
            "values": {k: _floats(v) for k, v in thr.values.items()},
            "families": list(result.spec.families),
            **{k: v for k, v in thr.to_dict().items() if k != "values"},
        },
        "campaign": campaign_summary(result, detectable),
        "fault_free_run": {
            "seed_offset": 1,
            "detection": None if fault_free.detection is None else vars(fault_free.detection),
            "false_alarms": sum(1 for c in fault_free.crossings if c[3]),
        },
        "locked_joints": locked_summary(locked, red.healthy),
        "wall_time_s": dict(wall),
    }
    return nan_to_none(_plain(s))


def _plain(x):
    """numpy scalars and tuples as plain Python values."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    return x


def _ms(x) -> str:
    return "—" if x is None else f"{1000 * x:.1f} ms"


def _detection_text(c: dict) -> str:
    o = c["overall"]
    text = f"{o['detection_probability']:.2f}"
    d = c.get("structurally_detectable")
    if d and d["detection_probability"] is not None:
        text += (
            f"; {d['detection_probability']:.2f} ({d['detected']}/{d['detected'] + d['missed']}) "
            f"over the {d['modes']} structurally detectable modes"
        )
    return text


def summary_rows(s: dict) -> list[tuple[str, str]]:
    """The short summary table (printed by the command line, in the reports)."""
    op, c, lk = s["operating_point"], s["campaign"], s["locked_joints"]["table"]
    o = c["overall"]
    where = {
        "configuration": f"configuration {op['name']!r}",
        "angles": "angles given",
        "fallback": "middle of the joint limits (the robot names no operating point)",
        "pose": f"pose solved by IK from {op['name'] or 'the default configuration'!r}",
    }[op["how"]]
    reached = [r["joint"] for r in lk if r["reached"]]
    position_kept = [r["joint"] for r in lk if r["position_error_m"] <= 1e-6]
    rows = [
        ("robot", f"{s['robot']['name']} ({s['n']} joints)"),
        ("operating point q (deg)", ", ".join(f"{v:.1f}" for v in op["q_deg"]) + f" ({where})"),
        ("P(q) (m)", ", ".join(f"{v:.4f}" for v in op["position_m"])),
        ("controller poles (1/s)", ", ".join(f"{v:g}" for v in s["design"]["controller_poles"])),
        ("settling time from the start", f"{s['design']['settling_time_s']:.3f} s"),
        (
            "campaign",
            f"{c['faulty_runs']} faulty runs ({len(c['onsets_s'])} fault models × {s['n']} joints × "
            f"{c['repeats']}), {c['fault_free_runs']} fault-free, runs of {c['run_length_s']:g} s",
        ),
        ("detection probability", _detection_text(c)),
        ("isolation accuracy (class and joint)", f"{o['isolation_accuracy']:.2f}"),
        ("median / p95 detection delay", f"{_ms(o['delay_median_s'])} / {_ms(o['delay_p95_s'])}"),
        (
            "false alarms",
            f"{o['false_alarms']} in {o['fault_free_hours'] * 3600:.0f} s of fault-free operation",
        ),
        (
            "locked joint: operating pose kept",
            f"joints {reached or 'none'}; position kept for joints {position_kept or 'none'}",
        ),
        ("wall time of the computation", f"{s['wall_time_s']['total_s']:.1f} s"),
    ]
    return rows
