"""Axes helpers shared by the figures: a new figure when no axes is given, equal 3D scaling."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure


def axes_3d(ax, fig_size=(6.0, 5.5)):
    """(figure, axes): ``ax`` and its figure, or a new figure with one 3D axes."""
    if ax is None:
        fig = Figure(figsize=fig_size, layout="constrained")
        ax = fig.add_subplot(projection="3d")
    return ax.figure, ax


def axes_2d(ax, fig_size=(6.0, 5.0)):
    """(figure, axes): ``ax`` and its figure, or a new figure with one axes."""
    if ax is None:
        fig = Figure(figsize=fig_size, layout="constrained")
        ax = fig.add_subplot()
    return ax.figure, ax


def equal_3d(ax, pts: np.ndarray) -> None:
    """Equal-aspect limits of a 3D axes around the points ``pts`` (k, 3), floor included."""
    lo = pts.min(axis=0)
    hi = pts.max(axis=0)
    c = 0.5 * (lo + hi)
    r = 0.5 * max(float((hi - lo).max()), 0.2) * 1.1
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(max(c[2] - r, min(0.0, lo[2])), c[2] + r)
    ax.set_box_aspect((1, 1, (ax.get_zlim()[1] - ax.get_zlim()[0]) / (2 * r)))
