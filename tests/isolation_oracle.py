"""Test oracle: the isolation rule of ``rust/decision/`` written again in Python, on a
recorded run, so that tests can check the core against an independent reading of the rule.

It is not part of the package: the core holds the only implementation that runs. Every test
that uses it uses only past samples, as the core does per step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from faultarm.fdi import Thresholds
from faultarm.robot import Robot
from faultarm.simulation import Decision


@dataclass(frozen=True)
class IsolationDecision:
    """Result of :func:`proposed_isolation`: detection time, the provisional isolation (at
    detection + ``window``) and the final one (class, joint 1-based, time), and the rule that
    decided."""

    detection_t: float
    provisional: tuple[str, int, float] | None
    final: tuple[str, int, float] | None
    rule: str


def proposed_isolation(
    result,
    thresholds: Thresholds | Mapping[str, Any],
    model: Robot,
    *,
    jump: float = Decision.jump_ratio,
    window: float = Decision.isolation_window,
    persistence: float = Decision.persistence,
    coupling: float = 1.0,
    from_t: float = 0.0,
) -> IsolationDecision:
    """Reference implementation in Python, on a recorded run, of the isolation rule that
    ``rust/decision/`` runs per step (every test below uses only past samples); the tests
    check that the two agree.

    Detection: the first sample (t ≥ ``from_t``) where a momentum, innovation or bank channel
    exceeds its threshold, at t_d. Ratios r / threshold throughout.

    1. *Jump*: an innovation channel k that goes from below 1 to above ``jump`` in one step
       (a measurement jump, which no torque can cause: the observer's output error of a torque
       fault grows as t²) → sensor k, final at once.
    2. At t_d + ``window``, with P_k the peak momentum ratio of channel k over the window and
       j its strongest channel:
       a. no momentum channel fired → sensor on the strongest bank or innovation channel;
       b. *coupling*: a sensor fault on j moves the velocity estimate of joint j, so the
          momentum residual follows the column j of M(q) (``r_k ≈ r_j M_kj / M_jj``), whereas
          an actuator fault on j, a jam included, acts on channel j alone. With E_k the
          coupled ratio a sensor fault would give on channel k, if max E_k ≥ ``coupling``:
          P_k ≥ E_k / 2 → sensor j, else → actuator j (final);
       c. otherwise (a decoupled joint, or too small a fault to couple): actuator j,
          provisional (what the present core does, in time for the 5 ms target);
    3. *Persistence*, at t_d + ``persistence`` for case 2c: a torque step keeps the momentum
       residual rising towards the fault torque (ratio r_j(t) / P_j ≥ 0.75, ``PERSISTENT_RATIO``) → actuator j; an
       impulse-like response decays (ṙ = −K_O r after a velocity step): an innovation channel
       j that fired means the measured motion stopped abruptly → actuator j (a jam; a stuck
       encoder of a decoupled joint gives the same residuals and is not isolable from it),
       otherwise → sensor j (a drift: the velocity estimate stepped by the drift rate).
    """
    thr = thresholds.values if isinstance(thresholds, Thresholds) else thresholds
    t = result.t
    h = float(t[1] - t[0])
    R = {
        "momentum": np.abs(result.r_momentum) / np.asarray(thr["momentum"]),
        "innovation": np.abs(result.r_innovation) / np.asarray(thr["innovation"]),
        "observer_bank": np.abs(result.r_bank) / np.asarray(thr["observer_bank"]),
    }
    above = np.zeros(len(t), dtype=bool)
    for a in R.values():
        above |= a.max(axis=1) > 1.0
    above &= t >= from_t
    idx = np.flatnonzero(above)
    if not idx.size:
        return IsolationDecision(math.nan, None, None, "no detection")
    kd = int(idx[0])
    td = float(t[kd])
    kw = min(kd + int(round(window / h)), len(t) - 1)
    kp = min(kd + int(round(persistence / h)), len(t) - 1)
    inn = R["innovation"]
    # 1. jump
    for k in range(max(kd, 1), kp + 1):
        rise = (inn[k] > jump) & (inn[k - 1] < 1.0)
        if rise.any():
            j = int(np.argmax(np.where(rise, inn[k], -np.inf)))
            ev = ("sensor", j + 1, float(t[k]))
            if k <= kw:
                return IsolationDecision(td, ev, ev, "jump")
            break
    # 2. at the end of the window
    P = R["momentum"][kd : kw + 1].max(axis=0)
    tw = float(t[kw])
    if P.max() <= 1.0:
        cand = [(R[f][kd : kw + 1].max(axis=0), f) for f in ("observer_bank", "innovation")]
        best = max(cand, key=lambda c: c[0].max())
        ev = ("sensor", int(np.argmax(best[0])) + 1, tw)
        return IsolationDecision(td, ev, ev, "no momentum")
    j = int(np.argmax(P))
    M = model.motor_mass_matrix(result.y[kd])
    thr_m = np.asarray(thr["momentum"])
    E = P[j] * thr_m[j] * np.abs(M[:, j]) / M[j, j] / thr_m
    E[j] = 0.0
    if E.max() >= coupling:
        k = int(np.argmax(E))
        cls = "sensor" if P[k] >= 0.5 * E[k] else "actuator"
        ev = (cls, j + 1, tw)
        return IsolationDecision(td, ev, ev, f"coupling to joint {k + 1}")
    prov = ("actuator", j + 1, tw)
    # 3. persistence
    k0 = max(kp - int(round(2.5e-4 / h)), kd)
    g = float(np.abs(result.r_momentum[k0 : kp + 1, j]).mean() / thr_m[j] / P[j])
    tp = float(t[kp])
    if g >= 0.75:  # the rule's PERSISTENT_RATIO (rust/decision/rules.rs)
        return IsolationDecision(td, prov, ("actuator", j + 1, tp), "persistent")
    if (inn[kd : kp + 1, j] > 1.0).any():
        return IsolationDecision(td, prov, ("actuator", j + 1, tp), "decaying, abrupt stop")
    return IsolationDecision(td, prov, ("sensor", j + 1, tp), "decaying")
