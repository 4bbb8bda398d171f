"""The signature table: which residual channel answers which fault, predicted and measured.

:func:`structural_signatures` predicts, from the structure of each generator linearized at the
state of the fault onset, the peak response of every residual channel to each fault over a
window, divided by its threshold; :func:`simulated_signatures` measures the same ratios in the
closed loop (one deterministic seeded run per fault); :meth:`SignatureTable.agreement`
compares them. Structure used (fault on joint j, M the mass matrix with rotors, G = ∂g/∂q):

========================  ===============================  =======================  ==================
fault                     momentum channel k               innovation channel k     bank channel k
========================  ===============================  =======================  ==================
actuator torque f         f (1 − e^(−K_O W)) if k = j      (M⁻¹)_kj f / ω²          (M⁻¹)_kj f / ω_s²
                          (decoupled: 0 for k ≠ j)         (small, coupled)         (coupled)
sensor offset δ           K_O |M_kj| δ ω / e + |G_kj| δ    δ if k = j               δ if k = j
                          + K_O |∂M_jj/∂q_k| δ² ω / 8
sensor drift ρ            K_O |M_kj| ρ                     ρ / (e ω) if k = j       ρ W if k = j
========================  ===============================  =======================  ==================

Amplifier saturation and loss of effectiveness are torque faults of size
``torque_per_volt × (v_sat − v)`` and ``(factor − 1) × torque_per_volt × v`` at the onset's
command v; a stuck encoder in motion is a drift of rate −q̇_j; a jam in motion is an actuator
fault: the plastic impulse ``λ = q̇_j / (M⁻¹)_jj`` along e_j (momentum K_O λ on channel j only)
followed by the constraint torque. Faults that need motion (stuck encoder, jam) or a non-zero
command (loss of effectiveness) are invisible at rest. Every fault model of the registry
(:data:`faultarm.faults.FAULT_MODELS`) has its equivalent input in :data:`EQUIVALENT_INPUT`.

From the predicted signatures (:func:`predicted_signatures`), a failure mode is structurally
detectable (:func:`detectable_modes`) when some channel answers before the run ends, and
structurally isolable (:func:`isolable_modes`) when its signature within 20 ms is not empty
and differs from every other class's or joint's at that onset: the sets over which the
mismatch grid and the assessment count detection and isolation.

The bank's inertial form (``Residuals.bank_inertial``, the default with a robot) changes the
bank's column: observer k's slow joint follows its own row of the dynamics, so a torque f on j
reaches bank channel j alone, as f / M_jj / ω_s² (a jam as λ / M_jj), and a sensor fault on j
reaches the other channels k through the tracked joint's motion, |M_kj / M_kk| times the offset
(times the drift's ramp response for a drift).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from faultarm.faults import FAULT_MODELS, Fault, fault_class
from faultarm.fdi.setup import FDISetup, OnsetState, onset_state
from faultarm.fdi.thresholds import DETECTION_FAMILIES, Thresholds


def _equal(value, qd, v, tpv):
    return value


#: The equivalent input of each fault model on its joint j, as (form, size(value, q̇_j, v_j,
#: torque_per_volt_j)): ``"torque"`` an unknown joint torque of that size (N m),
#: ``"impulse"`` the plastic impulse that stops a joint moving at that velocity, ``"output_step"``
#: a measurement step (rad), ``"output_ramp"`` a measurement ramp of that rate (rad/s). One entry
#: per model of the registry (a test checks it).
EQUIVALENT_INPUT: dict[str, tuple[str, Any]] = {
    "sensor_offset": ("output_step", _equal),
    "sensor_drift": ("output_ramp", _equal),
    "sensor_stuck": ("output_ramp", lambda value, qd, v, tpv: -qd),
    "actuator_torque": ("torque", _equal),
    "amplifier_saturation": ("torque", lambda value, qd, v, tpv: tpv * (value - v)),
    "actuator_effectiveness": ("torque", lambda value, qd, v, tpv: (value - 1.0) * tpv * v),
    "joint_locked": ("impulse", lambda value, qd, v, tpv: qd),
}


@dataclass(frozen=True)
class SignatureTable:
    """Peak response of every residual channel to each fault over a window after its onset,
    divided by the channel's threshold.

    Attributes
    ----------
    faults : (fault model, joint 1-based, magnitude) per row.
    columns : (family, joint 1-based) per column.
    ratio : (rows, columns) peak |r| / threshold.
    onset, window : onset time and window length (s).
    source : ``"structure"`` (predicted) or ``"simulation"`` (measured).
    """

    faults: tuple[tuple[str, int, float], ...]
    columns: tuple[tuple[str, int], ...]
    ratio: np.ndarray
    onset: float
    window: float
    source: str

    def signature(self, level: float = 1.0) -> np.ndarray:
        """Boolean table: which channel crosses its threshold (× ``level``) for which fault."""
        return self.ratio > level

    def row(self, kind: str, joint: int) -> dict[tuple[str, int], float]:
        """The signature of the fault ``kind`` on ``joint`` (1-based): (family, channel) -> ratio."""
        for i, (k, j, _) in enumerate(self.faults):
            if k == kind and j == joint:
                return dict(zip(self.columns, self.ratio[i], strict=True))
        raise KeyError((kind, joint))

    def to_records(self) -> list[dict]:
        """The table as a list of dicts, one per (fault, joint, family, channel)."""
        out = []
        for i, (k, j, v) in enumerate(self.faults):
            rec: dict[str, Any] = {"fault_model": k, "joint": j, "value": v}
            for c, (fam, ch) in enumerate(self.columns):
                rec[f"{fam}_{ch}"] = float(self.ratio[i, c])
            out.append(rec)
        return out

    def to_dataframe(self):
        """The table as a pandas DataFrame (pandas optional)."""
        import pandas as pd  # optional dependency

        return pd.DataFrame.from_records(self.to_records()).set_index(["fault_model", "joint"])

    def to_markdown(self, level: float = 1.0) -> str:
        """The binary table: ``X`` where the channel crosses, ``.`` elsewhere."""
        fams = list(dict.fromkeys(f for f, _ in self.columns))
        head = "| fault | joint | " + " | ".join(fams) + " |"
        sep = "|---|---|" + "---|" * len(fams)
        lines = [head, sep]
        sig = self.signature(level)
        for i, (k, j, _) in enumerate(self.faults):
            cells = []
            for fam in fams:
                idx = [c for c, (f, _) in enumerate(self.columns) if f == fam]
                cells.append("".join("X" if sig[i, c] else "." for c in idx))
            lines.append(f"| {k} | {j} | " + " | ".join(cells) + " |")
        return "\n".join(lines)

    def agreement(self, measured: SignatureTable, decisive: float = 4.0) -> dict[str, Any]:
        """Check ``measured`` against this (predicted) table where the prediction is decisive:
        a predicted ratio ≥ ``decisive`` must be measured above 1, a predicted ratio ≤
        1/``decisive`` must be measured below 1; ratios in between are not judged.

        Returns ``{"checked", "agree", "disagreements": [(fault model, joint, family,
        channel, predicted, measured)]}``.
        """
        if measured.columns != self.columns:
            raise ValueError("agreement: the tables have different columns")
        rows_m = {(k, j): i for i, (k, j, _) in enumerate(measured.faults)}
        checked = agree = 0
        bad = []
        for i, (k, j, _) in enumerate(self.faults):
            if (k, j) not in rows_m:
                continue
            mi = rows_m[(k, j)]
            for c, (fam, ch) in enumerate(self.columns):
                p, m = float(self.ratio[i, c]), float(measured.ratio[mi, c])
                if p >= decisive:
                    ok = m > 1.0
                elif p <= 1.0 / decisive:
                    ok = m < 1.0
                else:
                    continue
                checked += 1
                agree += ok
                if not ok:
                    bad.append((k, j, fam, ch, p, m))
        return {"checked": checked, "agree": agree, "disagreements": bad}


def _faults_grid(
    kinds: Sequence[str], joints: Sequence[int], magnitudes: Mapping[str, float] | None
) -> list[tuple[str, int, float]]:
    mags = {k: m.nominal for k, m in FAULT_MODELS.items()}
    mags.update(magnitudes or {})
    return [(k, int(j), float(mags[k])) for k in kinds for j in joints]


def _columns(families: Sequence[str], n: int) -> tuple[tuple[str, int], ...]:
    return tuple((f, j) for f in families for j in range(1, n + 1))


def _step2(omega: float, t: float) -> float:
    """Unit-step response of ω²/(s + ω)² at t."""
    return 1.0 - (1.0 + omega * t) * math.exp(-omega * t)


def _ramp_peak(omega: float, window: float) -> float:
    """max over [0, W] of t e^(−ω t) (response of 1/(s + ω)² to a unit impulse)."""
    t = min(window, 1.0 / omega)
    return t * math.exp(-omega * t)


def structural_signatures(
    setup: FDISetup,
    thresholds: Thresholds,
    *,
    onset: float = 3.0,
    window: float = 0.02,
    kinds: Sequence[str] = tuple(FAULT_MODELS),
    joints: Sequence[int] | None = None,
    magnitudes: Mapping[str, float] | None = None,
    families: Sequence[str] = DETECTION_FAMILIES,
    state: OnsetState | None = None,
) -> SignatureTable:
    """The signature table predicted from the structure of the residual generators.

    Each generator is taken linearized at the closed loop's state at ``onset`` (a fault-free
    run, :func:`onset_state`), and each fault reduced to its equivalent input (module
    docstring): an unknown joint torque (actuator faults, a jam as the impulse that stops
    the joint), or an output step or ramp (sensor faults, a stuck encoder as the ramp −q̇_j t).
    The peak over ``window`` of each channel's response is divided by its threshold.
    """
    res = setup.residuals
    if res.nonlinear_observer is None or res.momentum_gain is None or res.bank is None:
        raise ValueError(
            "structural_signatures: needs the nonlinear observer, momentum residual and bank"
        )
    joints = list(range(1, setup.n + 1)) if joints is None else list(joints)
    st = onset_state(setup, onset) if state is None else state
    model = setup.residual_model or setup.robot
    n = setup.n
    M = model.motor_mass_matrix(st.q)
    Minv = np.linalg.inv(M)
    G = np.abs(model.gravity_jacobian(st.q))
    dM = model.mass_matrix_derivatives(st.q)  # [k, i, j] = ∂H_ij/∂q_k
    tpv = np.asarray(model.motors.torque_per_volt, dtype=float)
    ko, w = float(res.momentum_gain), float(res.nonlinear_observer)
    wb, ws = float(res.bank[0]), float(res.bank[1])
    inertial = bool(res.bank_inertial)
    W = float(window)
    rows = _faults_grid(kinds, joints, magnitudes)
    cols = _columns(families, n)
    out = np.zeros((len(rows), len(cols)))
    for i, (kind, j1, value) in enumerate(rows):
        j = j1 - 1
        resp = {f: np.zeros(n) for f in ("momentum", "innovation", "observer_bank")}
        form, size = EQUIVALENT_INPUT[kind]
        x = size(value, st.qd[j], st.v[j], tpv[j])
        if form == "torque":
            a = Minv[:, j] * x
            resp["momentum"][j] = abs(x) * (1.0 - math.exp(-ko * W))
            resp["innovation"] = np.abs(a) * _step2(w, W) / w**2
            if inertial:
                # the slow joint's own row: the torque reaches channel j as f / M_jj; channel k
                # only while the fast channels catch up, a pulse (M⁻¹ f)_k (1 + ω t) e^(−ω t)
                # of area 2 (M⁻¹ f)_k / ω into the slow channel
                resp["observer_bank"] = 2.0 * np.abs(a) / wb * _ramp_peak(ws, W)
                resp["observer_bank"][j] = abs(x) / M[j, j] * _step2(ws, W) / ws**2
            else:
                resp["observer_bank"] = np.abs(a) * _step2(ws, W) / ws**2
        elif form == "impulse":
            lam = x / Minv[j, j]
            dv = Minv[:, j] * lam  # velocity change of every joint at the jam
            resp["momentum"][j] = ko * abs(lam)
            resp["innovation"] = np.abs(dv) * _ramp_peak(w, W)
            if inertial:
                # observer j's row misses the jam's λ: a velocity error λ / M_jj; channel k the
                # velocity step dv_k until the fast channels have caught up, about 2 dv_k / ω
                resp["observer_bank"] = 2.0 * np.abs(dv) / wb
                resp["observer_bank"][j] = abs(lam) / M[j, j] * _ramp_peak(ws, W)
            else:
                resp["observer_bank"] = np.abs(dv) * _ramp_peak(ws, W)
        elif form == "output_step":
            # velocity-estimate pulse δ ω² t e^(−ω t): momentum K_O M e_j δ ω / e, its
            # centrifugal term ½ ∂M_jj/∂q_k ∫ v² dt = ½ ∂M_jj/∂q_k δ² ω / 4, and gravity G δ
            resp["momentum"] = (
                ko * np.abs(M[:, j]) * abs(x) * w / math.e
                + ko * 0.5 * np.abs(dM[:, j, j]) * x**2 * w / 4.0
                + G[:, j] * abs(x)
            )
            resp["innovation"][j] = abs(x)
            if inertial:  # the others track the step; their slow joints react by −M_kj/M_kk
                resp["observer_bank"] = np.abs(M[:, j] / np.diag(M)) * abs(x)
            resp["observer_bank"][j] = abs(x)
        else:  # output_ramp of rate x
            resp["momentum"] = ko * np.abs(M[:, j]) * abs(x)
            resp["innovation"][j] = abs(x) * _ramp_peak(w, W)
            if inertial:  # the others' slow joints: a velocity step −(M_kj/M_kk) x each
                resp["observer_bank"] = np.abs(M[:, j] / np.diag(M)) * abs(x) * _ramp_peak(ws, W)
            resp["observer_bank"][j] = abs(x) * _ramp_peak(ws, W)
        for c, (fam, ch) in enumerate(cols):
            out[i, c] = resp[fam][ch - 1] / thresholds.values[fam][ch - 1]
    return SignatureTable(tuple(rows), cols, out, float(onset), W, "structure")


def simulated_signatures(
    setup: FDISetup,
    thresholds: Thresholds,
    *,
    onset: float = 3.0,
    window: float = 0.02,
    kinds: Sequence[str] = tuple(FAULT_MODELS),
    joints: Sequence[int] | None = None,
    magnitudes: Mapping[str, float] | None = None,
    families: Sequence[str] = DETECTION_FAMILIES,
    seed: int = 1,
    threads: int = 0,
) -> SignatureTable:
    """The signature table measured in the closed loop: one seeded run per fault, peak |r| of
    every channel over [onset, onset + window] divided by its threshold."""
    joints = list(range(1, setup.n + 1)) if joints is None else list(joints)
    rows = _faults_grid(kinds, joints, magnitudes)
    cols = _columns(families, setup.n)
    faults = [Fault(k, j, float(onset), v) for k, j, v in rows]
    out = setup.run_batch([([f], seed) for f in faults], onset + window, threads=threads)
    ratio = np.zeros((len(rows), len(cols)))
    for i, o in enumerate(out):
        for c, (fam, ch) in enumerate(cols):
            ratio[i, c] = o["peak_after"][fam][ch - 1] / thresholds.values[fam][ch - 1]
    return SignatureTable(tuple(rows), cols, ratio, float(onset), float(window), "simulation")


#: The window (s) over which a mode's structural signature is predicted (that of
#: :func:`~faultarm.fdi.structural_signatures`' default): the channels that answer within it.
ISOLABILITY_WINDOW = 0.02


def failure_mode(run: Mapping[str, Any]) -> tuple[str, int, float, float]:
    """A run record's failure mode: (fault model, joint 1..n, magnitude, onset in s), the key
    of :func:`predicted_signatures`, :func:`detectable_modes` and :func:`isolable_modes`."""
    return (run["fault_model"], int(run["joint"]), float(run["value"]), float(run["onset"]))


def predicted_signatures(
    setup: FDISetup,
    thresholds: Thresholds,
    runs: Sequence[Mapping[str, Any]],
    *,
    horizon: float | None = None,
) -> dict[tuple[str, int, float, float], tuple[bool, ...]]:
    """The predicted signature of each failure mode (fault model, joint, magnitude, onset) of
    ``runs`` at its onset: which channels' predicted peak exceeds its threshold
    (:func:`~faultarm.fdi.structural_signatures`, the generators linearized at the fault-free
    closed loop's state at the onset). The peak is taken over ``ISOLABILITY_WINDOW`` (20 ms)
    after the onset, or, given the runs' length ``horizon`` (s), over the rest of the run."""
    modes = sorted({failure_mode(r) for r in runs if r["fault_model"] != "none"})
    states = {t: onset_state(setup, t) for t in sorted({m[3] for m in modes})}
    sigs: dict[tuple[str, int, float, float], tuple[bool, ...]] = {}
    for kind, j, v, onset in modes:
        window = ISOLABILITY_WINDOW if horizon is None else max(horizon - onset, ISOLABILITY_WINDOW)
        table = structural_signatures(
            setup,
            thresholds,
            onset=onset,
            window=window,
            kinds=[kind],
            joints=[j],
            magnitudes={kind: v},
            state=states[onset],
        )
        sigs[(kind, j, v, onset)] = tuple(bool(x) for x in table.signature()[0])
    return sigs


def detectable_modes(
    setup: FDISetup,
    thresholds: Thresholds,
    runs: Sequence[Mapping[str, Any]],
    *,
    horizon: float,
    signatures: Mapping[tuple, tuple[bool, ...]] | None = None,
) -> set[tuple[str, int, float, float]]:
    """The failure modes of ``runs`` that are structurally detectable: some channel's
    predicted response from the onset to the end of the run (``horizon``, the runs' length in
    s; :func:`predicted_signatures`) exceeds its threshold. A fault whose equivalent input is
    nil or below every threshold at its onset (a loss of effectiveness of a joint that carries
    almost no torque there, a jam or a stuck encoder at rest) is not: in the linearized
    generators no residual answers it. The prediction holds the equivalent input constant
    after the onset, so motion after it can still bring such a mode to an alarm, and a
    feedback that makes up a lost torque can keep a detectable one from it.
    ``signatures``: :func:`predicted_signatures` with that horizon, computed already."""
    sigs = (
        predicted_signatures(setup, thresholds, runs, horizon=horizon)
        if signatures is None
        else signatures
    )
    return {m for m, s in sigs.items() if any(s)}


def isolable_modes(
    setup: FDISetup,
    thresholds: Thresholds,
    runs: Sequence[Mapping[str, Any]],
    *,
    signatures: Mapping[tuple, tuple[bool, ...]] | None = None,
) -> set[tuple[str, int, float, float]]:
    """The failure modes (fault model, joint, magnitude, onset) of ``runs`` that are
    structurally isolable: at its onset, the mode's predicted signature over 20 ms
    (:func:`predicted_signatures`) is not empty and differs from the predicted signature of
    every mode of another class or joint at that onset, so that class and joint follow from
    which channels answer (modes of the same class and joint may share one).
    ``signatures``: computed already."""
    sigs = predicted_signatures(setup, thresholds, runs) if signatures is None else signatures
    out: set[tuple[str, int, float, float]] = set()
    for m, s in sigs.items():
        who = (fault_class(m[0]), m[1])
        if any(s) and all(
            s != t for mm, t in sigs.items() if mm[3] == m[3] and (fault_class(mm[0]), mm[1]) != who
        ):
            out.add(m)
    return out
