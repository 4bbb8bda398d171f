"""`faultarm assess`: the summary.json contract against the Assessment and the campaign's own
runs, every joint in every table, the locked-joint errors recomputed with Robot.fk, the
reports, and the command line (a short campaign throughout: the numbers are checked for
consistency, not for a target)."""

import functools
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import faultarm as fa
from faultarm import assess
from faultarm.assess.run import resolve_operating_point, start_configuration
from faultarm.cli import main
from faultarm.faults import FAULT_MODELS
from faultarm.output import nan_to_none

DATA = Path(__file__).parent / "data"
#: A short campaign: every fault model on every joint once, two fault-free runs.
SMALL = {"duration": 2.0, "repeats": 1, "fault_free_runs": 2, "calibration_runs": 2}
#: paper5 and, once they are in tests/data, 6- and 7-joint test arms.
ROBOTS = ["paper5"] + [str(DATA / f) for f in ("puma560_mdh.toml",) if (DATA / f).exists()]


@functools.cache
def small_run(robot: str) -> assess.Assessment:
    """The assessment of ``robot`` with the short campaign (computed once per robot)."""
    return assess.run_assessment(robot, progress=False, campaign=SMALL)


@pytest.fixture(scope="module", params=ROBOTS, ids=lambda r: Path(r).stem)
def assessed(request, tmp_path_factory):
    """An assessment with the short campaign, and the folder write_outputs wrote."""
    run = small_run(request.param)
    out = tmp_path_factory.mktemp("assess") / "out"
    written = assess.write_outputs(run, out)
    return run, out, written


def rotation_angle(Ra, Rb) -> float:
    """The angle of Raᵀ Rb from its quaternion (scipy), accurate at small angles."""
    from scipy.spatial.transform import Rotation

    return float(Rotation.from_matrix(Ra.T @ Rb).magnitude())


# ------------------------------------------------------------------------------ summary.json
def test_summary_json_is_the_assessments_summary(assessed):
    run, out, _ = assessed
    s = json.loads((out / "summary.json").read_text())
    assert s == json.loads(json.dumps(run.summary))
    assert s["n"] == run.robot.n
    assert s["robot"]["name"] == run.robot.name
    np.testing.assert_array_equal(s["operating_point"]["q_deg"], np.degrees(run.operating_point.q))
    np.testing.assert_array_equal(
        s["operating_point"]["position_m"], run.robot.fk(run.operating_point.q)[:3, 3]
    )
    np.testing.assert_array_equal(s["start"]["q_deg"], np.degrees(run.start))
    assert s["design"]["controller_poles"] == [complex(p).real for p in run.design.controller_poles]
    assert s["design"]["observer_poles"] == [complex(p).real for p in run.design.observer_poles]
    for fam, v in run.thresholds.values.items():
        assert s["thresholds"]["values"][fam] == [float(x) for x in v]
        assert len(v) == run.robot.n
    assert set(s["wall_time_s"]) >= {"total_s", "campaign_s", "locked_joints_s"}


def test_campaign_numbers_are_the_campaigns_own_records(assessed):
    run, out, _ = assessed
    s = json.loads((out / "summary.json").read_text())
    c = s["campaign"]
    assert c["table"] == nan_to_none(
        json.loads(json.dumps(run.campaign.summary()["cells_by_magnitude"]))
    )
    assert c["overall"] == run.campaign.summary()["overall"]
    assert c["runs"] == len(run.campaign.runs)
    # recounted from the runs themselves
    for row in c["table"]:
        runs = [
            r
            for r in run.campaign.runs
            if (r["fault_model"], r["joint"]) == (row["fault_model"], row["joint"])
        ]
        det = [r for r in runs if r["outcome"] == "detected"]
        missed = [r for r in runs if r["outcome"] == "missed"]
        assert row["runs"] == len(runs) == SMALL["repeats"]
        if det or missed:
            assert row["detection_probability"] == len(det) / (len(det) + missed.__len__())
        if det:
            assert row["isolation_accuracy"] == sum(r["isolation_correct"] for r in det) / len(det)
            assert row["delay_median_s"] == pytest.approx(
                float(np.median([r["delay_s"] for r in det])), abs=0
            )
        assert row["masked"] == sum(r["outcome"] == "masked" for r in runs)
    # detection over the structurally detectable modes: the modes from the prediction, the
    # counts from the runs
    from faultarm.fdi import detectable_modes

    setup = run.campaign.spec.setup()
    dete = detectable_modes(
        setup, run.campaign.thresholds, run.campaign.runs, horizon=run.campaign.spec.duration
    )
    d = c["structurally_detectable"]

    def mode(r):
        return (r["fault_model"], r["joint"], r["value"], r["onset"])

    rows = [r for r in run.campaign.faulty_runs if mode(r) in dete]
    assert d["modes"] == len(dete) and d["runs"] == len(rows)
    assert d["detected"] == sum(r["outcome"] == "detected" for r in rows)
    assert d["missed"] == sum(r["outcome"] == "missed" for r in rows)
    listed = {
        (m["fault_model"], m["joint"], m["magnitude"], m["onset_s"]) for m in d["not_detectable"]
    }
    assert listed == {mode(r) for r in run.campaign.faulty_runs} - dete
    free = run.campaign.fault_free_runs
    assert c["fault_free_runs"] == len(free) == SMALL["fault_free_runs"]
    assert c["overall"]["false_alarms"] == sum(r["false_alarm"] for r in run.campaign.runs)
    # the campaign ran on the assessment's operating point, from its start configuration
    spec = run.campaign.spec
    np.testing.assert_array_equal(spec.operating_point, run.operating_point.q)
    np.testing.assert_array_equal(spec.start, run.start)


def test_every_joint_in_the_campaign_and_the_locked_joint_table(assessed):
    run, _, _ = assessed
    n = run.robot.n
    c = run.summary["campaign"]
    cells = {(r["fault_model"], r["joint"]) for r in c["table"]}
    assert cells == {(m, j) for m in FAULT_MODELS for j in range(1, n + 1)}
    # one magnitude per fault model: the registry's nominal one
    for r in c["table"]:
        assert r["value"] == (FAULT_MODELS[r["fault_model"]].nominal if r["parameter"] else 0.0)
    assert [r["joint"] for r in run.summary["locked_joints"]["table"]] == list(range(1, n + 1))
    assert [lj.joint for lj in run.locked] == list(range(1, n + 1))


# ------------------------------------------------------------------------------ locked joints
def test_locked_joint_errors_are_the_forward_kinematics(assessed):
    run, _, _ = assessed
    robot = run.robot
    T = robot.fk(run.operating_point.q)
    rows = run.summary["locked_joints"]["table"]
    for lj, row in zip(run.locked, rows, strict=True):
        q = np.radians(row["q_deg"])
        Tq = robot.fk(q)
        assert row["position_error_m"] == pytest.approx(
            float(np.linalg.norm(Tq[:3, 3] - T[:3, 3])), abs=1e-12
        )
        assert row["orientation_error_deg"] == pytest.approx(
            math.degrees(rotation_angle(T[:3, :3], Tq[:3, :3])), abs=1e-6
        )
        # locked at its start angle, the others within their limits
        assert q[lj.joint - 1] == pytest.approx(run.start[lj.joint - 1], abs=1e-12)
        assert robot.within_limits(q, tol=1e-9)
        moved = [
            k + 1
            for k in range(robot.n)
            if k + 1 != lj.joint and abs(math.degrees(q[k] - run.operating_point.q[k])) > 0.01
        ]
        assert row["compensating_joints"] == moved
        assert row["reached"] == (
            row["position_error_m"] <= 1e-6 and row["orientation_error_deg"] <= 1e-4
        )


def test_paper5_locked_joints_against_its_geometry(assessed):
    """paper5: joint 1 alone turns the arm plane, so with it locked at 45° the nearest point is
    the target's projection on the arm plane at 45° (distance ρ sin(60° − 45°)); joint 5 is
    locked at its operating angle (0°): the operating point itself; joint 3 locked at 0: the
    paper's section 4 (position kept, pitch given up)."""
    run, _, _ = assessed
    if run.robot.name != "paper5":
        pytest.skip("paper5's geometry")
    lk = {lj.joint: lj for lj in run.locked}
    p = run.operating_point.pose[:3, 3]
    rho = math.hypot(p[0], p[1])
    assert lk[1].position_error == pytest.approx(rho * math.sin(math.radians(15.0)), rel=1e-6)
    assert not lk[1].reached
    assert lk[5].reached and lk[5].compensating == ()
    assert lk[3].position_error < 1e-9 and lk[3].compensating == (2, 4)
    assert math.degrees(lk[3].orientation_error) > 1.0
    # the local capability: the position survives the loss of any joint but the first
    assert [j for j in range(1, 6) if lk[j].local["position"].survives] == [2, 3, 4, 5]


# ------------------------------------------------------------------------------ operating point
def test_operating_point_by_name_fallback_and_pose(paper5):
    op = resolve_operating_point(paper5)
    assert op.how == "configuration" and op.name == "operating_point"
    np.testing.assert_array_equal(op.q, paper5.configurations["operating_point"])
    d = paper5.to_dict()
    d.pop("configurations_deg", None)
    bare = fa.Robot.from_dict(d)
    op = resolve_operating_point(bare)
    assert op.how == "fallback"
    np.testing.assert_allclose(op.q, (bare.lower_limits + bare.upper_limits) / 2, atol=0)
    q0, name = start_configuration(bare, op.q)
    assert name != "home"
    np.testing.assert_allclose(np.abs(q0 - op.q), math.radians(assess.START_OFFSET_DEG), atol=1e-12)
    # a pose: position (with a negative coordinate) and the orientation of a reachable q
    q = np.radians([120.0, 10.0, 40.0, -20.0, 15.0])
    T = paper5.fk(q)
    rpy = assess.matrix_rpy(T[:3, :3])
    op = resolve_operating_point(paper5, pose=assess.Pose(tuple(T[:3, 3]), rpy))
    Tq = paper5.fk(op.q)
    assert paper5.within_limits(q) and op.how == "pose" and T[0, 3] < 0
    np.testing.assert_allclose(Tq[:3, 3], T[:3, 3], atol=1e-8)
    assert rotation_angle(Tq[:3, :3], T[:3, :3]) < 1e-7
    # the other spellings of a pose: (position, rpy), a mapping, a bare position
    for spelled in ((tuple(T[:3, 3]), rpy), {"position": list(T[:3, 3]), "rpy": list(rpy)}):
        np.testing.assert_array_equal(resolve_operating_point(paper5, pose=spelled).q, op.q)
    bare_pose = resolve_operating_point(paper5, pose=list(T[:3, 3]))
    assert bare_pose.requested == assess.Pose(tuple(T[:3, 3]))
    np.testing.assert_allclose(paper5.fk(bare_pose.q)[:3, 3], T[:3, 3], atol=1e-8)
    with pytest.raises(ValueError, match="not an operating point"):
        resolve_operating_point(paper5, pose=assess.Pose((3.0, -3.0, 3.0)))
    with pytest.raises(ValueError, match="unknown configuration 'nowhere'"):
        resolve_operating_point(paper5, "nowhere")


def test_rpy_is_urdfs_roll_pitch_yaw():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(3)
    for _ in range(20):
        rpy = rng.uniform(-3, 3, 3) * np.array([1, 0.5, 1])
        R = assess.rpy_matrix(rpy)
        # URDF: fixed axes x, then y, then z (R = Rz Ry Rx)
        np.testing.assert_allclose(R, Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-14)
        np.testing.assert_allclose(assess.rpy_matrix(assess.matrix_rpy(R)), R, atol=1e-12)


# ------------------------------------------------------------------------------ reports
def test_reports_exist_and_reference_the_figures(assessed):
    _, out, written = assessed
    pngs = sorted(p.stem for p in out.glob("*.png"))
    assert set(pngs) == set(assess.report.FIGURES)
    md = (out / "report.md").read_text()
    assert sorted(re.findall(r"!\[(\w+)\]\((\w+)\.png\)", md)) == [(p, p) for p in pngs]
    html = (out / "report.html").read_text()
    assert sorted(re.findall(r"<img alt='(\w+)' src='data:image/png;base64,", html)) == pngs
    for name in ("report.md", "report.html", "summary.json", "campaign/table.csv"):
        assert (out / name).stat().st_size > 0
    assert all(p.exists() for p in written.values())
    # the tables are in both reports
    for text in (md, html):
        assert "Locked joints" in text and "Thresholds" in text


# ------------------------------------------------------------------------------ command line
def run_cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args], env={"COLUMNS": "400"})


def test_cli_writes_the_folder_and_refuses_it_without_force(tmp_path, monkeypatch):
    """The command line's folder is write_outputs' of the assessment it asked for (the
    computation is the library's, checked above: here the short paper5 run, reused)."""
    calls = []
    run = small_run("paper5")  # before the patch: small_run calls assess.run_assessment

    def fake(robot, **kw):
        calls.append((robot, kw))
        return run

    monkeypatch.setattr(assess, "run_assessment", fake)
    out = tmp_path / "out"
    r = run_cli("assess", "paper5", "--out", out)
    assert r.exit_code == 0, r.output
    robot, kw = calls[-1]
    assert robot.name == "paper5" and kw == {
        "operating_point": None,
        "pose": None,
        "seed": 0,
        "progress": True,
    }
    s = json.loads((out / "summary.json").read_text())
    assert s == json.loads(json.dumps(small_run("paper5").summary))
    assert (out / "report.html").exists() and (out / "locked_joints.png").exists()
    assert "detection probability" in r.output
    before = sorted(p.name for p in out.iterdir())
    r = run_cli("assess", "paper5", "--out", out)
    assert r.exit_code == 2
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "--force" in lines[0], r.output
    assert sorted(p.name for p in out.iterdir()) == before
    assert len(calls) == 1  # refused before any work
    r = run_cli(
        "assess", "paper5", "--out", out, "--force", "--seed", 7, "--config", "home",
        "--xyz", 0.3, -0.2, 0.6, "--rpy-deg", 10, -20, 30,
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    _, kw = calls[-1]
    assert kw["seed"] == 7 and kw["operating_point"] == "home"
    assert kw["pose"].position == (0.3, -0.2, 0.6)
    np.testing.assert_allclose(kw["pose"].rpy, np.radians([10, -20, 30]), atol=1e-15)
    assert "--force: replaced the previous contents" in r.output


@pytest.mark.parametrize(
    ("args", "expect"),
    [
        (("paper9",), "paper9"),
        (("paper5", "--config", "nowhere"), "unknown configuration 'nowhere'"),
        # negative numbers after --xyz are numbers, not options: the pose is solved (and out of reach)
        (("paper5", "--xyz", "3", "-3", "-3"), "not an operating point"),
        (("paper5", "--xyz", "0.3", "-0.2"), "--xyz"),
        (("paper5", "--rpy-deg", "0", "-10", "0"), "--rpy-deg is for --xyz"),
        (("paper5", "--xyz", "nan", "0", "0"), "finite"),
        ((DATA / "no-such-arm.urdf",), "no such URDF file"),
    ],
)
def test_cli_bad_input_is_one_line_exit_2(args, expect, tmp_path):
    out = tmp_path / "out"
    r = run_cli("assess", *args, "--out", out)
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and expect in lines[0], r.output
    assert not out.exists()


def test_a_robot_without_a_file_or_configurations(paper5):
    """A Robot built in memory (no file to name in the campaign spec, no configuration): the
    campaign runs on its own description (written to a temporary file), at the fallback
    operating point, with the design the library gives for that point."""
    from faultarm.design import design

    d = paper5.to_dict()
    d.pop("configurations_deg", None)
    bare = fa.Robot.from_dict(d, source="<memory>")
    tiny = {**SMALL, "fault_models": ("sensor_offset",), "fault_free_runs": 1}
    run = assess.run_assessment(bare, progress=False, campaign=tiny)
    q = (bare.lower_limits + bare.upper_limits) / 2
    assert run.summary["operating_point"]["how"] == "fallback"
    np.testing.assert_array_equal(run.operating_point.q, q)
    direct = design(bare, q)
    np.testing.assert_array_equal(run.design.Kp(), direct.Kp())
    np.testing.assert_array_equal(run.design.L, direct.L)
    assert run.campaign.spec.robot.endswith("robot.toml")
    assert not Path(run.campaign.spec.robot).exists()  # the temporary file is gone
    assert [r["joint"] for r in run.summary["campaign"]["table"]] == [1, 2, 3, 4, 5]


def test_a_pose_typed_to_a_tenth_of_a_millimetre_is_an_operating_point(paper5):
    """paper5's operating pose rounded as a user types it (0.1 mm, 0.01°): not reached exactly
    by the 5-joint arm, within the stated tolerances; the errors summary.json reports are those
    of the forward kinematics."""
    T = paper5.fk(paper5.configurations["operating_point"])
    xyz = tuple(round(float(v), 4) for v in T[:3, 3])
    rpy_deg = [round(math.degrees(v), 2) for v in assess.matrix_rpy(T[:3, :3])]
    pose = assess.Pose(xyz, tuple(math.radians(v) for v in rpy_deg))
    op = resolve_operating_point(paper5, pose=pose)
    Tq = paper5.fk(op.q)
    perr = float(np.linalg.norm(Tq[:3, 3] - np.array(xyz)))
    oerr = math.degrees(rotation_angle(Tq[:3, :3], assess.rpy_matrix(pose.rpy)))
    assert 0 < perr <= assess.constants.POSE_POSITION_TOL_M
    assert oerr <= assess.constants.POSE_ORIENTATION_TOL_DEG
    assert op.ik.position_error == pytest.approx(perr, abs=1e-12)
    assert math.degrees(op.ik.orientation_error) == pytest.approx(oerr, abs=1e-9)
    np.testing.assert_allclose(op.q, paper5.configurations["operating_point"], atol=1e-3)
    # ten times farther than the tolerance: refused
    far = assess.Pose((xyz[0] + 0.01, xyz[1], xyz[2]), pose.rpy)
    with pytest.raises(ValueError, match="not an operating point"):
        resolve_operating_point(paper5, pose=far)
