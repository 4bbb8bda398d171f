"""The paper's story, end to end, on the embedded reference robot ``paper5``.

:func:`run_paper` computes every result (nothing there draws or prints); :func:`write_outputs`
saves the figures, ``report.md``, ``report.html``, the arrays (``.npz``) and ``summary.json``.

Sections follow F. Noureddine, *Fault tolerance of robot manipulators*, AVCS 2004:
3.1 operating point, 3.2 linearization, 3.3 pole placement and observer, 3.3.1 the Fig. 3
scenario (joint 3's amplifier saturated at +5 V at t = 3 s), 4 accommodation of a locked joint 3;
and, beyond the paper, FDI on all joints and online accommodation. What the run shows is
described in ``docs/paper.md``.

Modules: :mod:`~faultarm.paper.constants` (the scenario's numbers), :mod:`~faultarm.paper.run`
(:func:`run_paper`, :class:`PaperRun`), :mod:`~faultarm.paper.summary` (``summary.json``),
:mod:`~faultarm.paper.report` (figures and reports).
"""

from faultarm.paper.constants import (
    FAULT_JOINT,
    FAULT_ONSET_S,
    FDI_ONSET_S,
    FDI_RUN_S,
    NPZ_EVERY,
    ONLINE_T_END_S,
    PAPER_ARM_TIME_S,
    SATURATION_V,
    SENSOR_FAULT_JOINT,
    SENSOR_OFFSET_RAD,
    T_END_S,
    THRESHOLD_MARGIN,
)
from faultarm.paper.report import figures, write_outputs
from faultarm.paper.run import PaperRun, run_paper
from faultarm.paper.summary import summary_rows

__all__ = [
    "run_paper",
    "PaperRun",
    "write_outputs",
    "figures",
    "summary_rows",
    "FAULT_ONSET_S",
    "T_END_S",
    "SATURATION_V",
    "FAULT_JOINT",
    "SENSOR_FAULT_JOINT",
    "SENSOR_OFFSET_RAD",
    "PAPER_ARM_TIME_S",
    "FDI_ONSET_S",
    "FDI_RUN_S",
    "NPZ_EVERY",
    "ONLINE_T_END_S",
    "THRESHOLD_MARGIN",
]
