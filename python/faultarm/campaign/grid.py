"""The mismatch grid: FDI measured where the plant and the residual generators' model differ.

A grid (:class:`GridSpec`) is, on each arm, model error × Coulomb friction in the plant ×
residual model × decision; each cell is a campaign (:func:`~faultarm.campaign.run_campaign`,
the core's ``run_batch``) of a :class:`~faultarm.campaign.CampaignSpec` with the cell's
mismatch (:class:`faultarm.variants.Mismatch`):

* model error e: the residual model's inertial and motor parameters off by e
  (:func:`~faultarm.variants.perturbed_robot`, seed ``parameter_error_seed``);
* plant friction ``none`` (the robot file's Coulomb friction removed) or ``published`` (the
  robot file's, which for puma560 are the published Coulomb pairs; an arm whose file has no
  Coulomb friction, such as paper5, has no ``published`` column of its own: its cells are
  those of ``none``, reported with ``same_as``);
* residual model ``nominal`` (the plant's friction, the parameter error), ``friction_unmodelled``
  (the parameter error, no Coulomb and no viscous friction) or ``identified`` (the hook
  ``identify(prior, data)``, by default :func:`identify_robot`: the prior is the nominal
  residual model with the plant's drive constants, the data the plant's fault-free runs
  along an exciting trajectory, :func:`excitation_data`; ``identify=None``: the plant's exact
  model, the cell marked ``identified: pending``);
* decision ``fixed`` (thresholds calibrated by the campaign's rule), ``adaptive`` (the
  envelope) or ``sequential`` (the CUSUM at the spec's stated false-alarm rate, by default one
  per 100 h), each calibrated on the cell's own calibration runs; ``decision_rules`` (a
  ``DecisionRule`` by name) overrides one.

Per cell: detection probability, over every faulty run and over the structurally detectable
failure modes (:func:`~faultarm.fdi.detectable_modes`), isolation accuracy (class and joint) over the
structurally isolable ones (:func:`~faultarm.fdi.isolable_modes`), false alarms per hour of fault-free
operation, median and 95th-percentile delay, the ROC curve (threshold scale), and the cost.
The target cells (model error ``target_error``, plant friction ``published``) run
``target_fault_free_hours`` of fault-free operation. ``docs/mismatch.md`` describes it.
"""

from __future__ import annotations

import math
import time
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from faultarm.campaign.execution import DecisionRule, run_campaign
from faultarm.campaign.result import CampaignResult, _jsonable
from faultarm.campaign.spec import GRID_KEYS, CampaignSpec
from faultarm.errors import ScenarioError
from faultarm.faults import fault_class
from faultarm.fdi import FDISetup, Thresholds, detectable_modes, failure_mode, isolable_modes
from faultarm.robot import Robot
from faultarm.simulation import SimulationResult
from faultarm.tomlfile import FileContext, KeyProblem, check, read_text
from faultarm.variants import perturbed_robot

__all__ = [
    "GridSpec",
    "GridCell",
    "GridResult",
    "run_grid",
    "cell_metrics",
    "fault_free_data",
    "excitation_data",
    "identify_robot",
    "identification_prior",
    "total_cost",
    "roc_figure",
    "error_figure",
]

#: Identification hook: (prior model, the plant's fault-free recorded runs along an exciting
#: trajectory) -> the identified robot, or (robot, a note for the cell).
Identify = Callable[[Robot, list[SimulationResult]], "Robot | tuple[Robot, str]"]

_GRID: dict[str, Any] = {k.name: k for k in GRID_KEYS}


@dataclass(frozen=True)
class GridSpec:
    """What the mismatch grid runs.

    Attributes
    ----------
    base : the campaign every cell runs (fault grid, scenario, residual generators, threshold
        rule, execution); its robot and mismatch keys are set per cell.
    robots : the arms (embedded names or robot files).
    model_errors : parameter errors of the residual model (fractions).
    plant_friction : ``"none"`` and/or ``"published"``.
    residual_models : ``"nominal"``, ``"friction_unmodelled"``, ``"identified"``.
    decisions : ``"fixed"``, ``"adaptive"``, ``"sequential"``.
    target_error, target_fault_free_hours : the cells with this model error and the
        published friction run at least this much fault-free operation (h).
    identification_runs : fault-free recorded runs given to the identification hook.
    joints : the joints of the fault grid on every arm (None: each arm's every joint; the
        base spec's own ``[faults] joints`` is not used, the arms differ).
    """

    base: CampaignSpec = field(default_factory=CampaignSpec)
    robots: tuple[str, ...] = _GRID["robots"].default
    model_errors: tuple[float, ...] = _GRID["model_errors"].default
    plant_friction: tuple[str, ...] = _GRID["plant_friction"].default
    residual_models: tuple[str, ...] = _GRID["residual_models"].default
    decisions: tuple[str, ...] = _GRID["decisions"].default
    target_error: float = _GRID["target_error"].default
    target_fault_free_hours: float = _GRID["target_fault_free_hours"].default
    identification_runs: int = _GRID["identification_runs"].default
    joints: tuple[int, ...] | None = None

    def __post_init__(self):
        if not isinstance(self.base, CampaignSpec):
            raise ScenarioError(f"grid: base: expected a CampaignSpec, got {self.base!r}")
        for name, key in _GRID.items():
            if name == "joints" and self.joints is None:
                continue
            try:
                v = check(key, getattr(self, name))
            except KeyProblem as e:
                raise ScenarioError(f"grid spec: key `grid.{name}`: {e}") from None
            object.__setattr__(self, name, v)

    @classmethod
    def from_toml(cls, path: str | Path) -> GridSpec:
        """A grid spec file: a campaign spec (:func:`~faultarm.campaign.load_campaign_spec`)
        with a ``[grid]`` section (``GRID_KEYS``). Errors name the
        file, the line and the key (ScenarioError)."""
        p = Path(path)
        if not p.exists():
            raise FileNotFoundError(f"{p}: no such grid spec file")
        text = read_text(p, "grid spec", ScenarioError)
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ScenarioError(f"{p}: not valid TOML: {e}") from None
        ctx = FileContext(str(p), text)
        grid = data.pop("grid", {})
        if not isinstance(grid, Mapping):
            raise ctx.error("grid", "expected a table [grid]")
        values = {}
        for k, v in grid.items():
            key = _GRID.get(k)
            if key is None:
                raise ctx.error(k, f"unknown key; known in [grid]: {', '.join(_GRID)}", "grid")
            try:
                values[k] = check(key, v)
            except KeyProblem as e:
                raise ctx.error(k, str(e), "grid") from None
        base = CampaignSpec.from_dict(data, source=str(p), text=text, base=p.parent)
        robots = values.get("robots")
        if robots is not None:  # relative to the file, as the campaign's own robot
            from faultarm.campaign.spec import _resolve_robot

            values["robots"] = tuple(_resolve_robot(r, p.parent) for r in robots)
        return cls(base=base, **values)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict: the grid's keys and the base campaign spec's flat dict."""
        d = {k: list(v) if isinstance(v, tuple) else v for k, v in self.__dict__.items()}
        d["base"] = self.base.to_dict()
        return d


# ------------------------------------------------------------------------------ cells


@dataclass
class GridCell:
    """One cell of the grid: its coordinates, its status, its campaign and metrics."""

    robot: str
    model_error: float
    plant_friction: str
    residual_model: str
    decision: str
    status: str = "run"  # "run", "pending: <why>", "same_as: <cell>"
    note: str = ""
    result: CampaignResult | None = None
    metrics: dict[str, Any] = field(default_factory=dict)
    roc: dict[str, list[float]] = field(default_factory=dict)
    cost: dict[str, float] = field(default_factory=dict)
    #: The arm's structurally isolable modes (fault model, joint, magnitude, onset).
    isolable: list[tuple] = field(default_factory=list)
    #: The arm's structurally detectable modes (fault model, joint, magnitude, onset).
    detectable: list[tuple] = field(default_factory=list)
    #: The residual model an ``identified`` cell ran (None for the others).
    model: Robot | None = None

    @property
    def key(self) -> tuple:
        """(robot, model error, plant friction, residual model, decision)."""
        return (
            self.robot,
            self.model_error,
            self.plant_friction,
            self.residual_model,
            self.decision,
        )

    def label(self) -> str:
        """The cell in words (the name of its campaign)."""
        return (
            f"{self.robot} e={100 * self.model_error:g}% plant={self.plant_friction} "
            f"model={self.residual_model} decision={self.decision}"
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict: coordinates, status, metrics, ROC, cost, isolable and
        detectable modes."""
        return {
            "robot": self.robot,
            "model_error": self.model_error,
            "plant_friction": self.plant_friction,
            "residual_model": self.residual_model,
            "decision": self.decision,
            "status": self.status,
            "note": self.note,
            "metrics": self.metrics,
            "roc": self.roc,
            "cost": self.cost,
            "isolable_modes": [list(m) for m in self.isolable],
            "detectable_modes": [list(m) for m in self.detectable],
            "thresholds": None if self.result is None else self.result.thresholds.to_dict(),
            # the adaptive envelope's or the CUSUM's calibration on the cell's runs
            "calibration": None if self.result is None else self.result.calibration,
        }


def _has_coulomb(robot: Robot) -> bool:
    return bool(np.any(np.asarray(robot.motors.coulomb_friction) != 0))


def _percentile(x: Sequence[float], q: float) -> float:
    return float(np.percentile(np.asarray(x, dtype=float), q)) if len(x) else math.nan


def cell_metrics(
    result: CampaignResult, isolable: set[tuple], detectable: set[tuple] | None = None
) -> dict[str, Any]:
    """The grid's numbers of one campaign: detection probability over every faulty run, over
    the structurally detectable modes' runs (``detectable``; None: every faulty run) and over
    the isolable modes' runs, isolation accuracy (class and joint) over the detected runs
    of the isolable modes, false alarms per hour of fault-free operation (pooled, as
    :meth:`CampaignResult.false_alarms`), median and 95th-percentile delay over the detected
    runs. Each a count over the campaign's run records."""
    faulty = result.faulty_runs
    mode = failure_mode

    def pd(rows):
        det = sum(1 for r in rows if r["outcome"] == "detected")
        missed = sum(1 for r in rows if r["outcome"] == "missed")
        return det, missed, (det / (det + missed) if det + missed else math.nan)

    det_all, missed_all, pd_all = pd(faulty)
    det_rows = faulty if detectable is None else [r for r in faulty if mode(r) in detectable]
    det_det, missed_det, pd_det = pd(det_rows)
    iso_rows = [r for r in faulty if mode(r) in isolable]
    det_iso, missed_iso, pd_iso = pd(iso_rows)
    detected_iso = [r for r in iso_rows if r["outcome"] == "detected"]
    correct = sum(1 for r in detected_iso if r["isolation_correct"])
    class_ok = sum(1 for r in detected_iso if r["isolated_class"] == fault_class(r["fault_model"]))
    delays = [r["delay_s"] for r in faulty if r["outcome"] == "detected"]
    fa = result.false_alarms()
    return {
        "faulty_runs": len(faulty),
        "detected": det_all,
        "missed": missed_all,
        "masked": sum(1 for r in faulty if r["outcome"] == "masked"),
        "detection_probability": pd_all,
        "detectable_modes": len({mode(r) for r in det_rows}),
        "detectable_runs": len(det_rows),
        "detectable_detected": det_det,
        "detectable_missed": missed_det,
        "detection_probability_detectable": pd_det,
        "isolable_modes": len(isolable),
        "isolable_runs": len(iso_rows),
        "isolable_detected": det_iso,
        "detection_probability_isolable": pd_iso,
        "isolated_correctly": correct,
        "isolation_accuracy": correct / len(detected_iso) if detected_iso else math.nan,
        "isolation_class_accuracy": class_ok / len(detected_iso) if detected_iso else math.nan,
        "delay_median_s": _percentile(delays, 50),
        "delay_p95_s": _percentile(delays, 95),
        "false_alarms": fa["false_alarms"],
        "fault_free_hours": fa["fault_free_hours"],
        "false_alarm_rate_per_h": fa["false_alarm_rate_per_h"],
        "false_alarm_rate_upper95_per_h": fa["false_alarm_rate_upper95_per_h"],
        "fault_free_runs": fa["fault_free_runs"],
        "fault_free_runs_with_alarm": fa["fault_free_runs_with_alarm"],
    }


# ------------------------------------------------------------------------------ running


def fault_free_data(setup: FDISetup, runs: int, t_end: float, seed: int) -> list[SimulationResult]:
    """``runs`` fault-free recorded runs of the set-up's plant (t, q, y, commands, ...) under
    its regulator; seeds from ``seed``. (A regulator run does not excite every base
    parameter: the identification takes :func:`excitation_data`.)"""
    seeds = np.random.SeedSequence([int(seed), 0x1DE]).generate_state(runs, dtype=np.uint32)
    return [setup.closed_loop([], seed=int(s)).run(t_end) for s in seeds]


#: The grid's identification experiment (docs/mismatch.md): an exciting Fourier trajectory
#: (harmonics, period s, margin rad, SLSQP iterations), its length (s), recorded every k-th
#: step, the positions' filter cut-off (Hz; 2 kHz and 80 Hz bring the PUMA's stick-slip
#: within the estimates' deviations, docs/identification.md).
EXCITATION = {"harmonics": 3, "period": 5.0, "margin": 0.15, "maxiter": 15}
EXCITATION_SECONDS = 20.0
EXCITATION_RECORD_EVERY = 5
IDENTIFICATION_CUTOFF = 80.0
#: Random states at which a non-physical identified robot's mass matrix must be positive
#: definite to stand in (:func:`identify_robot`).
MASS_MATRIX_CHECKS = 200


def excitation_data(setup: FDISetup, prior: Robot, runs: int, seed: int) -> list[SimulationResult]:
    """``runs`` fault-free runs of the set-up's *plant* along an exciting trajectory
    (:func:`~faultarm.identification.optimize_excitation` on the prior, Coulomb columns
    free; ``ClosedLoop(reference=...)`` with a design made on the prior at the trajectory's
    start), ``EXCITATION_SECONDS`` each, recorded every
    ``EXCITATION_RECORD_EVERY`` steps; encoder seeds from ``seed``."""
    from faultarm.design import design
    from faultarm.identification import optimize_excitation
    from faultarm.simulation import ClosedLoop

    traj = optimize_excitation(prior, coulomb=True, **EXCITATION).trajectory
    d = design(prior, traj.q0, dt=setup.design.dt)
    seeds = np.random.SeedSequence([int(seed), 0xE1C]).generate_state(runs, dtype=np.uint32)
    return [
        ClosedLoop(
            setup.robot,
            d,
            traj.start(),
            sensors=replace(setup.sensors, seed=int(s)),
            reference=traj,
            record_every=EXCITATION_RECORD_EVERY,
            end_stops=False,
        ).run(EXCITATION_SECONDS)
        for s in seeds
    ]


def identify_robot(
    prior: Robot, data: Sequence[SimulationResult], *, hold: float
) -> tuple[Robot, str]:
    """The grid's default identification: :meth:`Robot.identify` of the first run (``hold``
    the controller's step, Coulomb friction identified on every joint,
    ``IDENTIFICATION_CUTOFF``) and a note of what stands in.

    When no physical robot holds the estimate (``result.robot`` None), the minimum-norm
    correction of the prior (``nearest_parameters``,
    the base parameters equal to the estimate) is taken without the physicality projection,
    if its mass matrix is positive definite at ``MASS_MATRIX_CHECKS`` random states
    within the limits; otherwise the prior stands. The note says which."""
    from faultarm.identification.estimate import free_parameters, random_states
    from faultarm.identification.identified import (
        nearest_parameters,
        parameter_scales,
        robot_dict,
    )

    out = prior.identify(data[0], hold=hold, cutoff=IDENTIFICATION_CUTOFF, coulomb=True)
    head = (
        f"identified from {EXCITATION_SECONDS:g} s of excitation: {out.base.r} base "
        f"parameters, cond {out.condition_number:.3g}"
    )
    if out.robot is not None:
        moved = ", moved in the null space to a physical robot" if out.moved_in_null_space else ""
        return out.robot, head + moved
    p0, _ = prior.dynamic_parameters()
    free = free_parameters(prior, True)
    p = nearest_parameters(out.base.matrix(), out.estimate, p0, free, parameter_scales(p0, prior.n))
    why = f"no physical robot ({out.robot_error.split(':')[0]})"
    try:
        spec, _ = robot_dict(prior, p, physical=False)
        model = type(prior).from_dict(spec, f"{prior.source} identified (not physical)")
    except Exception as e:  # noqa: BLE001 - any refusal: the prior stands, said in the note
        return prior, f"{head}; {why}, the minimum-norm correction refused ({e}): the prior stands"
    p_model, _ = model.dynamic_parameters()
    off = float(np.max(np.abs(out.base.of(p_model) - out.estimate) / out.std))
    q, _, _ = random_states(prior, MASS_MATRIX_CHECKS, seed=1)
    smallest = min(float(np.linalg.eigvalsh(model.mass_matrix(qk))[0]) for qk in q)
    if not smallest > 0:
        return prior, (
            f"{head}; {why}, the minimum-norm correction's mass matrix is not positive "
            f"definite (smallest eigenvalue {smallest:.3g}): the prior stands"
        )
    return model, (
        f"{head}; {why}: the minimum-norm correction without the physicality projection, "
        f"non-PSD inertias about the centre of mass clipped (base parameters within "
        f"{off:.2g} std of the estimate; mass matrix positive definite at "
        f"{MASS_MATRIX_CHECKS} random states, smallest eigenvalue {smallest:.3g} kg m^2)"
    )


def identification_prior(plant: Robot, model: Robot) -> Robot:
    """The prior of an ``identified`` cell: the cell's nominal residual model ``model`` with
    the plant's drive constants (gear ratio, torque constant, amplifier gain), which the
    identification takes as known (docs/identification.md) and the grid takes as measured:
    an error in N K_c K scales its joint's torques, which no base parameter absorbs."""
    spec = model.to_dict()
    for jp, jm in zip(plant.to_dict()["joints"], spec["joints"], strict=True):
        for k in ("gear_ratio", "torque_constant", "amplifier_gain"):
            if k in jp["motor"]:
                jm["motor"][k] = jp["motor"][k]
    return type(model).from_dict(spec, f"{model.source} (drive constants measured)")


#: The rule of each built-in decision of the grid (``CampaignSpec.rule``).
BUILTIN_DECISIONS = {"fixed": "fixed", "adaptive": "adaptive", "sequential": "cusum"}


@dataclass
class GridResult:
    """Every cell of a grid, and its cost."""

    spec: GridSpec
    cells: list[GridCell]
    wall_time_s: float = math.nan

    def cell(self, robot, model_error, plant_friction, residual_model, decision) -> GridCell:
        """The cell at these coordinates (KeyError if the grid has none)."""
        for c in self.cells:
            if c.key == (robot, model_error, plant_friction, residual_model, decision):
                return c
        raise KeyError((robot, model_error, plant_friction, residual_model, decision))

    def summary(self) -> dict[str, Any]:
        """JSON-able: the grid spec, every cell (metrics, ROC, status, cost) and the total
        cost."""
        return _jsonable(
            {
                "spec": self.spec.to_dict(),
                "wall_time_s": self.wall_time_s,
                "cost": total_cost(self.cells),
                "cells": [c.to_dict() for c in self.cells],
            }
        )

    def runs_csv(self) -> str:
        """Every run of every cell that ran (its coordinates, then the campaign's run record
        without the residual peaks), as CSV: the counts of the table can be redone from it."""
        import csv
        import io

        buf = io.StringIO()
        w = None
        for c in self.cells:
            if c.result is None:
                continue
            iso = {tuple(m) for m in c.isolable}
            dete = {tuple(m) for m in c.detectable}
            for r in c.result.runs:
                row = {
                    "robot": c.robot,
                    "model_error": c.model_error,
                    "plant_friction": c.plant_friction,
                    "residual_model": c.residual_model,
                    "decision": c.decision,
                    **{k: v for k, v in r.items() if not k.startswith("peak_")},
                    "isolable": r["fault_model"] != "none" and failure_mode(r) in iso,
                    "detectable": r["fault_model"] != "none" and failure_mode(r) in dete,
                }
                if w is None:
                    w = csv.DictWriter(buf, fieldnames=list(row), lineterminator="\n")
                    w.writeheader()
                w.writerow(row)
        return buf.getvalue()

    def table_markdown(self) -> str:
        """The measured table (Markdown), one row per cell."""
        head = (
            "arm",
            "model error",
            "plant Coulomb",
            "residual model",
            "decision",
            "P_D",
            "P_D (detectable)",
            "isolation (class and joint)",
            "false alarms / h (fault-free h)",
            "median / p95 delay (ms)",
            "status",
        )
        rows = []
        for c in self.cells:
            m = c.metrics
            where = (
                c.robot,
                f"{100 * c.model_error:g} %",
                c.plant_friction,
                c.residual_model,
                c.decision,
            )
            if not m:
                rows.append((*where, *[""] * (len(head) - len(where) - 1), c.status))
                continue
            fa = m["false_alarm_rate_per_h"]
            fa_text = (
                f"0 (< {m['false_alarm_rate_upper95_per_h']:.2g}, {m['fault_free_hours']:.2f} h)"
                if m["false_alarms"] == 0
                else f"{fa:.3g} ({m['false_alarms']} in {m['fault_free_hours']:.2f} h)"
            )
            rows.append(
                (
                    *where,
                    f"{m['detection_probability']:.2f} ({m['detected']}/"
                    f"{m['detected'] + m['missed']})",
                    f"{m['detection_probability_detectable']:.2f} ({m['detectable_detected']}/"
                    f"{m['detectable_detected'] + m['detectable_missed']})",
                    f"{m['isolation_accuracy']:.2f} ({m['isolated_correctly']}/"
                    f"{m['isolable_detected']})",
                    fa_text,
                    f"{1e3 * m['delay_median_s']:.1f} / {1e3 * m['delay_p95_s']:.1f}",
                    c.status + (f"; {c.note}" if c.note else ""),
                )
            )
        out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        out += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(out) + "\n"


def total_cost(cells: Sequence[GridCell]) -> dict[str, float]:
    """Runs, simulated seconds and steps, wall time and wall time per simulated step, summed
    over the cells that ran."""
    ran = [c for c in cells if c.cost]
    runs = sum(c.cost["runs"] for c in ran)
    sim = math.fsum(c.cost["simulated_s"] for c in ran)
    steps = sum(c.cost["steps"] for c in ran)
    wall = math.fsum(c.cost["wall_time_s"] for c in ran)
    return {
        "cells_run": len(ran),
        "runs": runs,
        "simulated_s": sim,
        "steps": steps,
        "wall_time_s": wall,
        "wall_per_step_us": 1e6 * wall / steps if steps else math.nan,
    }


def _cell_spec(grid: GridSpec, cell: GridCell, robot: Robot) -> CampaignSpec:
    """The campaign of a cell: the base spec on the cell's robot with its mismatch and, for a
    target cell, enough fault-free runs for ``target_fault_free_hours``."""
    base = grid.base
    kw: dict[str, Any] = {
        "robot": cell.robot,
        "name": cell.label(),
        "plant_coulomb": "exact" if cell.plant_friction == "published" else "none",
        "model_coulomb": "exact",
        "model_viscous": "exact",
        "parameter_error": cell.model_error,
        "joints": None if grid.joints is None else tuple(j for j in grid.joints if j <= robot.n),
    }
    if cell.residual_model == "friction_unmodelled":
        kw["model_coulomb"] = kw["model_viscous"] = "none"
    if cell.residual_model == "identified":  # the model is set by the hook (or the plant's)
        kw["parameter_error"] = 0.0
    target = (
        math.isclose(cell.model_error, grid.target_error) and cell.plant_friction == "published"
    ) or (
        # an arm without published Coulomb friction: its "none" column stands for it
        math.isclose(cell.model_error, grid.target_error)
        and cell.plant_friction == "none"
        and not _has_coulomb(robot)
    )
    if target and grid.target_fault_free_hours > 0:
        # the faulty runs' time before their onsets counts too; the fault-free runs alone
        # give the hours asked for
        need = math.ceil(grid.target_fault_free_hours * 3600.0 / base.duration - 1e-9)
        kw["fault_free_runs"] = max(base.fault_free_runs, need)
    return replace(base, **kw)


def _exact_structure(
    grid: GridSpec, nominal: Robot, cell: GridCell, setup: FDISetup, result: CampaignResult
) -> tuple[set[tuple], set[tuple]]:
    """The arm's structurally isolable and detectable modes, always on the exact model with
    the plant without Coulomb friction (the cell at 0 %, ``none``, ``nominal``; calibrated
    here when the grid's first cell is another), so that every grid counts the same modes."""
    if (
        cell.model_error == 0
        and cell.residual_model == "nominal"
        and (cell.plant_friction == "none" or not _has_coulomb(nominal))
    ):
        return _structure(setup, result.thresholds, result.runs, result.spec.duration)
    from faultarm.fdi import calibrate_thresholds

    exact = GridCell(cell.robot, 0.0, "none", "nominal", "fixed")
    spec = replace(_cell_spec(grid, exact, nominal), rule="fixed")
    setup0 = spec.setup()
    thr = calibrate_thresholds(
        setup0,
        n_runs=spec.calibration_runs,
        t_end=spec.calibration_t_end,
        seed=spec.seed,
        margin=spec.margin,
        floors=spec.floors,
    )
    return _structure(setup0, thr, result.runs, result.spec.duration)


def _structure(
    setup: FDISetup, thr: Thresholds, runs, horizon: float
) -> tuple[set[tuple], set[tuple]]:
    return (
        isolable_modes(setup, thr, runs),
        detectable_modes(setup, thr, runs, horizon=horizon),
    )


def run_grid(
    grid: GridSpec,
    *,
    identify: Identify | None | str = "default",
    decision_rules: Mapping[str, DecisionRule] | None = None,
    progress: bool = True,
    log: Callable[[str], None] | None = None,
) -> GridResult:
    """Run every cell of ``grid`` (in the core's batch, cell after cell).

    Parameters
    ----------
    identify : the identification: ``identify(prior, data)`` with the cell's nominal residual
        model (the parameter error on the plant) given the plant's drive constants
        (:func:`identification_prior`) and the plant's fault-free runs along an exciting
        trajectory (:func:`excitation_data`), returning the residual model of the
        ``identified`` cells (or it and a note). ``"default"``: :func:`identify_robot`.
        None: those cells use the plant's exact model and are marked ``identified: pending``.
    decision_rules : decision name -> ``DecisionRule``,
        overriding the built-in ones (``BUILTIN_DECISIONS``: ``adaptive`` the envelope
        of :func:`~faultarm.fdi.calibrate_adaptive`, ``sequential`` the CUSUM of
        :func:`~faultarm.fdi.calibrate_cusum` at the spec's stated mean time between false
        alarms, default 100 h; each calibrated on the cell's own calibration runs); a
        decision with neither is marked pending.
    progress : the campaigns' progress bars. ``log``: called with a line per cell.
    """
    rules: dict[str, DecisionRule | None] = {"fixed": None, **dict(decision_rules or {})}
    if identify == "default":
        identify = identify_robot
    elif isinstance(identify, str):
        raise ScenarioError(
            f"grid: identify: expected a function, 'default' or None, got {identify!r}"
        )
    t_start = time.perf_counter()
    cells: list[GridCell] = []
    for name in grid.robots:
        nominal = Robot.load(name)
        coulomb = _has_coulomb(nominal)
        isolable: set | None = None
        detectable: set = set()
        done: dict[tuple, GridCell] = {}
        for pf in grid.plant_friction:
            for e in grid.model_errors:
                for rm in grid.residual_models:
                    for dn in grid.decisions:
                        cell = GridCell(name, float(e), pf, rm, dn)
                        cells.append(cell)
                        if dn not in rules and dn not in BUILTIN_DECISIONS:
                            cell.status = f"pending: no {dn} decision rule yet"
                            continue
                        if pf == "published" and not coulomb and "none" in grid.plant_friction:
                            cell.status = "same_as: plant_friction none"
                            cell.note = f"{nominal.name}'s robot file has no Coulomb friction"
                            twin = done.get((float(e), "none", rm, dn))
                            if twin is not None:
                                cell.metrics, cell.roc = twin.metrics, twin.roc
                            continue
                        spec = _cell_spec(grid, cell, nominal)
                        rule = rules.get(dn)
                        if dn not in rules:  # a built-in rule, calibrated by the campaign
                            spec = replace(spec, rule=BUILTIN_DECISIONS[dn])
                            if dn == "sequential":
                                cell.note = (
                                    f"CUSUM stated at one false alarm per {spec.cusum_mtbfa_h:g} h"
                                )
                        if rm == "identified" and identify is None:
                            cell.status = "identified: pending"
                            cell.note = "; ".join(
                                x for x in (cell.note, "the plant's exact model stands in") if x
                            )
                            hours = spec.fault_free_runs * spec.duration / 3600.0
                            twin = next(
                                (c for k, c in done.items() if k[1:] == (pf, rm, dn) and c.metrics),
                                None,
                            )
                            if (
                                twin is not None and twin.metrics["fault_free_hours"] >= hours
                            ):  # the same exact model at every error
                                cell.metrics, cell.roc = twin.metrics, twin.roc
                                cell.note += f" (the cell at {100 * twin.model_error:g} %)"
                                done[(float(e), pf, rm, dn)] = cell
                                continue
                        setup = spec.setup()
                        t0 = time.perf_counter()
                        if rm == "identified" and identify is not None:
                            prior = (
                                perturbed_robot(setup.robot, e, spec.parameter_error_seed)
                                if e > 0
                                else setup.robot
                            )
                            prior = identification_prior(setup.robot, prior)
                            data = excitation_data(
                                setup, prior, grid.identification_runs, spec.seed
                            )
                            if identify is identify_robot:
                                model = identify_robot(prior, data, hold=setup.design.dt)
                            else:
                                model = identify(prior, data)
                            if isinstance(model, tuple):
                                model, how = model
                                cell.note = "; ".join(x for x in (cell.note, how) if x)
                            if not isinstance(model, Robot):
                                raise ScenarioError(
                                    f"grid: identify returned {type(model).__name__}, not a Robot"
                                )
                            setup = replace(setup, residual_model=model)
                            cell.model = model
                        result = run_campaign(spec, setup=setup, decision=rule, progress=progress)
                        wall = time.perf_counter() - t0
                        if isolable is None:
                            isolable, detectable = _exact_structure(
                                grid, nominal, cell, setup, result
                            )
                        cell.result = result
                        cell.isolable = sorted(isolable)
                        cell.detectable = sorted(detectable)
                        cell.metrics = cell_metrics(result, isolable, detectable)
                        roc = result.roc()
                        cell.roc = {k: [float(x) for x in v] for k, v in roc.items()}
                        sim = math.fsum(r["t_end"] for r in result.runs)
                        cal = spec.calibration_runs * spec.calibration_t_end
                        steps = round((sim + cal) / spec.dt)
                        cell.cost = {
                            "runs": len(result.runs) + spec.calibration_runs,
                            "simulated_s": sim + cal,
                            "steps": steps,
                            "wall_time_s": wall,
                            "wall_per_step_us": 1e6 * wall / steps if steps else math.nan,
                        }
                        done[(float(e), pf, rm, dn)] = cell
                        if log is not None:
                            m = cell.metrics
                            log(
                                f"{cell.label()}: P_D {m['detection_probability']:.2f}, "
                                f"isolation {m['isolation_accuracy']:.2f}, false alarms "
                                f"{m['false_alarms']} in {m['fault_free_hours']:.2f} h, "
                                f"{wall:.1f} s"
                            )
    return GridResult(spec=grid, cells=cells, wall_time_s=time.perf_counter() - t_start)


# ------------------------------------------------------------------------------ figures


def roc_figure(result: GridResult, robot: str, *, plant_friction: str | None = None):
    """ROC curves of one arm's cells (decision ``fixed``): detection probability against
    false alarms per hour as every threshold is scaled, one curve per model error and
    residual model, at the plant friction ``plant_friction`` (default the last of the
    grid's)."""
    import matplotlib.pyplot as plt

    pf = plant_friction or result.spec.plant_friction[-1]
    fig, ax = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
    styles = {"nominal": "-", "friction_unmodelled": "--", "identified": ":"}
    for c in result.cells:
        if c.robot != robot or c.plant_friction != pf or not c.roc or c.decision != "fixed":
            continue
        if c.status.startswith("identified") and "(the cell at" in c.note:
            continue  # the same curve as its twin
        fa = np.asarray(c.roc["false_alarm_rate_per_h"], dtype=float)
        pdet = np.asarray(c.roc["detection_probability"], dtype=float)
        ax.plot(
            np.maximum(fa, 1e-1),
            pdet,
            styles.get(c.residual_model, "-"),
            marker=".",
            label=f"{100 * c.model_error:g} %, {c.residual_model}",
        )
    ax.set_xscale("log")
    ax.set_xlabel("false alarms per hour (0 drawn at 0.1)")
    ax.set_ylabel("detection probability")
    ax.set_title(f"{Path(robot).stem}: ROC, plant Coulomb friction {pf}")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    return fig


def error_figure(result: GridResult, robot: str):
    """Detection probability (over the structurally detectable modes) and isolation accuracy
    (over the isolable ones) against the model error, one row per decision, one line per
    plant friction and residual model."""
    import matplotlib.pyplot as plt

    decisions = list(dict.fromkeys(c.decision for c in result.cells if c.robot == robot))
    fig, axes = plt.subplots(
        len(decisions),
        2,
        figsize=(9.0, 2.6 * len(decisions) + 0.8),
        constrained_layout=True,
        sharex=True,
        squeeze=False,
    )
    for row, dn in zip(axes, decisions, strict=True):
        series: dict[tuple[str, str], list[tuple[float, float, float]]] = {}
        for c in result.cells:
            if c.robot != robot or not c.metrics or c.decision != dn:
                continue
            if c.status.startswith("same_as"):
                continue
            series.setdefault((c.plant_friction, c.residual_model), []).append(
                (
                    100 * c.model_error,
                    c.metrics["detection_probability_detectable"],
                    c.metrics["isolation_accuracy"],
                )
            )
        for (pf, rm), pts in series.items():
            pts.sort()
            x = [p[0] for p in pts]
            for ax, k in zip(row, (1, 2), strict=True):
                ax.plot(x, [p[k] for p in pts], marker="o", label=f"plant {pf}, model {rm}")
        row[0].set_ylabel(f"{dn}\ndetection (detectable)")
        row[1].set_ylabel("isolation (isolable)")
        for ax in row:
            ax.set_ylim(-0.02, 1.02)
            ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("model error (%)")
    axes[0][1].legend(fontsize=7)
    fig.suptitle(f"{Path(robot).stem}: FDI against the model error, per decision")
    return fig
