"""The reduced workspace of an arm with locked joints, against the healthy one."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.patches import Patch

from faultarm.plotting._axes import axes_2d

if TYPE_CHECKING:
    from faultarm.kinematics import WorkspaceSlice


def plot_reduced_workspace(ws: WorkspaceSlice, *, ax=None, target=None, title: str | None = None):
    """The reduced workspace in the arm plane against the healthy one.

    Parameters
    ----------
    ws : WorkspaceSlice
        From :func:`faultarm.kinematics.reduced_workspace`.
    target : (float, float), optional
        A point (radial distance, height) (m) to mark.

    Returns
    -------
    matplotlib.figure.Figure
        Healthy set light grey, reduced set blue, areas in the legend.
    """
    fig, ax = axes_2d(ax, (6.5, 6.0))
    ext = ws.extent
    img = np.zeros(ws.healthy.shape + (4,))
    img[ws.healthy] = (0.75, 0.75, 0.75, 1.0)
    img[ws.reduced] = (0.20, 0.40, 0.80, 1.0)
    ax.imshow(img, origin="lower", extent=ext, interpolation="nearest")
    lk = ", ".join(f"joint {j} at {math.degrees(a):.1f}°" for j, a in ws.locked.items())
    handles = [
        Patch(color=(0.75, 0.75, 0.75), label=f"healthy: {ws.healthy_area:.3f} m²"),
        Patch(
            color=(0.20, 0.40, 0.80),
            label=f"{lk or 'reduced'}: {ws.reduced_area:.3f} m² ({100 * ws.area_ratio:.0f} %)",
        ),
    ]
    (sh,) = ax.plot([ws.shoulder[0]], [ws.shoulder[1]], "ko", ms=5, label="joint 2")
    handles.append(sh)
    if target is not None:
        (tg,) = ax.plot([target[0]], [target[1]], "rx", ms=10, mew=2, label="target")
        handles.append(tg)
    ax.axhline(0.0, color="0.4", lw=1)
    ax.set_xlabel("radial distance in the arm plane (m)")
    ax.set_ylabel("height (m)")
    ax.set_aspect("equal")
    ax.legend(handles=handles, loc="lower left", fontsize=8)
    ax.set_title(title or f"Reduced workspace (pitch free, cell {ws.cell * 100:.0f} cm)")
    return fig
