"""Thresholds: the one threshold rule, and its calibration from fault-free runs.

The rule: per residual family and joint, ``threshold = max(margin × peak, floor)``, with
``peak`` the largest fault-free |r| over the calibration runs along the whole trajectory (the
motion transient included). Defaults: ``margin = 1.5`` (:data:`THRESHOLD_MARGIN`), floors
:data:`THRESHOLD_FLOORS` (0.05 N m for the momentum residual, three encoder counts for the
position residuals). The calibration seeds come from their own stream
(:func:`calibration_seeds`), so a campaign never meets its own calibration noise.
:func:`apply_threshold_rule` is the rule itself; :func:`thresholds_from_peaks` applies it to
the core's per-run peaks, :func:`calibrate_thresholds` runs the calibration.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from faultarm.fdi.setup import FDISetup
from faultarm.simulation import FAMILIES, Decision
from faultarm.tomlfile import argument

#: Residual families that take part in the decision (the paper's ``luenberger`` residual is
#: computed and recorded for comparison only).
DETECTION_FAMILIES: tuple[str, ...] = ("momentum", "innovation", "observer_bank")

#: Default threshold margin over the largest fault-free residual.
THRESHOLD_MARGIN = 1.5

#: Threshold floors: a number (in the family's unit) or ``"<k> counts"`` (k encoder counts of
#: each joint's resolution).
THRESHOLD_FLOORS: dict[str, float | str] = {
    "momentum": 0.05,
    "innovation": "3 counts",
    "observer_bank": "3 counts",
    "luenberger": "3 counts",
}


def default_decision() -> Decision:
    """The FDI decision used where none is given (the supervisor, accommodated scenarios):
    momentum 1.5 N m, innovation 5e-4 rad, observer bank 2e-3 rad, armed from t = 0.

    These are fixed numbers chosen on paper5, with no false alarm on its motions from home;
    for another arm, calibrate (:func:`calibrate_thresholds`).
    """
    return Decision(thresholds={"momentum": 1.5, "innovation": 5e-4, "observer_bank": 2e-3})


def apply_threshold_rule(peak, margin: float, floor) -> np.ndarray:
    """The threshold rule: ``max(margin × peak, floor)``, elementwise (per joint).

    Parameters
    ----------
    peak : (n,) largest fault-free |r| of a residual family over the calibration.
    margin : factor over the peak.
    floor : scalar or (n,) lower bound, in the family's unit.
    """
    return np.maximum(margin * np.asarray(peak, dtype=float), floor)


def calibration_seeds(seed: int, count: int) -> list[int]:
    """Sensor-noise seeds of the fault-free calibration runs: their own stream of ``seed``."""
    ss = np.random.SeedSequence([int(seed), 0x7EC])
    return [int(s) for s in ss.generate_state(count, dtype=np.uint32)]


def _floor_values(setup: FDISetup, floor: float | str) -> np.ndarray:
    n = setup.n
    if isinstance(floor, str):
        parts = floor.split()
        try:
            k = float(parts[0]) if len(parts) == 2 and parts[1] in ("count", "counts") else None
        except ValueError:
            k = None
        if k is None or not (math.isfinite(k) and k >= 0):
            raise ValueError(f"threshold floor {floor!r}: expected a number or '<k> counts'")
        res = np.asarray(setup.sensors.resolution, dtype=float)
        return float(parts[0]) * np.broadcast_to(res, (n,)).astype(float)
    return np.full(n, float(floor))


@dataclass(frozen=True)
class Thresholds:
    """Thresholds per residual family and joint, with how they were chosen.

    Attributes
    ----------
    values : family -> (n,) threshold (rad, or N m for the momentum residual).
    peaks : family -> (n,) largest fault-free |r| over the calibration runs.
    margin : the factor over ``peaks``.
    floors : family -> (n,) floor.
    n_runs, t_end, seeds : the calibration runs (count, length (s), sensor seeds).
    """

    values: dict[str, np.ndarray]
    peaks: dict[str, np.ndarray]
    margin: float
    floors: dict[str, np.ndarray]
    n_runs: int
    t_end: float
    seeds: tuple[int, ...] = ()

    def for_decision(
        self, families: Iterable[str] = DETECTION_FAMILIES, scale: float = 1.0
    ) -> dict[str, np.ndarray]:
        """Thresholds of ``families`` times ``scale``, as :class:`Decision` takes them."""
        return {f: scale * np.asarray(self.values[f]) for f in families}

    def to_dict(self) -> dict:
        """JSON-able form."""
        return {
            "rule": f"max(margin × max fault-free |r| over {self.n_runs} runs of {self.t_end:g} s, floor)",
            "margin": self.margin,
            "n_runs": self.n_runs,
            "t_end_s": self.t_end,
            "seeds": list(self.seeds),
            "values": {k: np.asarray(v).tolist() for k, v in self.values.items()},
            "peaks": {k: np.asarray(v).tolist() for k, v in self.peaks.items()},
            "floors": {k: np.asarray(v).tolist() for k, v in self.floors.items()},
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Thresholds:
        arr = lambda m: {k: np.asarray(v, dtype=float) for k, v in m.items()}  # noqa: E731
        return cls(
            values=arr(d["values"]),
            peaks=arr(d["peaks"]),
            margin=float(d["margin"]),
            floors=arr(d["floors"]),
            n_runs=int(d["n_runs"]),
            t_end=float(d["t_end_s"]),
            seeds=tuple(int(s) for s in d.get("seeds", ())),
        )


def thresholds_from_peaks(
    setup: FDISetup,
    peaks: Sequence[Mapping[str, np.ndarray | None]],
    *,
    margin: float = THRESHOLD_MARGIN,
    floors: Mapping[str, float | str] | None = None,
    t_end: float = math.nan,
    seeds: Sequence[int] = (),
) -> Thresholds:
    """Apply the threshold rule to per-run fault-free peaks (family -> (n,) max |r|)."""
    fl = dict(THRESHOLD_FLOORS)
    fl.update(floors or {})
    values, pk, floor_arr = {}, {}, {}
    for fam in FAMILIES:
        rows = [p[fam] for p in peaks if p.get(fam) is not None]
        if not rows:
            continue
        m = np.max(np.asarray(rows, dtype=float), axis=0)
        f = _floor_values(setup, fl.get(fam, 0.0))
        pk[fam] = m
        floor_arr[fam] = f
        values[fam] = apply_threshold_rule(m, margin, f)
    return Thresholds(
        values=values,
        peaks=pk,
        margin=float(margin),
        floors=floor_arr,
        n_runs=len(peaks),
        t_end=float(t_end),
        seeds=tuple(int(s) for s in seeds),
    )


def calibrate_thresholds(
    setup: FDISetup,
    *,
    n_runs: int = 20,
    t_end: float = 5.0,
    seed: int = 0,
    margin: float = THRESHOLD_MARGIN,
    floors: Mapping[str, float | str] | None = None,
    threads: int = 0,
) -> Thresholds:
    """Thresholds by the documented rule (module docstring) from ``n_runs`` fault-free runs of
    ``t_end`` seconds from the start configuration, the motion transient included."""
    owner = "calibrate_thresholds"
    if not isinstance(setup, FDISetup):
        raise ValueError(f"{owner}: setup must be an FDISetup, got {setup!r}")
    n_runs = argument(owner, "n_runs", n_runs, "integer", min=1)
    t_end = argument(owner, "t_end", t_end, "number", min=0, min_open=True, unit="s")
    seed = argument(owner, "seed", seed, "integer", min=0)
    margin = argument(owner, "margin", margin, "number", min=0, min_open=True)
    threads = argument(owner, "threads", threads, "integer", min=0)
    if floors is not None:
        if not isinstance(floors, Mapping):
            raise ValueError(f"{owner}: floors: expected a mapping family -> floor, got {floors!r}")
        for fam, fl in floors.items():
            if fam not in FAMILIES:
                raise ValueError(
                    f"{owner}: floors: unknown residual family {fam!r}; known: {', '.join(FAMILIES)}"
                )
            if isinstance(fl, str):
                _floor_values(setup, fl)
            else:
                argument(owner, f"floors[{fam!r}]", fl, "number", min=0)
    seeds = calibration_seeds(seed, n_runs)
    out = setup.run_batch([([], s) for s in seeds], t_end, threads=threads)
    return thresholds_from_peaks(
        setup,
        [o["peak_before"] for o in out],
        margin=margin,
        floors=floors,
        t_end=t_end,
        seeds=seeds,
    )
