"""Monte Carlo FDI campaigns: many seeded closed-loop runs, locally (rayon) or on Dask.

A campaign (:class:`CampaignSpec`) is the grid fault model × joint × magnitude × onset time ×
repeat, plus fault-free runs, each run with its own sensor-noise seed, on the scenario of
:class:`faultarm.fdi.FDISetup` (start at rest, move to the operating point, hold). Optionally
the residual generators use a model whose parameters are off by a given fraction
(:func:`faultarm.fdi.perturbed_robot`).

1. Thresholds come from fault-free calibration runs by the rule of :mod:`faultarm.fdi`
   (largest fault-free |r| over N runs, the motion included, times a margin, with a floor);
   the calibration seeds are a stream of their own.
2. The scenarios run in chunks through ``faultarm._core.run_batch`` (rayon, GIL released):
   locally, chunk after chunk with a progress bar; on Dask, one task per chunk, each calling
   ``run_batch`` on a worker. Every run is deterministic given its seed, and seeds depend only
   on the spec's seed and the scenario's index, so the local and the Dask runs give identical
   numbers, whatever the chunking.
3. :class:`CampaignResult` reduces the runs to metrics.

Metrics (per fault model and joint; :meth:`CampaignResult.table`)
-----------------------------------------------------------------
* a faulty run is *detected* when its first detection falls at or after the onset, *missed*
  without detection, *masked* when a false alarm came first (the core latches the first
  detection, so the fault's own detection is not observed); detection probability =
  detected / (detected + missed);
* false alarms: a detection in fault-free time (a fault-free run, or a faulty run before its
  onset). The false-alarm rate per hour = false alarms / hours of fault-free operation
  observed (each run up to its first alarm or onset); with no alarm the rate is 0 and
  ``false_alarm_rate_upper95_per_h`` = 3 / hours gives the one-sided 95 % bound (rule of
  three). The rate is a property of the decision, pooled over the whole campaign;
* detection delay = detection time − onset: median and 95th percentile (linear interpolation)
  over the detected runs;
* isolation accuracy = detected runs isolated to the right class and joint / detected runs;
  the confusion matrix counts true (class, joint) against isolated (class, joint), with
  ``none`` for a detected run the core did not isolate and ``missed`` for no detection.

ROC curves (:meth:`CampaignResult.roc`): every threshold times a scale s; a faulty run
counts as detected at s when some residual channel's peak after the onset exceeds s times its
threshold, a fault-free interval as a false alarm when its peak exceeds it (the hold time is 0
by default, so this is what the decision would do with the scaled thresholds).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import time
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from faultarm.fdi import (
    DETECTION_FAMILIES,
    NOMINAL_MAGNITUDES,
    THRESHOLD_MARGIN,
    FDISetup,
    Thresholds,
    calibration_seeds,
    fault_class,
    perturbed_robot,
    summary_events,
    thresholds_from_peaks,
)
from faultarm.robot import Robot
from faultarm.simulate import FAMILIES, FAULT_MODELS, Fault, Residuals

__all__ = [
    "CampaignSpec",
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

#: Fault-model parameter names as the FMECA records spell them.
PARAMETER_NAMES: dict[str, str | None] = {
    "sensor_offset": "offset",
    "sensor_drift": "rate",
    "sensor_stuck": None,
    "actuator_torque": "torque",
    "amplifier_saturation": "voltage",
    "actuator_effectiveness": "factor",
    "joint_locked": None,
}

_HOURS = 3600.0


# ------------------------------------------------------------------------------ spec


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
        :data:`faultarm.simulate.FAULT_MODELS`); models without a parameter take ``[0.0]``.
    onsets : onset times (s); ``onsets_by_model`` replaces them per fault model (e.g. a stuck
        encoder or a jam only during the motion, where they are observable).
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
        default_factory=lambda: {k: (v,) for k, v in NOMINAL_MAGNITUDES.items()}
    )
    onsets: tuple[float, ...] = (0.3, 3.0)
    onsets_by_model: Mapping[str, tuple[float, ...]] = field(
        default_factory=lambda: {"sensor_stuck": (0.3,), "joint_locked": (0.3,)}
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
            from faultarm.fmeca import load_fmeca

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
        if PARAMETER_NAMES[kind] is None:
            return (0.0,)
        m = self.magnitudes.get(kind)
        return (NOMINAL_MAGNITUDES[kind],) if m is None else tuple(m)

    def onsets_of(self, kind: str) -> tuple[float, ...]:
        """The onset times (s) used for the fault model ``kind``."""
        return tuple(self.onsets_by_model.get(kind, self.onsets))

    def scenarios(self) -> list[Scenario]:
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
            Scenario(i, k, j, float(v), float(t0), int(r), int(s))
            for i, ((k, j, v, t0, r), s) in enumerate(zip(cells, seeds, strict=True))
        ]


@dataclass(frozen=True)
class Scenario:
    """One run: a fault (or none), its onset, the repeat index and the sensor seed."""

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
        """The faults this scenario injects (none for a fault-free run)."""
        if self.fault_model is None:
            return []
        return [Fault(self.fault_model, int(self.joint), self.onset, self.value)]


def load_campaign_spec(path: str | Path) -> CampaignSpec:
    """Read a campaign spec file (TOML).

    Raises
    ------
    ScenarioError
        (a ``ValueError``) naming the file, the line where it can be told, and the key.
    """
    import re

    from faultarm.errors import ScenarioError

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such campaign file")
    try:
        return CampaignSpec.from_toml(path)
    except ScenarioError:
        raise
    except (ValueError, TypeError, KeyError) as e:
        msg = str(e).removeprefix("campaign spec: ")
        line = None
        m = re.search(r"\['(\w+)'", msg) or re.match(r"(\w+)", msg)
        if m:
            key = m.group(1)
            for k, raw in enumerate(path.read_text().splitlines(), start=1):
                if raw.split("#")[0].split("=")[0].strip() == key:
                    line = k
                    break
        where = f"{path}: line {line}" if line else f"{path}"
        raise ScenarioError(f"{where}: {msg}") from None


# ------------------------------------------------------------------------------ execution


def _run_chunk(
    setup: FDISetup,
    jobs: Sequence[tuple[int, list[Fault], int]],
    t_end: float,
    thresholds: Mapping[str, Any] | None,
    threads: int,
) -> list[tuple[int, dict]]:
    """One chunk: ``(index, faults, seed)`` jobs through ``run_batch``. Runs on Dask workers."""
    out = setup.run_batch(
        [(f, s) for _, f, s in jobs], t_end, thresholds=thresholds, threads=threads
    )
    return [(i, _plain(o)) for (i, _, _), o in zip(jobs, out, strict=True)]


def _plain(summary: dict) -> dict:
    """A core summary with plain Python types (peaks as lists)."""
    out = {
        "detection": summary["detection"],
        "isolation": summary["isolation"],
        "confirmed": summary.get("confirmed"),
        "crossings": int(summary["crossings"]),
        "t_end": float(summary["t_end"]),
        "lockstep": bool(summary.get("lockstep", False)),
    }
    for key in ("peak_before", "peak_after"):
        out[key] = {
            fam: None if v is None else [float(x) for x in np.asarray(v)]
            for fam, v in summary[key].items()
        }
    return out


class _Progress:
    def __init__(self, enabled: bool, total: int, label: str):
        self.bar = None
        if enabled and total:
            try:
                from rich.progress import (
                    BarColumn,
                    MofNCompleteColumn,
                    Progress,
                    TimeElapsedColumn,
                    TimeRemainingColumn,
                )

                self.bar = Progress(
                    "[progress.description]{task.description}",
                    BarColumn(),
                    MofNCompleteColumn(),
                    TimeElapsedColumn(),
                    TimeRemainingColumn(),
                    transient=True,
                )
                self.bar.start()
                self.task = self.bar.add_task(label, total=total)
            except ImportError:  # pragma: no cover - rich is a dependency
                self.bar = None

    def advance(self, k: int) -> None:
        if self.bar is not None:
            self.bar.advance(self.task, k)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _execute(
    setup: FDISetup,
    jobs: list[tuple[int, list[Fault], int]],
    t_end: float,
    thresholds: Mapping[str, Any] | None,
    *,
    chunk_size: int,
    threads: int,
    client=None,
    dask_threads: int = 1,
    progress: bool = True,
    label: str = "runs",
) -> list[dict]:
    chunks = [jobs[i : i + chunk_size] for i in range(0, len(jobs), chunk_size)]
    bar = _Progress(progress, len(jobs), label)
    results: dict[int, dict] = {}
    try:
        if client is None:
            for ch in chunks:
                for i, o in _run_chunk(setup, ch, t_end, thresholds, threads):
                    results[i] = o
                bar.advance(len(ch))
        else:
            from distributed import as_completed

            setup_f = client.scatter(setup, broadcast=True, hash=False)
            futures = [
                client.submit(_run_chunk, setup_f, ch, t_end, thresholds, dask_threads, pure=False)
                for ch in chunks
            ]
            for fut in as_completed(futures):
                part = fut.result()
                for i, o in part:
                    results[i] = o
                bar.advance(len(part))
    finally:
        bar.close()
    return [results[i] for i, _, _ in jobs]


def run_campaign(
    spec: CampaignSpec,
    *,
    dask_address: str | None = None,
    client=None,
    progress: bool = True,
    setup: FDISetup | None = None,
) -> CampaignResult:
    """Calibrate the thresholds, run every scenario of ``spec``, return the results.

    Parameters
    ----------
    spec : the campaign.
    dask_address : address of a Dask scheduler (``"tcp://host:8786"``): run there (a client is
        opened and closed here). ``client``: an existing ``distributed.Client`` instead. With
        neither, run locally with ``spec.threads`` rayon threads.
    progress : show a progress bar (rich).
    setup : the scenario (default ``spec.setup()``).

    The results are identical for the same spec whether run locally or on Dask.
    """
    own_client = None
    if client is None and dask_address is not None:
        from distributed import Client

        client = own_client = Client(dask_address)
    try:
        setup = spec.setup() if setup is None else setup
        t0 = time.perf_counter()
        kw = dict(
            chunk_size=spec.chunk_size,
            threads=spec.threads,
            client=client,
            dask_threads=spec.dask_threads,
            progress=progress,
        )
        cal_seeds = calibration_seeds(spec.seed, spec.calibration_runs)
        cal = _execute(
            setup,
            [(i, [], s) for i, s in enumerate(cal_seeds)],
            spec.calibration_t_end,
            None,
            label="calibration",
            **kw,
        )
        thr = thresholds_from_peaks(
            setup,
            [c["peak_before"] for c in cal],
            margin=spec.margin,
            floors=spec.floors,
            t_end=spec.calibration_t_end,
            seeds=cal_seeds,
        )
        scen = spec.scenarios()
        out = _execute(
            setup,
            [(s.index, s.faults(), s.seed) for s in scen],
            spec.duration,
            thr.for_decision(spec.families),
            label=spec.name,
            **kw,
        )
        wall = time.perf_counter() - t0
    finally:
        if own_client is not None:
            own_client.close()
    runs = [_run_record(s, o) for s, o in zip(scen, out, strict=True)]
    backend = "local" if client is None else "dask"
    return CampaignResult(spec=spec, thresholds=thr, runs=runs, wall_time_s=wall, backend=backend)


def _run_record(s: Scenario, o: Mapping[str, Any]) -> dict:
    ev = summary_events(o)
    det_t = ev["detection_t"]
    rec = {
        "index": s.index,
        "fault_model": s.fault_model or "none",
        "fault_class": fault_class(s.fault_model) if s.faulty else "none",
        "joint": s.joint if s.faulty else 0,
        "value": s.value,
        "onset": s.onset,
        "repeat": s.repeat,
        "seed": s.seed,
        "t_end": float(o["t_end"]),
        **ev,
        "crossings": int(o["crossings"]),
        # whether the run went four at a time in SIMD lanes: up to the batching, so not a
        # result (digest() leaves it out)
        "lockstep": bool(o.get("lockstep", False)),
    }
    if s.faulty:
        early = det_t < s.onset
        rec["outcome"] = "masked" if early else ("missed" if math.isnan(det_t) else "detected")
        rec["false_alarm"] = bool(early)
        rec["fault_free_time_s"] = min(det_t, s.onset) if early else s.onset
        rec["delay_s"] = det_t - s.onset if rec["outcome"] == "detected" else math.nan
        rec["isolation_correct"] = (
            rec["outcome"] == "detected"
            and ev["isolated_class"] == fault_class(s.fault_model)
            and ev["isolated_joint"] == s.joint
        )
    else:
        alarm = not math.isnan(det_t)
        rec["outcome"] = "false_alarm" if alarm else "quiet"
        rec["false_alarm"] = alarm
        rec["fault_free_time_s"] = det_t if alarm else float(o["t_end"])
        rec["delay_s"] = math.nan
        rec["isolation_correct"] = False
    rec["peak_before"] = o["peak_before"]
    rec["peak_after"] = o["peak_after"]
    return rec


# ------------------------------------------------------------------------------ results


def _percentile(x: Sequence[float], q: float) -> float:
    return float(np.percentile(np.asarray(x, dtype=float), q)) if len(x) else math.nan


def _label(cls: str | None, joint: int | None) -> str:
    if cls is None:
        return "none"
    return f"{cls} J{joint}"


@dataclass
class CampaignResult:
    """The runs of a campaign and the metrics derived from them.

    Attributes
    ----------
    spec : the campaign.
    thresholds : the calibrated thresholds.
    runs : one record per run (scenario, events, outcome, residual peaks before and after
        the onset per family and joint).
    wall_time_s : wall-clock time of the calibration and the runs (s).
    backend : ``"local"`` or ``"dask"``.
    """

    spec: CampaignSpec
    thresholds: Thresholds
    runs: list[dict]
    wall_time_s: float = math.nan
    backend: str = "local"

    # -------------------------------------------------------------- pooled numbers
    @property
    def faulty_runs(self) -> list[dict]:
        return [r for r in self.runs if r["fault_model"] != "none"]

    @property
    def fault_free_runs(self) -> list[dict]:
        return [r for r in self.runs if r["fault_model"] == "none"]

    def false_alarms(self) -> dict[str, float]:
        """Pooled false alarms: count, fault-free hours observed, rate and its 95 % bound."""
        n = sum(1 for r in self.runs if r["false_alarm"])
        hours = math.fsum(r["fault_free_time_s"] for r in self.runs) / _HOURS
        return {
            "false_alarms": n,
            "fault_free_hours": hours,
            "false_alarm_rate_per_h": n / hours if hours > 0 else math.nan,
            "false_alarm_rate_upper95_per_h": (3.0 if n == 0 else math.nan) / hours
            if hours > 0
            else math.nan,
            "fault_free_runs": len(self.fault_free_runs),
            "fault_free_runs_with_alarm": sum(1 for r in self.fault_free_runs if r["false_alarm"]),
        }

    def _cell_metrics(self, rows: list[dict], fa: Mapping[str, float]) -> dict[str, Any]:
        det = [r for r in rows if r["outcome"] == "detected"]
        missed = sum(1 for r in rows if r["outcome"] == "missed")
        masked = sum(1 for r in rows if r["outcome"] == "masked")
        delays = [r["delay_s"] for r in det]
        n_eff = len(det) + missed
        correct = sum(1 for r in det if r["isolation_correct"])
        return {
            "runs": len(rows),
            "detected": len(det),
            "missed": missed,
            "masked": masked,
            "detection_probability": len(det) / n_eff if n_eff else math.nan,
            "false_alarm_rate_per_h": fa["false_alarm_rate_per_h"],
            "delay_median_s": _percentile(delays, 50),
            "delay_p95_s": _percentile(delays, 95),
            "isolation_accuracy": correct / len(det) if det else math.nan,
            "isolated_correctly": correct,
        }

    def records(self, by_magnitude: bool = False) -> list[dict]:
        """Metrics per fault model and joint (and magnitude), as a list of dicts."""
        fa = self.false_alarms()
        groups: dict[tuple, list[dict]] = {}
        for r in self.faulty_runs:
            key = (r["fault_model"], r["joint"]) + ((r["value"],) if by_magnitude else ())
            groups.setdefault(key, []).append(r)
        out = []
        for key, rows in groups.items():
            rec: dict[str, Any] = {
                "fault_model": key[0],
                "fault_class": fault_class(key[0]),
                "joint": key[1],
            }
            if by_magnitude:
                pname = PARAMETER_NAMES[key[0]]
                rec["parameter"] = pname or ""
                rec["value"] = key[2]
            rec.update(self._cell_metrics(rows, fa))
            out.append(rec)
        return out

    @property
    def table(self):
        """Metrics per fault model and joint: a pandas DataFrame if pandas is installed, else a
        list of dicts."""
        return _frame(self.records())

    @property
    def table_by_magnitude(self):
        """Metrics per fault model, joint and magnitude (DataFrame or list of dicts)."""
        return _frame(self.records(by_magnitude=True))

    @property
    def runs_table(self):
        """One row per run without the peak arrays (DataFrame or list of dicts)."""
        return _frame(
            [{k: v for k, v in r.items() if not k.startswith("peak_")} for r in self.runs]
        )

    def to_csv(self, path: str | Path | None = None, *, by_magnitude: bool = False) -> str | None:
        """The metrics table as CSV: written to ``path``, or returned as text."""
        text = _csv(self.records(by_magnitude=by_magnitude))
        if path is None:
            return text
        Path(path).write_text(text)
        return None

    def save(self, directory: str | Path) -> dict[str, Path]:
        """Write ``table.csv``, ``table_by_magnitude.csv``, ``runs.csv`` and ``summary.json``."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        paths = {
            "table": d / "table.csv",
            "table_by_magnitude": d / "table_by_magnitude.csv",
            "runs": d / "runs.csv",
            "summary": d / "summary.json",
        }
        self.to_csv(paths["table"])
        self.to_csv(paths["table_by_magnitude"], by_magnitude=True)
        paths["runs"].write_text(
            _csv([{k: v for k, v in r.items() if not k.startswith("peak_")} for r in self.runs])
        )
        paths["summary"].write_text(json.dumps(self.summary(), indent=2, allow_nan=True))
        return paths

    # -------------------------------------------------------------- summary
    def summary(self) -> dict[str, Any]:
        """JSON-able summary: spec, thresholds, pooled numbers, per-cell metrics, confusion."""
        faulty = self.faulty_runs
        det = [r for r in faulty if r["outcome"] == "detected"]
        n_eff = len(det) + sum(1 for r in faulty if r["outcome"] == "missed")
        labels_t, labels_p, counts = self.confusion_matrix()
        return _jsonable(
            {
                "name": self.spec.name,
                "backend": self.backend,
                "wall_time_s": self.wall_time_s,
                "runs": len(self.runs),
                "simulated_s": math.fsum(r["t_end"] for r in self.runs),
                "spec": self.spec.to_dict(),
                "thresholds": self.thresholds.to_dict(),
                "overall": {
                    "faulty_runs": len(faulty),
                    "detected": len(det),
                    "missed": sum(1 for r in faulty if r["outcome"] == "missed"),
                    "masked": sum(1 for r in faulty if r["outcome"] == "masked"),
                    "detection_probability": len(det) / n_eff if n_eff else math.nan,
                    "isolation_accuracy": (
                        sum(1 for r in det if r["isolation_correct"]) / len(det)
                        if det
                        else math.nan
                    ),
                    "delay_median_s": _percentile([r["delay_s"] for r in det], 50),
                    "delay_p95_s": _percentile([r["delay_s"] for r in det], 95),
                    **self.false_alarms(),
                },
                "cells": self.records(),
                "cells_by_magnitude": self.records(by_magnitude=True),
                "confusion": {"true": labels_t, "isolated": labels_p, "counts": counts.tolist()},
                "digest": self.digest(),
            }
        )

    def digest(self) -> str:
        """SHA-256 of every run's scenario, events and peaks: equal digests, equal numbers
        (whether a run went in lockstep, which depends on the batching, is left out)."""
        h = hashlib.sha256()
        for r in self.runs:
            kept = {k: v for k, v in r.items() if k != "lockstep"}
            h.update(json.dumps(_jsonable(kept), sort_keys=True).encode())
        return h.hexdigest()

    def fmeca_records(self, by_magnitude: bool = True) -> list[dict]:
        """Records for :meth:`faultarm.fmeca.FMECAChart.with_measurements`: ``fault_model,
        joint, detection_probability, false_alarm_rate_per_h, delay_median_s, delay_p95_s,
        isolation_accuracy``, and the magnitude under the fault model's parameter name (e.g.
        ``offset``) when ``by_magnitude``."""
        out = []
        for r in self.records(by_magnitude=by_magnitude):
            rec = {
                k: r[k]
                for k in (
                    "fault_model",
                    "joint",
                    "detection_probability",
                    "false_alarm_rate_per_h",
                    "delay_median_s",
                    "delay_p95_s",
                    "isolation_accuracy",
                )
            }
            if by_magnitude and r["parameter"]:
                rec[r["parameter"]] = r["value"]
            if math.isnan(rec["detection_probability"]):
                continue  # every run masked: nothing measured
            out.append(rec)
        return out

    # -------------------------------------------------------------- confusion and ROC
    def confusion_matrix(self) -> tuple[list[str], list[str], np.ndarray]:
        """(true labels, isolated labels, counts): faulty runs by true (class, joint) against
        the core's isolation (class, joint), ``none`` (detected, not isolated) or ``missed``;
        masked runs are left out."""
        n = max(self.spec.joints) if self.spec.joints else 0
        js = range(1, n + 1)
        true_labels = [f"{c} J{j}" for c in ("sensor", "actuator") for j in js]
        pred_labels = [f"{c} J{j}" for c in ("sensor", "actuator", "unknown") for j in js] + [
            "none",
            "missed",
        ]
        counts = np.zeros((len(true_labels), len(pred_labels)), dtype=int)
        for r in self.faulty_runs:
            if r["outcome"] == "masked":
                continue
            t = true_labels.index(_label(r["fault_class"], r["joint"]))
            if r["outcome"] == "missed":
                p = pred_labels.index("missed")
            elif r["isolated_class"] is None:
                p = pred_labels.index("none")
            else:
                p = pred_labels.index(_label(r["isolated_class"], r["isolated_joint"]))
            counts[t, p] += 1
        return true_labels, pred_labels, counts

    def roc(
        self,
        families: Sequence[str] | None = None,
        scales: Sequence[float] | None = None,
        fault_models: Sequence[str] | None = None,
    ) -> dict[str, np.ndarray]:
        """Detection probability against false-alarm rate as every threshold is scaled.

        Parameters
        ----------
        families : residual families whose channels decide (default the spec's); give
            ``["luenberger"]`` for the paper's residual (thresholds from the same calibration).
        scales : threshold scale factors (default 40 values from 0.25 to 20, log-spaced).
        fault_models : faulty runs counted (default all).

        Returns
        -------
        dict with ``scale``, ``detection_probability``, ``false_alarm_rate_per_h`` and
        ``false_alarm_fraction`` (share of fault-free intervals with an alarm), one value per
        scale.
        """
        fams = list(self.spec.families if families is None else families)
        s = np.geomspace(0.25, 20.0, 40) if scales is None else np.asarray(scales, dtype=float)
        thr = self.thresholds.values

        def ratio(peaks: Mapping[str, Any]) -> float:
            m = 0.0
            for f in fams:
                p = peaks.get(f)
                if p is not None:
                    m = max(m, float(np.max(np.asarray(p) / thr[f])))
            return m

        faulty = [
            r for r in self.faulty_runs if fault_models is None or r["fault_model"] in fault_models
        ]
        after = np.array([ratio(r["peak_after"]) for r in faulty])
        before_all = np.array([ratio(r["peak_before"]) for r in self.runs])
        exposure = np.array(
            [r["t_end"] if r["fault_model"] == "none" else r["onset"] for r in self.runs]
        )
        hours = exposure.sum() / _HOURS
        pd = np.array([(after > x).mean() if len(after) else math.nan for x in s])
        fa_n = np.array([(before_all > x).sum() for x in s])
        return {
            "scale": s,
            "detection_probability": pd,
            "false_alarm_rate_per_h": fa_n / hours if hours > 0 else np.full(len(s), math.nan),
            "false_alarm_fraction": fa_n / max(len(self.runs), 1),
        }

    # -------------------------------------------------------------- figures
    def delay_figure(self, **kw):
        """See :func:`delay_figure`."""
        return delay_figure(self, **kw)

    def roc_figure(self, **kw):
        """See :func:`roc_figure`."""
        return roc_figure(self, **kw)

    def confusion_figure(self, **kw):
        """See :func:`confusion_figure`."""
        return confusion_figure(self, **kw)


def _frame(records: list[dict]):
    try:
        import pandas as pd
    except ImportError:
        return records
    return pd.DataFrame.from_records(records)


def _csv(records: list[dict]) -> str:
    buf = io.StringIO()
    if not records:
        return ""
    w = csv.DictWriter(buf, fieldnames=list(records[0].keys()), lineterminator="\n")
    w.writeheader()
    for r in records:
        w.writerow(
            {k: ("" if v is None else repr(v) if isinstance(v, float) else v) for k, v in r.items()}
        )
    return buf.getvalue()


def _jsonable(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return None if not math.isfinite(v) else v
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


# ------------------------------------------------------------------------------ figures


def example_run(
    result_or_spec: CampaignResult | CampaignSpec,
    fault: Fault | None = None,
    *,
    seed: int = 1,
    t_end: float | None = None,
    setup: FDISetup | None = None,
):
    """One recorded run of the campaign's scenario with its thresholds (default fault: the
    paper's +5 V saturation of joint 3's amplifier at 3 s). Returns (SimulationResult,
    thresholds dict)."""
    if isinstance(result_or_spec, CampaignResult):
        spec, thr = result_or_spec.spec, result_or_spec.thresholds
    else:
        spec, thr = result_or_spec, None
    setup = spec.setup() if setup is None else setup
    if thr is None:
        from faultarm.fdi import calibrate_thresholds

        thr = calibrate_thresholds(
            setup,
            n_runs=spec.calibration_runs,
            t_end=spec.calibration_t_end,
            seed=spec.seed,
            margin=spec.margin,
            floors=spec.floors,
            threads=spec.threads,
        )
    if fault is None:
        fault = Fault("amplifier_saturation", 3, min(3.0, 0.6 * spec.duration), 5.0)
    cl = setup.closed_loop([fault], seed=seed, thresholds=thr.for_decision(spec.families))
    cl.run(spec.duration if t_end is None else t_end)
    return cl.result(), {k: np.asarray(v) for k, v in thr.values.items()}


def example_residuals_figure(
    sim_result,
    thresholds: Mapping[str, Any],
    *,
    families: Sequence[str] = ("luenberger", "momentum", "innovation", "observer_bank"),
    onset: float | None = None,
    window: tuple[float, float] | None = None,
    title: str | None = None,
):
    """Residuals of one run, one panel per family, each channel divided by its threshold
    (so the threshold is ±1 on every panel); the onset and the detection marked."""
    from matplotlib.figure import Figure

    attr = {
        "luenberger": "r_luenberger",
        "momentum": "r_momentum",
        "innovation": "r_innovation",
        "observer_bank": "r_bank",
    }
    fams = [f for f in families if getattr(sim_result, attr[f]) is not None and f in thresholds]
    fig = Figure(figsize=(8.0, 2.2 * len(fams) + 0.6), layout="constrained")
    axes = fig.subplots(len(fams), 1, sharex=True, squeeze=False)[:, 0]
    t = sim_result.t
    sel = np.ones_like(t, dtype=bool) if window is None else (t >= window[0]) & (t <= window[1])
    for ax, fam in zip(axes, fams, strict=True):
        r = getattr(sim_result, attr[fam])[sel] / np.asarray(thresholds[fam])
        for j in range(r.shape[1]):
            ax.plot(t[sel], np.abs(r[:, j]), lw=0.9, label=f"joint {j + 1}")
        ax.axhline(1.0, color="k", ls="--", lw=0.8)
        ax.set_yscale("log")
        ax.set_ylim(1e-2, max(10.0, 2.0 * float(np.nanmax(np.abs(r))) if r.size else 10.0))
        ax.set_ylabel(f"|{fam}| / threshold")
        if onset is not None:
            ax.axvline(onset, color="k", ls=":", lw=1.0)
        det = sim_result.detection
        if det is not None:
            ax.axvline(det.t, color="tab:red", lw=0.9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=5, loc="upper left")
    axes[-1].set_xlabel("t (s)")
    iso = sim_result.isolation
    fig.suptitle(
        title
        or (
            "Residuals of an example run"
            + (
                f": detected {sim_result.detection.t:.4f} s, isolated {iso.kind} J{iso.joint}"
                if sim_result.detection is not None and iso is not None
                else ""
            )
        ),
        fontsize=10,
    )
    return fig


def delay_figure(result: CampaignResult, *, title: str | None = None):
    """Detection-delay distributions (ms, log scale) per fault model, one box per model with
    the individual delays over it."""
    from matplotlib.figure import Figure

    models = [m for m in result.spec.fault_models]
    data = [
        [
            1e3 * r["delay_s"]
            for r in result.faulty_runs
            if r["fault_model"] == m and r["outcome"] == "detected"
        ]
        for m in models
    ]
    keep = [i for i, d in enumerate(data) if d]
    fig = Figure(figsize=(8.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    if keep:
        ax.boxplot(
            [data[i] for i in keep], positions=range(len(keep)), widths=0.5, showfliers=False
        )
        rng = np.random.default_rng(0)
        for p, i in enumerate(keep):
            ax.scatter(p + rng.uniform(-0.15, 0.15, len(data[i])), data[i], s=6, alpha=0.5)
        ax.set_xticks(range(len(keep)), [models[i].replace("_", "\n") for i in keep], fontsize=8)
        ax.set_yscale("log")
    ax.set_ylabel("detection delay (ms)")
    ax.grid(alpha=0.3, axis="y")
    ax.set_title(title or f"Detection delays ({result.spec.name})")
    return fig


def roc_figure(
    result: CampaignResult,
    *,
    families: Sequence[Sequence[str]] | None = None,
    title: str | None = None,
):
    """ROC curves: detection probability against false-alarm rate (1/h) as the thresholds are
    scaled, for the decision's families together, the paper's residual alone, and each
    family alone; the operating point (scale 1) marked."""
    from matplotlib.figure import Figure

    sets = (
        [list(result.spec.families), ["luenberger"], *[[f] for f in result.spec.families]]
        if families is None
        else [list(f) for f in families]
    )
    fig = Figure(figsize=(6.5, 4.5), layout="constrained")
    ax = fig.add_subplot()
    hours = result.false_alarms()["fault_free_hours"]
    floor = 0.5 / hours if hours > 0 else 1e-3
    for fams in sets:
        if any(f not in result.thresholds.values for f in fams):
            continue
        roc = result.roc(
            families=fams, scales=np.concatenate([np.geomspace(0.25, 20.0, 40), [1.0]])
        )
        far = np.maximum(roc["false_alarm_rate_per_h"], floor)
        line = ax.plot(far[:-1], roc["detection_probability"][:-1], lw=1.2, label=" + ".join(fams))[
            0
        ]
        ax.plot(far[-1:], roc["detection_probability"][-1:], "o", color=line.get_color())
    ax.set_xscale("log")
    ax.set_xlabel(f"false alarms per hour (rates of 0 drawn at {floor:.3g})")
    ax.set_ylabel("detection probability")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or "ROC as the thresholds scale (dots: calibrated thresholds)")
    return fig


def confusion_figure(result: CampaignResult, *, title: str | None = None):
    """Confusion matrix: true (class, joint) rows against isolated (class, joint) columns."""
    from matplotlib.figure import Figure

    t_lab, p_lab, c = result.confusion_matrix()
    cols = [i for i, lab in enumerate(p_lab) if c[:, i].any() or not lab.startswith("unknown")]
    c = c[:, cols]
    p_lab = [p_lab[i] for i in cols]
    fig = Figure(figsize=(0.45 * len(p_lab) + 2.5, 0.45 * len(t_lab) + 1.8), layout="constrained")
    ax = fig.add_subplot()
    ax.imshow(np.log1p(c), cmap="Blues", aspect="auto")
    for i in range(c.shape[0]):
        for j in range(c.shape[1]):
            if c[i, j]:
                ax.text(j, i, str(c[i, j]), ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(p_lab)), p_lab, rotation=60, ha="right", fontsize=7)
    ax.set_yticks(range(len(t_lab)), t_lab, fontsize=7)
    ax.set_xlabel("isolated")
    ax.set_ylabel("true")
    ax.set_title(title or "Isolation confusion matrix", fontsize=10)
    return fig
