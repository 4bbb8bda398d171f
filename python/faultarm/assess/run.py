"""The assessment of one arm: :func:`run_assessment` computes every result and returns them as
an :class:`Assessment` (nothing here draws or prints).

Steps: the operating point (a named configuration, or a pose solved by inverse kinematics),
the start configuration of the campaign's runs, the design at the operating point (inside the
campaign's :class:`~faultarm.fdi.FDISetup`), the thresholds calibrated on fault-free runs of
this robot, the campaign (every fault model of :data:`faultarm.faults.FAULT_MODELS` on every
joint at its nominal magnitude), one recorded fault-free run, and the locked-joint table.
"""

from __future__ import annotations

import math
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from faultarm import kinematics
from faultarm.assess.constants import (
    CALIBRATION_RUNS,
    COMPENSATION_TOL_DEG,
    FAULT_FREE_RUNS,
    HOLD_ONSET_S,
    MOTION_ONSET_S,
    POSE_ORIENTATION_TOL_DEG,
    POSE_POSITION_TOL_M,
    REACHED_ORIENTATION_DEG,
    REACHED_POSITION_M,
    REPEATS,
    RUN_S,
    START_OFFSET_DEG,
    THREADS,
)
from faultarm.assess.pose import Pose
from faultarm.assess.summary import build_summary
from faultarm.campaign import CampaignResult, CampaignSpec, run_campaign
from faultarm.design import Design, settling_time
from faultarm.faults import FAULT_MODELS
from faultarm.fdi import Thresholds, detectable_modes
from faultarm.robot import EMBEDDED, Robot
from faultarm.simulation import SimulationResult

#: Configuration names taken as the operating point, in this order, when none is given.
OPERATING_POINT_NAMES: tuple[str, ...] = ("operating_point", "home")
#: Where the runs start when the robot has it (and it is not the operating point).
START_NAME = "home"
#: The recorded fault-free run keeps every k-th step (1 ms at the 0.1 ms step).
RECORD_EVERY = 10


@dataclass(frozen=True)
class OperatingPose:
    """The operating point of the assessment.

    Attributes
    ----------
    q : (n,) joint angles (rad).
    how : ``"configuration"`` (a named one, ``name``), ``"pose"`` (solved by inverse
        kinematics from ``name``'s configuration), ``"angles"`` (given) or ``"fallback"``
        (:func:`fallback_configuration`: the robot names none).
    name : the configuration's name (or the IK's starting configuration), None otherwise.
    pose : (4, 4) end-effector pose at ``q`` (forward kinematics).
    requested : the pose asked for (``how == "pose"``), else None.
    ik : the inverse-kinematics solution (``how == "pose"``), else None.
    """

    q: np.ndarray
    how: str
    name: str | None
    pose: np.ndarray
    requested: Pose | None = None
    ik: kinematics.IKSolution | None = None


@dataclass(frozen=True)
class LockedJoint:
    """One joint locked: can the others still put the end effector at the operating pose?

    Attributes
    ----------
    joint : the locked joint (1-based).
    lock_angle : its angle (rad): its angle in the start configuration (the joint jams before
        the motion to the operating point, the paper's section 4 for paper5's joint 3).
    solution : :func:`faultarm.kinematics.locked_configuration` for the operating pose (position
        first, then the orientation), started from the operating point.
    position_error : the distance from P(q) to P* (m) of ``solution.q`` (forward kinematics).
    orientation_error : geodesic angle (rad) between R(q) and the operating pose's R*.
    compensating : joints (1-based) whose angle differs from the operating point's by more
        than ``COMPENSATION_TOL_DEG`` (``faultarm/assess/constants.py``).
    reached : the position and the orientation kept (below the REACHED_* tolerances).
    local : task -> the post-failure Jacobian at the operating point, the joint locked there
        (:class:`faultarm.kinematics.JointFailureCapability`): can the arm still move in
        every direction of the task.
    """

    joint: int
    lock_angle: float
    solution: kinematics.IKSolution
    position_error: float
    orientation_error: float
    compensating: tuple[int, ...]
    reached: bool
    local: dict[str, kinematics.JointFailureCapability]


@dataclass
class Assessment:
    """Everything the assessment computed; ``summary`` is the summary.json contract
    (``faultarm.assess.summary.build_summary``)."""

    robot: Robot
    operating_point: OperatingPose
    start: np.ndarray
    start_name: str
    design: Design
    campaign: CampaignResult
    fault_free: SimulationResult
    locked: tuple[LockedJoint, ...]
    redundancy: kinematics.RedundancyReport
    wall_time_s: dict[str, float]
    summary: dict[str, Any]
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def thresholds(self) -> Thresholds:
        """The thresholds calibrated by the campaign on this robot."""
        return self.campaign.thresholds


# ------------------------------------------------------------------------------ the robot


def load_robot(robot: Robot | str | Path) -> Robot:
    """A Robot as given, an embedded name, a robot file (TOML), or a URDF file (``.urdf``,
    through ``Robot.from_urdf``)."""
    if isinstance(robot, Robot):
        return robot
    if not isinstance(robot, (str, Path)):
        raise ValueError(
            f"assess: robot: expected a Robot, a name or a path, got {type(robot).__name__}"
        )
    if str(robot) in EMBEDDED:
        return Robot.load(str(robot))
    path = Path(robot)
    if path.suffix.lower() == ".urdf":
        if not path.exists():
            raise FileNotFoundError(f"{path}: no such URDF file")
        from_urdf = getattr(Robot, "from_urdf", None)
        if from_urdf is None:
            raise ValueError(f"{path}: URDF import (Robot.from_urdf) is not in this version")
        return from_urdf(path)
    return Robot.load(path)


def _spec_robot(robot: Robot, tmp: Path) -> str:
    """The robot as a campaign spec names it: its embedded name or file when that loads the
    same robot, else its description written to a file in ``tmp``."""
    src = robot.source
    if src in EMBEDDED or Path(src).is_file():
        try:
            if Robot.load(src).to_dict() == robot.to_dict():
                return src
        except (ValueError, OSError):
            pass
    path = tmp / "robot.toml"
    path.write_text(robot.to_toml())
    return str(path)


# ------------------------------------------------------------------------------ configurations


def fallback_configuration(robot: Robot) -> np.ndarray:
    """The operating point where the robot names none: the middle of every joint's limits,
    0 for a joint without limits (rad)."""
    lo, hi = robot.lower_limits, robot.upper_limits
    finite = np.isfinite(lo) & np.isfinite(hi)
    return np.where(finite, 0.5 * (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0)), 0.0)


def start_configuration(robot: Robot, q_op: np.ndarray) -> tuple[np.ndarray, str]:
    """Where the campaign's runs start: the robot's ``home`` unless it is the operating point,
    else the operating point with every joint moved by START_OFFSET_DEG towards the middle of
    its limits (towards 0 for a joint without limits; downwards from the middle itself), kept
    within the limits; with a name saying which."""
    home = robot.configurations.get(START_NAME)
    if home is not None and np.max(np.abs(np.asarray(home) - q_op)) > 1e-9:
        return np.array(home, dtype=float), START_NAME
    mid = fallback_configuration(robot)
    direction = np.where(mid > q_op, 1.0, -1.0)
    q = q_op + math.radians(START_OFFSET_DEG) * direction
    q = np.clip(q, robot.lower_limits, robot.upper_limits)
    return q, f"operating point offset by {START_OFFSET_DEG:g}° per joint"


def _angles(robot: Robot, q: Any, what: str) -> np.ndarray:
    try:
        a = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"assess: {what}: expected {robot.n} angles (rad)") from None
    if a.shape != (robot.n,) or not np.all(np.isfinite(a)):
        raise ValueError(f"assess: {what}: expected {robot.n} finite angles (rad), got {q!r:.80}")
    return a


def _named(robot: Robot, name: str) -> np.ndarray:
    if name not in robot.configurations:
        raise ValueError(
            f"assess: unknown configuration {name!r}; {robot.name} has "
            f"{', '.join(robot.configurations) or 'none'}"
        )
    return np.array(robot.configurations[name], dtype=float)


def _as_pose(pose: Any) -> Pose:
    if isinstance(pose, Pose):
        return pose
    if isinstance(pose, Mapping):
        return Pose(
            tuple(pose["position"]), None if pose.get("rpy") is None else tuple(pose["rpy"])
        )
    seq = list(pose)
    if len(seq) == 2 and not np.isscalar(seq[0]):
        return Pose(tuple(seq[0]), None if seq[1] is None else tuple(seq[1]))
    return Pose(tuple(seq))  # type: ignore[arg-type]


def solve_pose(robot: Robot, pose: Pose, q_start: np.ndarray) -> kinematics.IKSolution:
    """The inverse kinematics of ``pose`` from ``q_start`` (the one call: the place to switch
    when the kinematics gains full-orientation goals and starts)."""
    return kinematics.inverse_kinematics(
        robot, list(pose.position), orientation=pose.rotation, q0=q_start
    )


def resolve_operating_point(
    robot: Robot, operating_point: str | Sequence[float] | None = None, pose: Any = None
) -> OperatingPose:
    """The operating point: ``operating_point`` (a configuration name or n angles in rad;
    default the first of OPERATING_POINT_NAMES the robot has, else
    :func:`fallback_configuration`), or, with ``pose``, the inverse kinematics of the pose
    started from that configuration, accepted when it reaches the pose within
    POSE_POSITION_TOL_M and POSE_ORIENTATION_TOL_DEG inside the limits."""
    if operating_point is None:
        name = next((k for k in OPERATING_POINT_NAMES if k in robot.configurations), None)
        q, how = (_named(robot, name), "configuration") if name else (None, "fallback")
        if q is None:
            q = fallback_configuration(robot)
    elif isinstance(operating_point, str):
        name, q, how = operating_point, _named(robot, operating_point), "configuration"
    else:
        name, q, how = None, _angles(robot, operating_point, "operating_point"), "angles"
    if pose is None:
        return OperatingPose(q, how, name, robot.fk(q))
    p = _as_pose(pose)
    sol = solve_pose(robot, p, q)
    close = (
        sol.within_limits
        and sol.position_error <= POSE_POSITION_TOL_M
        and math.degrees(sol.orientation_error) <= POSE_ORIENTATION_TOL_DEG
    )
    if not (sol.success or close):
        raise ValueError(
            f"assess: the pose is not an operating point (reached within "
            f"{POSE_POSITION_TOL_M:g} m and {POSE_ORIENTATION_TOL_DEG:g}° inside the limits): "
            f"{sol.reason}"
        )
    return OperatingPose(sol.q.copy(), "pose", name, robot.fk(sol.q), p, sol)


# ------------------------------------------------------------------------------ locked joints


def _rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """Geodesic angle (rad) between two rotations: atan2(|vee(R - Rᵀ)| / 2, (tr R - 1) / 2) of
    R = Raᵀ Rb, accurate at small and at large angles (acos of the trace alone is not)."""
    R = Ra.T @ Rb
    s = 0.5 * math.sqrt(
        (R[2, 1] - R[1, 2]) ** 2 + (R[0, 2] - R[2, 0]) ** 2 + (R[1, 0] - R[0, 1]) ** 2
    )
    return math.atan2(s, 0.5 * (float(np.trace(R)) - 1.0))


def _wrap(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def locked_joint_table(
    robot: Robot, q_op: np.ndarray, q_lock: np.ndarray
) -> tuple[tuple[LockedJoint, ...], kinematics.RedundancyReport]:
    """For every joint locked at its angle in ``q_lock``: the configuration that keeps the
    operating pose fk(q_op) (position first, then the orientation), its errors measured by the
    forward kinematics, the joints that compensate; and the post-failure Jacobians at q_op."""
    T = robot.fk(q_op)
    p, R = T[:3, 3], T[:3, :3]
    tasks = ("position", "position+orientation")
    red = kinematics.redundancy_analysis(robot, q_op, tasks=tasks)
    out = []
    for j in range(1, robot.n + 1):
        sol = kinematics.locked_configuration(
            robot, list(p), orientation=R, locked={j: float(q_lock[j - 1])}, q0=q_op
        )
        Tq = robot.fk(sol.q)
        perr = float(np.linalg.norm(Tq[:3, 3] - p))
        oerr = _rotation_angle(R, Tq[:3, :3])
        moved = np.abs(np.degrees(_wrap(sol.q - q_op))) > COMPENSATION_TOL_DEG
        comp = tuple(k + 1 for k in range(robot.n) if moved[k] and k != j - 1)
        reached = perr <= REACHED_POSITION_M and math.degrees(oerr) <= REACHED_ORIENTATION_DEG
        local = {t: red.get(j, t) for t in tasks}
        out.append(LockedJoint(j, float(sol.q[j - 1]), sol, perr, oerr, comp, bool(reached), local))
    return tuple(out), red


# ------------------------------------------------------------------------------ the campaign


def campaign_spec(
    robot: Robot,
    robot_ref: str,
    q_start: np.ndarray,
    q_op: np.ndarray,
    *,
    seed: int = 0,
    overrides: Mapping[str, Any] | None = None,
) -> CampaignSpec:
    """The assessment's campaign: every fault model on every joint at its nominal magnitude,
    the sizes of :mod:`faultarm.assess.constants`; ``overrides`` replaces any field."""
    kw: dict[str, Any] = dict(
        name=f"assess {robot.name}",
        seed=seed,
        duration=RUN_S,
        fault_models=tuple(FAULT_MODELS),
        joints=tuple(range(1, robot.n + 1)),
        magnitudes={k: (m.nominal,) for k, m in FAULT_MODELS.items()},
        onsets=(HOLD_ONSET_S,),
        onsets_by_model={k: (MOTION_ONSET_S,) for k, m in FAULT_MODELS.items() if m.needs_motion},
        repeats=REPEATS,
        fault_free_runs=FAULT_FREE_RUNS,
        calibration_runs=CALIBRATION_RUNS,
        robot=robot_ref,
        # the configurations as angles in rad (the spec's Python fields)
        start=tuple(float(v) for v in q_start),
        operating_point=tuple(float(v) for v in q_op),
        threads=THREADS,
    )
    kw.update(overrides or {})
    return CampaignSpec(**kw)


def run_assessment(
    robot: Robot | str | Path,
    *,
    operating_point: str | Sequence[float] | None = None,
    pose: Pose | Sequence[Any] | Mapping[str, Any] | None = None,
    seed: int = 0,
    progress: bool = True,
    campaign: Mapping[str, Any] | None = None,
) -> Assessment:
    """Assess ``robot`` (a Robot, an embedded name, a robot file or a URDF file).

    Parameters
    ----------
    operating_point : a configuration name or n angles (rad); default the robot's
        ``operating_point``, else ``home``, else :func:`fallback_configuration`. With ``pose``,
        the configuration the inverse kinematics starts from.
    pose : a :class:`Pose` (or ``(position, rpy)``, ``position``, or a mapping with those
        keys; m and rad): the operating point is its inverse kinematics.
    seed : master seed of the campaign (its runs, its calibration) and of the recorded run.
    progress : show the campaign's progress bars (rich).
    campaign : :class:`~faultarm.campaign.CampaignSpec` fields replacing the assessment's
        (e.g. ``{"repeats": 1, "fault_free_runs": 2, "calibration_runs": 2}`` for a short one).

    Raises
    ------
    ValueError
        (or a subclass: RobotFileError, IKError, ScenarioError) naming what is wrong;
        FileNotFoundError for a missing robot file.
    """
    t0 = time.perf_counter()
    robot = load_robot(robot)
    op = resolve_operating_point(robot, operating_point, pose)
    q_start, start_name = start_configuration(robot, op.q)
    with tempfile.TemporaryDirectory(prefix="faultarm-assess-") as tmp:
        ref = _spec_robot(robot, Path(tmp))
        spec = campaign_spec(robot, ref, q_start, op.q, seed=seed, overrides=campaign)
        setup = spec.setup()
    t_setup = time.perf_counter()
    result = run_campaign(spec, progress=progress, setup=setup)
    detectable = detectable_modes(setup, result.thresholds, result.runs, horizon=spec.duration)
    t_campaign = time.perf_counter()
    loop = setup.closed_loop(
        seed=seed + 1,
        thresholds=result.thresholds.for_decision(spec.families),
        record_every=RECORD_EVERY,
    )
    loop.run(spec.duration)
    fault_free = loop.result()
    locked, red = locked_joint_table(robot, op.q, q_start)
    t_end = time.perf_counter()
    wall = {
        "total_s": t_end - t0,
        "setup_s": t_setup - t0,
        "campaign_s": t_campaign - t_setup,
        "locked_joints_s": t_end - t_campaign,
    }
    settle = settling_time(fault_free.t, fault_free.q, op.q)
    summary = build_summary(
        robot,
        op,
        q_start,
        start_name,
        setup.design,
        result,
        fault_free,
        settle,
        locked,
        red,
        wall,
        detectable=detectable,
    )
    return Assessment(
        robot=robot,
        operating_point=op,
        start=q_start,
        start_name=start_name,
        design=setup.design,
        campaign=result,
        fault_free=fault_free,
        locked=locked,
        redundancy=red,
        wall_time_s=wall,
        summary=summary,
    )
