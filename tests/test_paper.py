"""`faultarm paper` end to end: the summary.json contract and the paper's story."""

import json
import math
import re

import numpy as np
import pytest
from axes_lines import hlines, vlines
from click.testing import CliRunner

import faultarm as fa
from faultarm import paper
from faultarm.cli import main


@pytest.fixture(scope="module")
def paper_out(tmp_path_factory):
    """The command line's paper run: its output directory, what it printed, and the PaperRun
    it wrote (kept on the way by wrapping run_paper)."""
    out = tmp_path_factory.mktemp("paper")
    runs = []
    real = paper.run_paper

    def keep(*args, **kw):
        runs.append(real(*args, **kw))
        return runs[-1]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(paper, "run_paper", keep)
        result = CliRunner().invoke(main, ["paper", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert len(runs) == 1
    return out, result.output, runs[0]


def test_outputs_are_written(paper_out):
    out, output, _ = paper_out
    for name in (
        "report.html",
        "report.md",
        "summary.json",
        "results.npz",
        "fig3_residual.png",
        "fig1_operating_point.png",
        "fig4_locked_joint3.png",
    ):
        assert (out / name).stat().st_size > 0, name
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 4
    assert "FDI: isolated" in output


def test_summary_contract(paper_out):
    out, _, _ = paper_out
    s = json.loads((out / "summary.json").read_text())
    op, det, acc = s["operating_point"], s["detection"], s["accommodation"]
    # the operating point is the paper's q_e, and its stated P is inconsistent
    np.testing.assert_allclose(op["q_deg"], [60, -4, 45, -31, 0], atol=1e-9)
    robot = fa.Robot.load("paper5")
    np.testing.assert_allclose(
        op["position_m"], robot.position(np.radians(op["q_deg"])), atol=1e-12
    )
    assert op["pitch_deg"] == pytest.approx(10.0)
    np.testing.assert_allclose(
        op["v_e"], robot.equilibrium_voltage(np.radians(op["q_deg"])), rtol=1e-12
    )
    assert op["paper_stated_position_distance_m"] > 0.5
    # detection after the onset, isolated on joint 3 as an actuator fault, no false alarm
    assert det["fault_onset_s"] == 3.0
    assert 3.0 < det["detected_at_s"] <= 3.005
    assert det["isolated_joint"] == 3 and det["fault_class"] == "actuator"
    assert det["false_alarms"] == 0
    assert set(det["threshold"]) == {"momentum", "innovation", "observer_bank"}
    pr = det["paper_residual"]
    assert 3.0 < pr["detected_at_s"] < 3.05 and pr["false_alarms"] == 0
    assert (
        pr["whole_run"]["delay_s"] > pr["delay_s"]
    )  # the motion transient costs the paper's residual
    assert (
        pr["motion_peak_rad"] > 10 * pr["hold_peak_rad"]
        and pr["fault_peak_rad"] > 10 * pr["motion_peak_rad"]
    )
    # accommodation: position kept at round-off, the paper's formula misses by centimetres
    assert acc["locked_joint"] == 3 and acc["locked_angle_deg"] == 0.0
    assert acc["q_deg"][2] == pytest.approx(0.0, abs=1e-12)
    assert acc["position_error_m"] < 1e-9
    assert acc["paper_formula"]["position_error_m"] > 0.01
    assert abs(acc["pitch_error_deg"]) > 1.0
    assert 0.5 < s["design"]["settling_time_s"] < 1.0
    # FDI on all joints: every FMECA fault on its joint, no false alarm, most detected and isolated
    f = s["fdi"]
    assert f["false_alarms"] == 0 and f["detection_probability"] >= 0.8
    assert f["isolation_accuracy"] >= 0.7
    assert {r["joint"] for r in f["table"]} == {1, 2, 3, 4, 5}
    sat3 = next(
        r for r in f["table"] if r["fault_model"] == "amplifier_saturation" and r["joint"] == 3
    )
    assert sat3["detection_probability"] == 1.0 and sat3["isolation_accuracy"] == 1.0
    fm = s["fmeca"]
    assert 0.0 < fm["diagnostic_coverage_pct"] <= fm["ceiling_pct"] <= 100.0
    assert fm["band"] in {"none", "low", "medium", "high"}
    # online accommodation after the 3 s fault: joint 3 locked near q_e, position back at mm level
    on = s["online"]
    assert on["locked_joint"] == 3 and on["safe_stop"] is None
    assert abs(on["locked_angle_deg"] - 45.0) < 0.5
    assert 3.0 < on["detected_at_s"] <= on["isolated_at_s"] <= on["locked_at_s"] < 3.05
    assert on["position_error_m"] < 1e-3
    # paper5: pitch = q2 + q3 + q4; the measured error matches the reduced arm's planned
    # configuration up to the regulator's steady-state error
    planned_pitch = sum(on["q_deg"][1:4])
    assert on["pitch_error_deg"] == pytest.approx(planned_pitch - op["pitch_deg"], abs=1e-3)
    assert on["recovered_at_s"] is not None and on["recovered_at_s"] >= on["locked_at_s"]
    assert all(math.isfinite(x) for row in s["design"]["Kp"] for x in row)


def test_report_holds_the_summary_table_and_every_figure(paper_out):
    out, _, run = paper_out
    s = json.loads((out / "summary.json").read_text())
    md = (out / "report.md").read_text()
    for a, b in paper.summary_rows(run.summary):
        assert f"| {a} | {b} |" in md
    assert paper.summary_rows(s) == paper.summary_rows(run.summary)  # the file says the same
    figs = re.findall(r"!\[(\w+)\]\((\w+)\.png\)", md)
    assert {"fig1_operating_point", "fig3_residual", "fdi_confusion"} <= {f for f, _ in figs}
    for stem, file in figs:
        assert stem == file and (out / f"{file}.png").stat().st_size > 0
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == len(figs)
    assert s["fmeca"]["rows"] == len(run.fmeca.rows)
    assert s["fdi"]["runs"] == len(run.fdi_campaign.runs)


def test_figures_draw_the_runs(paper_out):
    _, _, run = paper_out
    figs = paper.figures(run)
    onset = paper.FAULT_ONSET_S
    # Fig. 3: the paper's residual per joint, its threshold ±, the onset and the detection
    ax = figs["fig3_residual"].axes[0]
    res = run.paper_result
    joints = [ln for ln in ax.lines if ln.get_label().startswith("joint")]
    assert len(joints) == 5
    for j, ln in enumerate(joints):
        np.testing.assert_array_equal(ln.get_ydata(), res.r_luenberger[:, j])
    thr = run.paper_thresholds
    np.testing.assert_array_equal(hlines(ax), sorted([*thr, *(-thr)]))
    assert vlines(ax) == sorted([onset, res.detection.t])
    assert ax.get_xlabel() == "t (s)" and ax.get_ylabel().endswith("(rad)")
    # the momentum residual with its own thresholds, in N m
    ax = figs["fig3_momentum"].axes[0]
    thr = run.fdi_thresholds["momentum"]
    np.testing.assert_array_equal(hlines(ax), sorted([*thr, *(-thr)]))
    assert ax.get_ylabel() == "momentum residual (N m)"
    assert vlines(ax) == sorted([onset, run.fdi_result.detection.t])
    # trajectories: angles (deg) with the operating point dotted, and voltages
    ax1, ax2 = figs["trajectories"].axes
    for j in range(5):
        np.testing.assert_array_equal(ax1.lines[2 * j].get_ydata(), np.degrees(res.q[:, j]))
        np.testing.assert_array_equal(ax2.lines[j].get_ydata(), res.v_applied[:, j])
    np.testing.assert_allclose(hlines(ax1), sorted(np.degrees(run.operating_point.q_e)))
    assert (ax1.get_ylabel(), ax2.get_ylabel()) == ("joint angle (deg)", "applied voltage (V)")
    # the FDI campaign's confusion matrix: one number per non-empty cell, summing to the runs
    ax = figs["fdi_confusion"].axes[0]
    _, _, c = run.fdi_campaign.confusion_matrix()
    assert sorted(int(t.get_text()) for t in ax.texts) == sorted(c[c > 0].tolist())
    # Fig. 4: nominal, ours with joint 3 locked, and the paper's formula, in the legend
    labels = [t.get_text() for t in figs["fig4_locked_joint3"].axes[1].get_legend().get_texts()]
    assert len(labels) == 4  # three configurations and the target
    prefixes = ("nominal q_e", "target", "joint 3 locked", "paper's formula")
    assert [lab.startswith(p) for lab, p in zip(labels, prefixes, strict=True)] == [True] * 4
