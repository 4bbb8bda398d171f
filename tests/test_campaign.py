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
    with pytest.raises(ValueError, match="unknown keys"):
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


def test_figures(local):
    for fig in (delay_figure(local), roc_figure(local), confusion_figure(local)):
        assert isinstance(fig, Figure) and fig.axes
    sim, thr = example_run(local, t_end=0.35)
    fig = example_residuals_figure(sim, thr, onset=0.24)
    assert isinstance(fig, Figure) and len(fig.axes) == 4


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
