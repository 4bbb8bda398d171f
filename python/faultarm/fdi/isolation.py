"""Isolation as the core decides it (``rust/decision/``), read back and scored.

The decision and isolation logic runs per step in the Rust core: detection on the first
channel above its threshold, isolation to the class (sensor, actuator) and the joint by which
families fired (the jump, coupling and persistence rules of ``rust/decision/``). Python keeps
no copy of the rule. :func:`summary_events` reads a core summary with 1-based joints;
:func:`isolation_table` runs every (fault type, joint) pair once and scores the core's
isolation against the truth (:func:`~faultarm.faults.expected_isolation`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from faultarm.faults import FAULT_MODELS, expected_isolation
from faultarm.fdi.setup import FDISetup, nominal_fault
from faultarm.fdi.thresholds import Thresholds


def summary_events(summary: Mapping[str, Any]) -> dict[str, Any]:
    """Detection and isolation of a core summary with 1-based joints, as flat fields.

    ``isolation_t`` is the first isolation (provisional or final, in time for the 5 ms target);
    ``isolated_class`` and ``isolated_joint`` are the final (confirmed) answer, with
    ``confirmed_t`` its time.
    """
    det = summary.get("detection")
    iso = summary.get("isolation")
    conf = summary.get("confirmed") or iso
    return {
        "detection_t": math.nan if det is None else float(det[0]),
        "detection_family": None if det is None else det[1],
        "detection_joint": None if det is None else int(det[2]) + 1,
        "isolation_t": math.nan if iso is None else float(iso[0]),
        "provisional_class": None if iso is None else iso[1],
        "provisional_joint": None if iso is None else int(iso[2]) + 1,
        "confirmed_t": math.nan if conf is None else float(conf[0]),
        "isolated_class": None if conf is None else conf[1],
        "isolated_joint": None if conf is None else int(conf[2]) + 1,
    }


def isolation_table(
    setup: FDISetup,
    thresholds: Thresholds | Mapping[str, Any],
    *,
    kinds: Sequence[str] = tuple(FAULT_MODELS),
    joints: Sequence[int] | None = None,
    onset: float = 0.3,
    duration: float = 0.5,
    magnitudes: Mapping[str | tuple[str, int], float] | None = None,
    seed: int = 1,
    threads: int = 0,
) -> list[dict]:
    """Run each (fault type, joint) once (deterministic, seeded) and score the core's isolation.

    Each fault starts at ``onset`` (s) with its nominal magnitude (the registry's,
    overridden by ``magnitudes``, see :func:`nominal_fault`) and the run goes on ``duration`` s after it. Returns one
    record per pair: ``fault_model, joint, value, onset, detected, delay_s,
    detection_family, detection_joint, isolated_class, isolated_joint, isolation_delay_s,
    correct`` (right class and joint).
    """
    thr = thresholds.for_decision() if isinstance(thresholds, Thresholds) else dict(thresholds)
    joints = list(range(1, setup.n + 1)) if joints is None else list(joints)
    faults = [nominal_fault(k, j, onset, magnitudes) for k in kinds for j in joints]
    out = setup.run_batch(
        [([f], seed) for f in faults], onset + duration, thresholds=thr, threads=threads
    )
    rows = []
    for f, s in zip(faults, out, strict=True):
        ev = summary_events(s)
        cls, j = expected_isolation(f)
        rows.append(
            {
                "fault_model": f.kind,
                "joint": f.joint,
                "value": f.value,
                "onset": f.onset,
                "detected": s["detection"] is not None,
                "delay_s": ev["detection_t"] - f.onset,
                "detection_family": ev["detection_family"],
                "detection_joint": ev["detection_joint"],
                "isolated_class": ev["isolated_class"],
                "isolated_joint": ev["isolated_joint"],
                "isolation_delay_s": ev["isolation_t"] - f.onset,
                "correct": ev["isolated_class"] == cls and ev["isolated_joint"] == j,
            }
        )
    return rows
