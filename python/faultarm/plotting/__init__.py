"""Figures of faultarm: the arm (configurations, reduced workspace) and time series of a
simulation (residuals as the paper's Fig. 3, joint trajectories and voltages).

Every function builds a :class:`matplotlib.figure.Figure` directly (no ``pyplot``, no global
state, safe with the Agg backend and in worker processes) and returns it; save it with
``fig.savefig("arm.png", dpi=150)``, or let a notebook display it. Functions that take an
``ax`` draw into that axes instead and return its figure. The figures draw what they are
given; the numbers come from :mod:`faultarm.kinematics`, the robot's forward kinematics and the
results of the layers above, which import this package, never the reverse.

Lengths are metres, angles radians in the arguments and degrees in the labels.

Modules: :mod:`~faultarm.plotting.arm` (the arm at a configuration),
:mod:`~faultarm.plotting.timeseries` (residuals, trajectories),
:mod:`~faultarm.plotting.workspace` (the reduced workspace).
"""

from faultarm.plotting.arm import (
    plot_arm,
    plot_arm_3d,
    plot_arm_side,
    plot_configuration_overlay,
    plot_locked_case,
    plot_operating_point,
)
from faultarm.plotting.timeseries import residual_figure, trajectory_figure
from faultarm.plotting.workspace import plot_reduced_workspace

__all__ = [
    "plot_arm",
    "plot_arm_3d",
    "plot_arm_side",
    "plot_configuration_overlay",
    "plot_operating_point",
    "plot_locked_case",
    "plot_reduced_workspace",
    "residual_figure",
    "trajectory_figure",
]
