"""Time series of a simulation: residuals against time (the paper's Fig. 3), joint
trajectories and voltages.

The functions read the arrays of a result duck-typed (``t``, ``q``, ``v_applied``, the residual
arrays, ``detection``): anything shaped like :class:`faultarm.simulation.SimulationResult` draws.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

_RESIDUAL_UNITS = {
    "r_luenberger": ("paper's residual y − ŷ", "rad"),
    "r_momentum": ("momentum residual", "N m"),
    "r_innovation": ("nonlinear-observer innovation", "rad"),
    "r_bank": ("observer-bank residual", "rad"),
}


def residual_figure(
    result,
    *,
    residual: str = "r_luenberger",
    joints: Sequence[int] | None = None,
    threshold=None,
    onset: float | None = None,
    title: str | None = None,
    ax=None,
):
    """Residuals against time (the paper's Fig. 3): one line per joint (1-based labels), the
    threshold, the fault onset and the detection marked.

    Parameters
    ----------
    result : SimulationResult.
    residual : which residual array of the result to draw.
    joints : joints to draw (1-based), default all.
    threshold : scalar or (n,) threshold drawn as dashed lines (same units).
    onset : fault onset (s) to mark.
    """
    r = getattr(result, residual)
    if r is None:
        raise ValueError(f"residual_figure: the result has no {residual}")
    if ax is None:
        fig = Figure(figsize=(7.5, 4.0), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    name, unit = _RESIDUAL_UNITS.get(residual, (residual, ""))
    n = r.shape[1]
    sel = range(1, n + 1) if joints is None else joints
    thr = None if threshold is None else np.broadcast_to(np.asarray(threshold, dtype=float), (n,))
    for j in sel:
        line = ax.plot(result.t, r[:, j - 1], lw=1.0, label=f"joint {j}")[0]
        if thr is not None:
            ax.axhline(thr[j - 1], color=line.get_color(), ls="--", lw=0.7)
            ax.axhline(-thr[j - 1], color=line.get_color(), ls="--", lw=0.7)
    if onset is not None:
        ax.axvline(onset, color="k", ls=":", lw=1.0, label=f"fault onset {onset:g} s")
    det = getattr(result, "detection", None)
    if det is not None:
        ax.axvline(
            det.t,
            color="tab:red",
            lw=1.0,
            label=f"detected {det.t:.4f} s ({det.kind}, joint {det.joint})",
        )
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"{name} ({unit})")
    ax.set_title(title or f"{name[0].upper()}{name[1:]} against time")
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    ax.grid(alpha=0.3)
    return fig


def trajectory_figure(result, *, title: str | None = None, q_ref=None):
    """Joint positions (deg) and applied voltages (V) against time, one line per joint."""
    fig = Figure(figsize=(7.5, 6.0), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    n = result.q.shape[1]
    for j in range(n):
        line = ax1.plot(result.t, np.degrees(result.q[:, j]), lw=1.0, label=f"q{j + 1}")[0]
        if q_ref is not None:
            ax1.axhline(math.degrees(q_ref[j]), color=line.get_color(), ls=":", lw=0.7)
        ax2.plot(result.t, result.v_applied[:, j], lw=1.0, label=f"v{j + 1}")
    ax1.set_ylabel("joint angle (deg)")
    ax2.set_ylabel("applied voltage (V)")
    ax2.set_xlabel("t (s)")
    ax1.legend(fontsize=7, ncol=5)
    ax2.legend(fontsize=7, ncol=5)
    for a in (ax1, ax2):
        a.grid(alpha=0.3)
    ax1.set_title(title or "Joint trajectories and voltages")
    return fig
