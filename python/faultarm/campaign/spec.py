"""What a campaign runs: :class:`CampaignSpec` (the grid of faults, the scenario, the residual
generators, the threshold rule, the execution settings), its spec file (:func:`load_campaign_spec`)
and :class:`CampaignRun`, one run of the grid with its seed.

The grid is fault model × joint × magnitude × onset time × repeat, plus fault-free runs, on the
scenario of :class:`faultarm.fdi.FDISetup` (start at rest, move to the operating point, hold).
Every run gets its own sensor-noise seed, derived from the spec's seed and the run's index only,
so the numbers do not depend on the chunking nor on where the runs execute. The fault models,
their parameters and nominal magnitudes are those of the registry
(:data:`faultarm.faults.FAULT_MODELS`).
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from faultarm.errors import ScenarioError
from faultarm.faults import FAULT_MODELS, Fault
from faultarm.fdi import DETECTION_FAMILIES, THRESHOLD_MARGIN, FDISetup, perturbed_robot
from faultarm.fmeca import load_fmeca
from faultarm.robot import Robot
from faultarm.simulation import FAMILIES, Residuals
from faultarm.tomlfile import first_line_of, where

#: Onset times (s) of the default grid.
DEFAULT_ONSETS: tuple[float, ...] = (0.3, 3.0)


@dataclass(frozen=True)
class CampaignSpec:
    """What a campaign runs. Every field has a default; :meth:`from_toml` reads a spec file
    (see ``faultarm/models/campaign_example.toml``).

    Attributes
    ----------
    name : a label.
    seed : master seed; run seeds and calibration seeds derive from it.
    duration : length of every run (s).
    fault_models, joints (1-based) : the grid's fault types and joints.
    magnitudes : fault model -> magnitudes (the model's parameter, see
        :data:`faultarm.faults.FAULT_MODELS`; default its nominal magnitude); models without
        a parameter take ``[0.0]``.
    onsets : onset times (s); ``onsets_by_model`` replaces them per fault model (default: the
        faults that need motion to show, a stuck encoder or a jam, only at the first onset,
        during the motion, where they are observable).
    cells : explicit (fault model, joint, magnitude) cells instead of the grid
        ``fault_models × joints × magnitudes`` (see :meth:`from_fmeca`); None: the grid.
    repeats : seeded noise realisations per grid cell.
    fault_free_runs : fault-free runs (false-alarm statistics).
    robot, start, operating_point, dt, counts_per_rev, noise_counts : the scenario
        (:meth:`faultarm.fdi.FDISetup.default`).
    nonlinear_observer, momentum_gain, bank, velocity_source : residual generators
        (:class:`faultarm.simulate.Residuals`).
    parameter_error : relative error of the model the residual generators use (0.05: 5 %),
        ``parameter_error_seed`` its signs.
    calibration_runs, calibration_duration (default ``duration``), margin, floors : the
        threshold rule.
    families : residual families taking part in the decision.
    hold, isolation_window : decision settings (s).
    threads : rayon threads for local runs (0: all cores); ``dask_threads`` per Dask task.
    chunk_size : scenarios per ``run_batch`` call (and per Dask task).
    """

    name: str = "campaign"
    seed: int = 0
    duration: float = 5.0
    fault_models: tuple[str, ...] = tuple(FAULT_MODELS)
    joints: tuple[int, ...] = (1, 2, 3, 4, 5)
    magnitudes: Mapping[str, tuple[float, ...]] = field(
        default_factory=lambda: {k: (m.nominal,) for k, m in FAULT_MODELS.items()}
    )
    onsets: tuple[float, ...] = DEFAULT_ONSETS
    onsets_by_model: Mapping[str, tuple[float, ...]] = field(
        default_factory=lambda: {
            k: DEFAULT_ONSETS[:1] for k, m in FAULT_MODELS.items() if m.needs_motion
        }
    )
    cells: tuple[tuple[str, int, float], ...] | None = None
    repeats: int = 1
    fault_free_runs: int = 20
    robot: str = "paper5"
    start: str | tuple[float, ...] = "home"
    operating_point: str | tuple[float, ...] = "operating_point"
    dt: float = 1e-4
    counts_per_rev: float = 4000.0
    noise_counts: float = 0.5
    nonlinear_observer: float | None = 1000.0
    momentum_gain: float | None = 50.0
    bank: tuple[float, float, int] | None = (200.0, 10.0, 5)
    velocity_source: str = "nonlinear_observer"
    parameter_error: float = 0.0
    parameter_error_seed: int = 0
    calibration_runs: int = 20
    calibration_duration: float | None = None
    margin: float = THRESHOLD_MARGIN
    floors: Mapping[str, float | str] = field(default_factory=dict)
    families: tuple[str, ...] = DETECTION_FAMILIES
    hold: float = 0.0
    isolation_window: float = 2e-3
    threads: int = 0
    dask_threads: int = 1
    chunk_size: int = 16

    def __post_init__(self):
        for k in self.fault_models:
            if k not in FAULT_MODELS:
                raise ValueError(
                    f"campaign spec: fault_models: unknown fault model {k!r}; known: {', '.join(FAULT_MODELS)}"
                )
        for c in self.cells or ():
            if len(c) != 3 or c[0] not in FAULT_MODELS:
                raise ValueError(
                    f"campaign spec: cells: expected (fault model, joint, magnitude), got {c!r}"
                )
        for k in list(self.magnitudes) + list(self.onsets_by_model):
            if k not in FAULT_MODELS:
                raise ValueError(f"campaign spec: unknown fault model {k!r}")
        for f in self.families:
            if f not in FAMILIES:
                raise ValueError(
                    f"campaign spec: families: unknown residual {f!r}; known: {', '.join(FAMILIES)}"
                )
        for name in ("duration", "dt"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"campaign spec: {name} must be positive, got {v}")
        if self.repeats < 1 or self.chunk_size < 1 or self.calibration_runs < 1:
            raise ValueError("campaign spec: repeats, chunk_size and calibration_runs must be >= 1")
        if self.fault_free_runs < 0:
            raise ValueError("campaign spec: fault_free_runs must be >= 0")

    # -------------------------------------------------------------- reading
    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> CampaignSpec:
        """From a flat dict, or the sectioned structure of a spec file ([campaign], [scenario],
        [residuals], [thresholds], [decision], [faults], [faults.magnitudes],
        [faults.onsets_by_model], [execution])."""
        flat: dict[str, Any] = {}
        sections = {
            "campaign",
            "scenario",
            "residuals",
            "thresholds",
            "decision",
            "faults",
            "execution",
        }
        renames = {
            ("thresholds", "runs"): "calibration_runs",
            ("thresholds", "duration"): "calibration_duration",
            ("faults", "models"): "fault_models",
            ("residuals", "bank"): "bank",
        }
        for k, v in d.items():
            if k in sections and isinstance(v, Mapping):
                for kk, vv in v.items():
                    flat[renames.get((k, kk), kk)] = vv
            else:
                flat[k] = v
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(flat) - known)
        if unknown:
            raise ValueError(f"campaign spec: unknown keys {unknown}; known: {sorted(known)}")
        tup = lambda x: tuple(x) if isinstance(x, (list, tuple)) else (x,)  # noqa: E731
        for k in ("fault_models", "joints", "onsets", "families"):
            if k in flat:
                flat[k] = tup(flat[k])
        if "joints" in flat:
            flat["joints"] = tuple(int(j) for j in flat["joints"])
        if "onsets" in flat:
            flat["onsets"] = tuple(float(t) for t in flat["onsets"])
        for k in ("magnitudes", "onsets_by_model"):
            if k in flat:
                flat[k] = {m: tuple(float(x) for x in tup(v)) for m, v in flat[k].items()}
        for k in ("start", "operating_point"):
            if isinstance(flat.get(k), list):
                flat[k] = tuple(float(x) for x in flat[k])
        if isinstance(flat.get("bank"), list):
            b = flat["bank"]
            flat["bank"] = (float(b[0]), float(b[1]), int(b[2]))
        for k in ("nonlinear_observer", "momentum_gain", "bank"):
            if flat.get(k) in ("none", "off", False):
                flat[k] = None
        if flat.get("calibration_duration") in ("none", 0):
            flat["calibration_duration"] = None
        if "floors" in flat:
            flat["floors"] = dict(flat["floors"])
        if flat.get("cells") is not None:
            flat["cells"] = tuple((str(c[0]), int(c[1]), float(c[2])) for c in flat["cells"])
        return cls(**flat)

    @classmethod
    def from_fmeca(cls, chart=None, **kw) -> CampaignSpec:
        """The campaign an FMECA chart asks for: one cell per distinct simulated fault and
        magnitude of ``chart`` (default :func:`faultarm.fmeca.load_fmeca`), other fields from
        ``kw``."""
        if chart is None:
            chart = load_fmeca()
        cells = []
        for sc in chart.simulated_scenarios():
            vals = list(sc["parameters"].values())
            cells.append((sc["fault_model"], int(sc["joint"]), float(vals[0]) if vals else 0.0))
        kw.setdefault("name", "fmeca")
        kw.setdefault("fault_models", tuple(dict.fromkeys(c[0] for c in cells)))
        kw.setdefault("joints", tuple(sorted({c[1] for c in cells})))
        return cls(cells=tuple(cells), **kw)

    @classmethod
    def from_toml(cls, text_or_path: str | Path) -> CampaignSpec:
        """From TOML text or a path to a spec file."""
        if isinstance(text_or_path, Path) or (
            "\n" not in text_or_path and Path(text_or_path).suffix == ".toml"
        ):
            p = Path(text_or_path)
            if not p.exists():
                raise FileNotFoundError(f"{p}: no such campaign spec")
            text = p.read_text()
        else:
            text = text_or_path
        return cls.from_dict(tomllib.loads(text))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able flat dict (round trip with :meth:`from_dict`)."""
        d = asdict(self)
        d["magnitudes"] = {k: list(v) for k, v in self.magnitudes.items()}
        d["onsets_by_model"] = {k: list(v) for k, v in self.onsets_by_model.items()}
        for k, v in list(d.items()):
            if isinstance(v, tuple):
                d[k] = list(v)
        d["floors"] = dict(self.floors)
        if self.cells is not None:
            d["cells"] = [list(c) for c in self.cells]
        return d

    # -------------------------------------------------------------- derived
    @property
    def calibration_t_end(self) -> float:
        return (
            self.duration if self.calibration_duration is None else float(self.calibration_duration)
        )

    def residuals(self) -> Residuals:
        """The residual generators of the spec."""
        return Residuals(
            nonlinear_observer=self.nonlinear_observer,
            momentum_gain=self.momentum_gain,
            velocity_source=self.velocity_source,
            bank=self.bank,
        )

    def setup(self) -> FDISetup:
        """The scenario every run shares (plant, controller, sensors, residual generators)."""
        robot = Robot.load(self.robot)
        res_model = (
            perturbed_robot(robot, self.parameter_error, self.parameter_error_seed)
            if self.parameter_error > 0
            else None
        )
        return FDISetup.default(
            robot,
            start=self.start if isinstance(self.start, str) else list(self.start),
            operating_point=self.operating_point
            if isinstance(self.operating_point, str)
            else list(self.operating_point),
            dt=self.dt,
            residuals=self.residuals(),
            counts_per_rev=self.counts_per_rev,
            noise_counts=self.noise_counts,
            residual_model=res_model,
            hold=self.hold,
            isolation_window=self.isolation_window,
        )

    def magnitudes_of(self, kind: str) -> tuple[float, ...]:
        """The magnitudes swept for the fault model ``kind``."""
        model = FAULT_MODELS[kind]
        if model.parameter is None:
            return (0.0,)
        m = self.magnitudes.get(kind)
        return (model.nominal,) if m is None else tuple(m)

    def onsets_of(self, kind: str) -> tuple[float, ...]:
        """The onset times (s) used for the fault model ``kind``."""
        return tuple(self.onsets_by_model.get(kind, self.onsets))

    def scenarios(self) -> list[CampaignRun]:
        """Every run of the campaign, in a fixed order, with its seed."""
        grid = (
            [
                (k, j, v)
                for k in self.fault_models
                for j in self.joints
                for v in self.magnitudes_of(k)
            ]
            if self.cells is None
            else [tuple(c) for c in self.cells]
        )
        cells = []
        for kind, j, v in grid:
            for t0 in self.onsets_of(kind):
                if not t0 < self.duration:
                    raise ValueError(
                        f"campaign spec: onset {t0} s of {kind} is not before the end of the run ({self.duration} s)"
                    )
                for r in range(self.repeats):
                    cells.append((kind, int(j), float(v), t0, r))
        cells += [(None, None, 0.0, math.inf, r) for r in range(self.fault_free_runs)]
        seeds = np.random.SeedSequence([int(self.seed), 1]).generate_state(
            len(cells), dtype=np.uint32
        )
        return [
            CampaignRun(i, k, j, float(v), float(t0), int(r), int(s))
            for i, ((k, j, v, t0, r), s) in enumerate(zip(cells, seeds, strict=True))
        ]


@dataclass(frozen=True)
class CampaignRun:
    """One run of a campaign: a fault (or none), its onset, the repeat index and the sensor seed.

    Not a :class:`faultarm.scenario.Scenario` (a scenario file's closed-loop run): a row of
    the campaign's grid, which :func:`faultarm.campaign.run_campaign` hands to the core in
    batches.
    """

    index: int
    fault_model: str | None
    joint: int | None
    value: float
    onset: float
    repeat: int
    seed: int

    @property
    def faulty(self) -> bool:
        return self.fault_model is not None

    def faults(self) -> list[Fault]:
        """The faults this run injects (none for a fault-free run)."""
        if self.fault_model is None:
            return []
        return [Fault(self.fault_model, int(self.joint), self.onset, self.value)]


#: The former name of :class:`CampaignRun`, kept for one release.
Scenario = CampaignRun


def load_campaign_spec(path: str | Path) -> CampaignSpec:
    """Read a campaign spec file (TOML).

    Raises
    ------
    ScenarioError
        (a ``ValueError``) naming the file, the line where it can be told, and the key.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such campaign file")
    try:
        return CampaignSpec.from_toml(path)
    except ScenarioError:
        raise
    except (ValueError, TypeError, KeyError) as e:
        msg = str(e).removeprefix("campaign spec: ")
        m = re.search(r"\['(\w+)'", msg) or re.match(r"(\w+)", msg)
        line = first_line_of(path.read_text(), m.group(1)) if m else None
        raise ScenarioError(f"{where(path, line)}: {msg}") from None
