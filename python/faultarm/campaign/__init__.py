"""Monte Carlo FDI campaigns: many seeded closed-loop runs, locally (rayon) or on Dask.

A campaign (:class:`CampaignSpec`) is the grid fault model × joint × magnitude × onset time ×
repeat, plus fault-free runs, each run with its own sensor-noise seed, on the scenario of
:class:`faultarm.fdi.FDISetup` (start at rest, move to the operating point, hold). Optionally
the residual generators use a model whose parameters are off by a given fraction
(:func:`faultarm.fdi.perturbed_robot`). :func:`run_campaign` calibrates the thresholds and runs
the grid; :class:`CampaignResult` reduces the runs to metrics. The definitions of the metrics
and a worked example are in ``docs/campaigns.md``.

Modules: :mod:`~faultarm.campaign.spec` (what runs), :mod:`~faultarm.campaign.execution` (how
it runs), :mod:`~faultarm.campaign.result` (the metrics), :mod:`~faultarm.campaign.figures`.
"""

from faultarm.campaign.execution import run_campaign
from faultarm.campaign.figures import (
    confusion_figure,
    delay_figure,
    example_residuals_figure,
    example_run,
    roc_figure,
)
from faultarm.campaign.result import CampaignResult
from faultarm.campaign.spec import CampaignRun, CampaignSpec, Scenario, load_campaign_spec
from faultarm.faults import FAULT_MODELS as _FAULT_MODELS

#: Fault model -> the name of its parameter (None without one), from the registry; kept for
#: one release: read :data:`faultarm.faults.FAULT_MODELS` instead.
PARAMETER_NAMES: dict[str, str | None] = {k: m.parameter for k, m in _FAULT_MODELS.items()}

__all__ = [
    "CampaignSpec",
    "CampaignRun",
    "Scenario",
    "CampaignResult",
    "run_campaign",
    "load_campaign_spec",
    "example_run",
    "example_residuals_figure",
    "delay_figure",
    "roc_figure",
    "confusion_figure",
]
