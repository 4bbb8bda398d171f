"""Monte Carlo campaigns: spec files, determinism, Dask equals local, metrics, FMECA columns."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

import faultarm
from faultarm.campaign import (
    CampaignResult,
    CampaignSpec,
    confusion_figure,
    delay_figure,
    example_residuals_figure,
    example_run,
    load_campaign_spec,
    roc_figure,
    run_campaign,
)
from faultarm.fmeca import MEASURED_COLUMNS, load_fmeca

EXAMPLE = Path(faultarm.__file__).parent / "models" / "campaign_example.toml"


def small_spec(**kw) -> CampaignSpec:
    """The FMECA chart's scenarios (100 faults and magnitudes) at two onsets during the
    motion, in runs of 0.4 s, plus 20 fault-free runs: 220 runs."""
    kw = {
        "duration": 0.4,
        "onsets": (0.2, 0.3),
        "onsets_by_model": {},
        "fault_free_runs": 20,
        "calibration_runs": 6,
        "seed": 7,
        "chunk_size": 24,
        # two threads whatever the machine: 12 runs per thread and chunk, so they go in lockstep
        "threads": 2,
        **kw,
    }
    return CampaignSpec.from_fmeca(load_fmeca(), **kw)


@pytest.fixture(scope="module")
def local() -> CampaignResult:
    return run_campaign(small_spec(), progress=False)


def test_example_spec_loads_and_round_trips():
    spec = load_campaign_spec(EXAMPLE)
    assert spec.name == "paper5-example" and spec.repeats == 4 and spec.duration == 5.0
    assert spec.magnitudes["amplifier_saturation"] == (5.0,)
    assert spec.onsets_by_model["sensor_stuck"] == (0.3,)
    assert spec.floors["innovation"] == "3 counts"
    assert CampaignSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec
    assert CampaignSpec.from_toml(EXAMPLE.read_text()) == spec
    scen = spec.scenarios()
    assert len(scen) == (5 * 5 * 2 + 2 * 5) * 4 + 40
    assert len({s.seed for s in scen}) == len(scen)


def test_spec_errors():
    with pytest.raises(ValueError, match="unknown fault model"):
        CampaignSpec(fault_models=("sensor_melt",))
    with pytest.raises(ValueError, match=r"key `campaign.sed`: unknown key"):
        CampaignSpec.from_dict({"campaign": {"sed": 1}})
    with pytest.raises(ValueError, match="not before the end"):
        CampaignSpec(duration=0.2, onsets=(0.3,), onsets_by_model={}).scenarios()


def test_a_campaign_gives_the_same_numbers_twice(local):
    assert len(local.runs) == 220
    # batches of 24 on at most two threads: most runs go four at a time in SIMD lanes
    assert sum(r["lockstep"] for r in local.runs) > 110
    again = run_campaign(small_spec(chunk_size=50), progress=False)
    assert again.digest() == local.digest()
    assert again.records(by_magnitude=True) == local.records(by_magnitude=True)
    other = run_campaign(
        CampaignSpec(
            seed=8,
            duration=0.5,
            onsets=(0.25,),
            onsets_by_model={},
            fault_free_runs=2,
            calibration_runs=2,
            cells=(("sensor_offset", 1, 0.01),),
        ),
        progress=False,
    )
    assert other.digest() != local.digest()


def test_dask_gives_the_same_numbers_as_local(local):
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = run_campaign(small_spec(), client=client, progress=False)
    assert dask.backend == "dask"
    assert dask.thresholds.to_dict() == local.thresholds.to_dict()
    assert dask.digest() == local.digest()
    assert dask.summary()["cells_by_magnitude"] == local.summary()["cells_by_magnitude"]


def test_metrics_are_consistent(local):
    fa = local.false_alarms()
    assert fa["false_alarms"] == 0  # thresholds from other seeds, whole trajectory
    assert fa["fault_free_hours"] == pytest.approx(
        (20 * 0.4 + sum(r["onset"] for r in local.faulty_runs)) / 3600
    )
    for rec in local.records(by_magnitude=True):
        assert rec["detected"] + rec["missed"] + rec["masked"] == rec["runs"]
        assert 0 <= rec["detection_probability"] <= 1
        if rec["detected"]:
            assert rec["delay_median_s"] <= rec["delay_p95_s"]
            assert rec["isolated_correctly"] == round(rec["isolation_accuracy"] * rec["detected"])
    # the paper's fault is caught within 5 ms and isolated to joint 3's actuator
    sat3 = next(
        r
        for r in local.records(by_magnitude=True)
        if (r["fault_model"], r["joint"], r["value"]) == ("amplifier_saturation", 3, 5.0)
    )
    assert sat3["detection_probability"] == 1 and sat3["delay_p95_s"] <= 5e-3
    assert sat3["isolation_accuracy"] == 1
    # the confusion matrix holds every detected or missed faulty run
    t_lab, p_lab, c = local.confusion_matrix()
    assert c.sum() == len(local.faulty_runs)
    correct = sum(c[i, p_lab.index(lab)] for i, lab in enumerate(t_lab))
    assert correct == sum(r["isolation_correct"] for r in local.faulty_runs)
    # ROC: monotone in the threshold scale, and at scale 1 the decision's own numbers
    roc = local.roc(scales=[0.5, 1.0, 2.0, 8.0])
    assert np.all(np.diff(roc["detection_probability"]) <= 0)
    assert np.all(np.diff(roc["false_alarm_rate_per_h"]) <= 0)
    pd1 = sum(r["outcome"] == "detected" for r in local.faulty_runs) / len(local.faulty_runs)
    assert roc["detection_probability"][1] == pytest.approx(pd1)
    assert roc["false_alarm_rate_per_h"][1] == 0.0


def test_outputs(local, tmp_path):
    s = local.summary()
    text = json.dumps(s)  # JSON-able
    assert json.loads(text)["digest"] == local.digest()
    assert s["runs"] == 220 and s["overall"]["faulty_runs"] == 200
    paths = local.save(tmp_path)
    assert paths["table"].read_text().startswith("fault_model,fault_class,joint,")
    assert len(paths["runs"].read_text().splitlines()) == 221
    assert local.to_csv() == paths["table"].read_text()
    table = local.table
    assert len(table) == 35 and set(MEASURED_COLUMNS) <= set(table.columns)


def _hlines(ax) -> list[float]:
    """y of the horizontal lines drawn across the axes (axhline)."""
    return sorted(
        float(ln.get_ydata()[0])
        for ln in ax.lines
        if list(ln.get_xdata()) == [0, 1] and ln.get_ydata()[0] == ln.get_ydata()[1]
    )


def _vlines(ax) -> list[float]:
    """x of the vertical lines drawn across the axes (axvline)."""
    return sorted(
        float(ln.get_xdata()[0])
        for ln in ax.lines
        if list(ln.get_ydata()) == [0, 1] and ln.get_xdata()[0] == ln.get_xdata()[1]
    )


def test_figures(local):
    for fig in (delay_figure(local), roc_figure(local), confusion_figure(local)):
        assert isinstance(fig, Figure) and fig.axes
    sim, thr = example_run(local, t_end=0.35)
    fig = example_residuals_figure(sim, thr, onset=0.24)
    assert isinstance(fig, Figure) and len(fig.axes) == 4


def test_delay_figure_draws_every_detected_delay(local):
    ax = delay_figure(local).axes[0]
    delays = {
        m: sorted(
            1e3 * r["delay_s"]
            for r in local.faulty_runs
            if r["fault_model"] == m and r["outcome"] == "detected"
        )
        for m in local.spec.fault_models
    }
    drawn = [m for m in local.spec.fault_models if delays[m]]
    assert [t.get_text() for t in ax.get_xticklabels()] == [m.replace("_", "\n") for m in drawn]
    # one scatter per model over its box, the points at the delays (ms)
    assert len(ax.collections) == len(drawn)
    for p, (m, pts) in enumerate(zip(drawn, ax.collections, strict=True)):
        xy = pts.get_offsets()
        np.testing.assert_allclose(sorted(xy[:, 1]), delays[m])
        assert np.all(np.abs(xy[:, 0] - p) <= 0.15)
    assert ax.get_yscale() == "log" and ax.get_ylabel() == "detection delay (ms)"


def test_roc_figure_draws_the_roc_of_each_family_set(local):
    ax = roc_figure(local).axes[0]
    fams = list(local.spec.families)
    sets = [fams, ["luenberger"], *[[f] for f in fams]]
    scales = np.geomspace(0.25, 20.0, 40)
    hours = local.false_alarms()["fault_free_hours"]
    curves = {ln.get_label(): ln for ln in ax.lines if not ln.get_label().startswith("_")}
    assert list(curves) == [" + ".join(s) for s in sets]
    for s in sets:
        ln = curves[" + ".join(s)]
        roc = local.roc(families=s, scales=scales)
        np.testing.assert_array_equal(ln.get_ydata(), roc["detection_probability"])
        np.testing.assert_array_equal(
            ln.get_xdata(), np.maximum(roc["false_alarm_rate_per_h"], 0.5 / hours)
        )
        assert np.all(np.diff(ln.get_ydata()) <= 0)  # scales ascending: P_D falls
    # the calibrated thresholds (scale 1) marked on each curve
    dots = [ln for ln in ax.lines if ln.get_label().startswith("_") and len(ln.get_xdata()) == 1]
    assert len(dots) == len(sets)
    for s, dot in zip(sets, dots, strict=True):
        assert dot.get_ydata()[0] == local.roc(families=s, scales=[1.0])["detection_probability"][0]
    assert ax.get_xscale() == "log" and ax.get_ylabel() == "detection probability"
    assert ax.get_xlabel().startswith("false alarms per hour")


def test_roc_runs_from_nothing_to_everything(local):
    """Scaled to nothing, every threshold is crossed (P_D = 1, every interval alarms); scaled
    to infinity, none is (P_D = 0, no alarm); monotone in between."""
    roc = local.roc(scales=[1e-12, 0.25, 0.5, 1.0, 2.0, 8.0, 1e12])
    pd, fa = roc["detection_probability"], roc["false_alarm_fraction"]
    assert (pd[0], fa[0]) == (1.0, 1.0)
    assert (pd[-1], fa[-1]) == (0.0, 0.0) and roc["false_alarm_rate_per_h"][-1] == 0.0
    assert np.all(np.diff(pd) <= 0) and np.all(np.diff(fa) <= 0)


def test_confusion_figure_shows_the_counts(local):
    ax = confusion_figure(local).axes[0]
    t_lab, p_lab, c = local.confusion_matrix()
    cols = [i for i, lab in enumerate(p_lab) if c[:, i].any() or not lab.startswith("unknown")]
    c = c[:, cols]
    assert [t.get_text() for t in ax.get_xticklabels()] == [p_lab[i] for i in cols]
    assert [t.get_text() for t in ax.get_yticklabels()] == t_lab
    np.testing.assert_array_equal(np.asarray(ax.images[0].get_array()), np.log1p(c))
    cells = {
        (round(t.get_position()[1]), round(t.get_position()[0])): t.get_text() for t in ax.texts
    }
    assert cells == {(i, j): str(c[i, j]) for i, j in zip(*np.nonzero(c), strict=True)}
    assert sum(int(v) for v in cells.values()) == len(local.faulty_runs)  # no run masked here
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("isolated", "true")


def test_example_residuals_figure_divides_by_the_thresholds(local):
    sim, thr = example_run(local, t_end=0.35)
    fig = example_residuals_figure(sim, thr, onset=0.24)
    attr = {
        "luenberger": "r_luenberger",
        "momentum": "r_momentum",
        "innovation": "r_innovation",
        "observer_bank": "r_bank",
    }
    for ax, fam in zip(fig.axes, attr, strict=True):
        assert ax.get_ylabel() == f"|{fam}| / threshold" and ax.get_yscale() == "log"
        r = getattr(sim, attr[fam])
        data = [ln for ln in ax.lines if ln.get_label().startswith("joint")]
        assert len(data) == r.shape[1]
        for j, ln in enumerate(data):
            np.testing.assert_array_equal(ln.get_xdata(), sim.t)
            np.testing.assert_array_equal(ln.get_ydata(), np.abs(r[:, j] / thr[fam][j]))
        assert _hlines(ax) == [1.0]  # the threshold, on every panel
        marks = [0.24] + ([sim.detection.t] if sim.detection is not None else [])
        assert _vlines(ax) == sorted(marks)
    assert fig.axes[-1].get_xlabel() == "t (s)"


def test_campaign_fills_the_fmeca_measured_columns(local):
    chart = load_fmeca().with_measurements(local.fmeca_records())
    sim_rows = [r for r in chart if r.simulated]
    assert sim_rows and all(r.measured is not None for r in sim_rows)
    assert chart.unmatched_records == ()
    for r in sim_rows:
        m = r.measured
        assert 0 <= m.detection_probability <= 1 and m.false_alarm_rate_per_h == 0
        assert m.n_records >= 1
    dc = chart.diagnostic_coverage()
    assert dc.unmeasured == () and 0 < dc.overall <= dc.ceiling
    assert not math.isnan(dc.overall)


def test_campaign_scores_the_confirmed_isolation():
    """A drift is first (provisionally) named an actuator fault and confirmed as a sensor
    fault by the persistence test: the campaign must score the confirmed answer."""
    from faultarm.campaign import CampaignSpec, run_campaign

    spec = CampaignSpec(
        fault_models=("sensor_drift",), joints=(1,), onsets=(1.0,), duration=1.2, repeats=1,
        fault_free_runs=1, calibration_runs=2, seed=5,
    )  # fmt: skip
    res = run_campaign(spec, progress=False)
    run = res.faulty_runs[0]
    assert run["provisional_class"] == "actuator" and run["isolated_class"] == "sensor"
    assert res.records()[0]["isolation_accuracy"] == 1.0
