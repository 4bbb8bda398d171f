"""FMECA chart: the shipped data, validation errors, diagnostic coverage by hand, rendering."""

from __future__ import annotations

import csv
import io
import json
import math
import re

import pytest

from faultarm.faults import FAULT_MODELS
from faultarm.fmeca import (
    FAULT_PARAMETERS,
    PARAMETER_UNITS,
    PER_JOINT_COMPONENTS,
    RESIDUALS,
    SYSTEM_COMPONENTS,
    FMECAChart,
    FMECAError,
    dc_band,
    load_fmeca,
    occurrence_rank,
)

# ------------------------------------------------------------------------------- helpers


def _parameters(kind: str) -> set[str]:
    """The parameter names of a fault model, from the registry."""
    p = FAULT_MODELS[kind].parameter
    return set() if p is None else {p}


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a JSON string is a valid TOML basic string
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def write_chart(tmp_path, rows, n_joints=2, name="chart.toml"):
    """Write a chart file with the given rows (dicts) and return its path."""
    lines = ['title = "test chart"', f"n_joints = {n_joints}", ""]
    for r in rows:
        lines.append("[[rows]]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in r.items()]
        lines.append("")
    p = tmp_path / name
    p.write_text("\n".join(lines))
    return p


def row(id, component, fault_model, rate_fit=100, dangerous=True, **kw):
    """A valid chart row; keyword arguments add or replace fields."""
    d = {
        "id": id,
        "component": component,
        "failure_mode": f"mode {id}",
        "causes": ["cause"],
        "local_effect": "local",
        "system_effect": "system",
        "severity": 5,
        "rate_fit": rate_fit,
        "rate_source": "assumed for the test",
        "detectability": 5,
        "dangerous": dangerous,
        "design_adaptation": "adapt",
        "fault_model": fault_model,
        "residual": "momentum",
    }
    d.update(kw)
    if "rate_per_hour" in kw:
        del d["rate_fit"]
    return d


@pytest.fixture(scope="module")
def shipped() -> FMECAChart:
    return load_fmeca()


# ------------------------------------------------------------------------------- shipped chart


def test_shipped_chart_covers_every_component_of_every_joint(shipped):
    assert shipped.n_joints == 5
    for j in range(1, 6):
        kinds = {r.component for r in shipped.rows if r.joint == j}
        assert kinds == set(PER_JOINT_COMPONENTS), (
            f"joint {j} misses {set(PER_JOINT_COMPONENTS) - kinds}"
        )
    system = {r.component for r in shipped.rows if r.joint is None}
    assert system == set(SYSTEM_COMPONENTS)
    ids = {r.id for r in shipped.rows}
    assert 20 <= len(ids) <= 30
    assert len({r.key for r in shipped.rows}) == len(shipped.rows)


def test_shipped_rows_are_consistent(shipped):
    for r in shipped.rows:
        assert r.fault_model in FAULT_MODELS or (r.fault_model == "not_simulated" and r.reason)
        assert r.residual in RESIDUALS
        assert 1 <= r.severity <= 10 and 1 <= r.detectability <= 10
        assert r.occurrence == occurrence_rank(r.rate_fit)
        assert r.rpn == r.severity * r.occurrence * r.detectability
        assert r.rate_source.strip()
        if r.simulated:
            assert set(r.parameters) == _parameters(r.fault_model)
            assert r.joint is not None
            if r.dangerous:
                assert r.residual != "none", f"{r.key}: a dangerous simulated row names no residual"
        if r.assumed_detection is not None:
            assert not r.simulated and r.assumed_detection_basis


def test_shipped_chart_holds_the_papers_case_and_the_brief_mappings(shipped):
    sat = shipped.row("amplifier-saturation@J3")
    assert sat.fault_model == "amplifier_saturation" and 5.0 in sat.parameters["voltage"]
    assert "Fig. 3" in sat.notes  # the joint-3 override
    by_mode = {(r.component, r.fault_model) for r in shipped.rows}
    for pair in [
        ("encoder", "sensor_offset"),
        ("encoder", "sensor_stuck"),
        ("encoder", "sensor_drift"),
        ("dc_motor", "actuator_effectiveness"),
        ("gearbox", "joint_locked"),
        ("brake", "joint_locked"),
        ("cabling", "actuator_effectiveness"),
        ("controller", "not_simulated"),
    ]:
        assert pair in by_mode
    assert shipped.row("cable-motor-broken@J2").parameters == {"factor": (0.0,)}
    # per-joint overrides: joint 1 (vertical axis) is not gravity-loaded, joint 2 is
    assert not shipped.row("motor-winding-partial-short@J1").dangerous
    assert shipped.row("motor-winding-partial-short@J2").dangerous
    assert shipped.row("amplifier-offset@J4").parameters == {"torque": (0.5,)}
    assert shipped.row("amplifier-offset@J3").parameters == {"torque": (1.0,)}


def test_simulated_scenarios_are_runnable_and_distinct(shipped):
    sc = shipped.simulated_scenarios()
    keys = [(s["fault_model"], s["joint"], tuple(sorted(s["parameters"].items()))) for s in sc]
    assert len(keys) == len(set(keys))
    for s in sc:
        assert set(s) == {"fault_model", "joint", "parameters"}
        assert 1 <= s["joint"] <= 5
        assert set(s["parameters"]) == _parameters(s["fault_model"])
        assert all(isinstance(v, float) for v in s["parameters"].values())
    assert {"fault_model": "amplifier_saturation", "joint": 3, "parameters": {"voltage": 5.0}} in sc
    # every simulated row's every magnitude is asked for
    wanted = {
        k
        for r in shipped.rows
        for k in [
            (s["fault_model"], s["joint"], tuple(sorted(s["parameters"].items())))
            for s in r.scenarios()
        ]
    }
    assert wanted == set(keys)


def test_shipped_chart_without_measurements_credits_only_assumptions(shipped):
    dc = shipped.diagnostic_coverage()
    assumed = [r for r in shipped.rows if r.dangerous and r.assumed_detection is not None]
    lam_d = sum(r.rate_fit for r in shipped.rows if r.dangerous)
    expected = sum(r.rate_fit * r.assumed_detection for r in assumed) / lam_d
    assert dc.overall == pytest.approx(expected)
    assert dc.lambda_d_per_h == pytest.approx(lam_d * 1e-9)
    assert all(v == 0.0 for v in dc.per_joint.values())
    assert len(dc.unmeasured) == sum(r.dangerous and r.simulated for r in shipped.rows)
    assert shipped.diagnostic_coverage(include_assumed=False).overall == 0.0


# ------------------------------------------------------------------------------- validation


def test_dangling_fault_model_names_file_row_and_field(tmp_path):
    p = write_chart(
        tmp_path,
        [
            row(
                "a",
                "encoder",
                "sensor_offset",
                parameters={"offset": 0.01},
                residual="observer_bank",
            ),
            row("b", "dc_motor", "motor_overheat", failure_mode="Overheat"),
        ],
    )
    with pytest.raises(FMECAError) as e:
        load_fmeca(p)
    msg = str(e.value)
    assert str(p) in msg
    assert "rows[1]" in msg and "dc_motor / Overheat" in msg
    assert "fault_model" in msg and "motor_overheat" in msg


def test_missing_field_names_the_row_and_field(tmp_path):
    bad = row("a", "gearbox", "joint_locked", failure_mode="Jam")
    del bad["severity"]
    p = write_chart(tmp_path, [bad])
    with pytest.raises(
        FMECAError, match=r"rows\[0\] \(gearbox / Jam\): severity: required field missing"
    ):
        load_fmeca(p)


@pytest.mark.parametrize(
    "fields, pattern",
    [
        (
            {"fault_model": "sensor_offset", "parameters": {"rate": 0.01}},
            r"parameters: fault model 'sensor_offset' takes \['offset'\]",
        ),
        (
            {"fault_model": "actuator_effectiveness", "parameters": {"factor": 1.0}},
            r"parameters\.factor: actuator_effectiveness with factor = 1 is no fault",
        ),
        (
            {"fault_model": "actuator_effectiveness", "parameters": {"factor": 1.5}},
            r"parameters\.factor: factor must be in \[0, 1\] \(1\), got 1\.5",
        ),
        (
            {"fault_model": "sensor_offset", "parameters": {"offset": 4.0}},
            r"parameters\.offset: offset must be in \[-3\.14159, 3\.14159\] \(rad\), got 4\.0",
        ),
        (
            {"fault_model": "joint_locked", "residual": "kalman"},
            r"residual: unknown residual 'kalman'",
        ),
        ({"fault_model": "not_simulated"}, r"reason: required"),
        (
            {"fault_model": "joint_locked", "severity": 11},
            r"severity: expected an integer in 1\.\.10",
        ),
        ({"fault_model": "joint_locked", "rate_fit": -3}, r"rate_fit: expected a positive"),
        (
            {"fault_model": "joint_locked", "joints": [1, 7]},
            r"joints: joint 7 is not an integer in 1\.\.2",
        ),
        (
            {
                "fault_model": "joint_locked",
                "assumed_detection": 0.5,
                "assumed_detection_basis": "x",
            },
            r"assumed_detection: only for not_simulated",
        ),
        ({"fault_model": "joint_locked", "colour": "red"}, r"colour: unknown field"),
    ],
)
def test_invalid_rows_are_rejected(tmp_path, fields, pattern):
    p = write_chart(tmp_path, [row("x", "gearbox", **fields)])
    with pytest.raises(FMECAError, match=pattern) as e:
        load_fmeca(p)
    assert "rows[0] (gearbox / mode x)" in str(e.value)


def test_system_component_cannot_be_simulated_and_ids_are_unique(tmp_path):
    p = write_chart(tmp_path, [row("c", "controller", "joint_locked")])
    with pytest.raises(
        FMECAError, match=r"rows\[0\] \(controller / mode c\): fault_model: a system component"
    ):
        load_fmeca(p)
    r = row("g", "gearbox", "joint_locked")
    p = write_chart(tmp_path, [r, dict(r)])
    with pytest.raises(FMECAError, match=r"rows\[1\].*id: 'g' already used by rows\[0\]"):
        load_fmeca(p)


def test_bad_override_names_the_joint(tmp_path):
    p = tmp_path / "ov.toml"
    p.write_text(
        write_chart(tmp_path, [row("g", "gearbox", "joint_locked", failure_mode="Jam")]).read_text()
        + "[rows.joint_overrides.2]\nseverity = 0\n"
    )
    with pytest.raises(
        FMECAError, match=r"rows\[0\] \(gearbox / Jam\), joint 2 \(joint_overrides\.2\): severity"
    ):
        load_fmeca(p)


def test_toml_syntax_error_names_the_file(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("n_joints = 5\n[[rows]\n")
    with pytest.raises(FMECAError, match=r"broken\.toml: not valid TOML"):
        load_fmeca(p)


# ------------------------------------------------------------------------------- coverage


def small_chart(tmp_path) -> FMECAChart:
    """Five rows with round numbers; measured values are given by ``small_records``."""
    rows = [
        # joint 1: sensor offset at two magnitudes, 200 FIT, dangerous
        row(
            "enc",
            "encoder",
            "sensor_offset",
            rate_fit=200,
            parameters={"offset": [0.01, 0.02]},
            joints=[1],
            residual="observer_bank",
        ),
        # joint 1: open motor, 4e-7 /h = 400 FIT, dangerous
        row(
            "mot",
            "dc_motor",
            "actuator_effectiveness",
            rate_per_hour=4e-7,
            parameters={"factor": 0.0},
            joints=[1],
        ),
        # joint 2: amplifier saturation, 300 FIT, dangerous
        row(
            "amp",
            "servo_amplifier",
            "amplifier_saturation",
            rate_fit=300,
            parameters={"voltage": 5.0},
            joints=[2],
        ),
        # joint 2: not simulated, no credit, 100 FIT, dangerous
        row(
            "brk",
            "brake",
            "not_simulated",
            rate_fit=100,
            reason="latent",
            joints=[2],
            residual="none",
        ),
        # controller: not simulated, assumed detection 0.6, 1000 FIT, dangerous
        row(
            "cpu",
            "controller",
            "not_simulated",
            rate_fit=1000,
            reason="whole controller",
            residual="none",
            assumed_detection=0.6,
            assumed_detection_basis="watchdog",
        ),
        # joint 2: not dangerous, must not count
        row(
            "gbx",
            "gearbox",
            "actuator_torque",
            rate_fit=5000,
            dangerous=False,
            parameters={"torque": -1.0},
            joints=[2],
        ),
    ]
    return load_fmeca(write_chart(tmp_path, rows, n_joints=2))


def small_records():
    return [
        {
            "fault_model": "sensor_offset",
            "joint": 1,
            "offset": 0.01,
            "detection_probability": 0.8,
            "false_alarm_rate_per_h": 0.0,
            "delay_median_s": 0.010,
            "delay_p95_s": 0.030,
            "isolation_accuracy": 0.7,
        },
        {
            "fault_model": "sensor_offset",
            "joint": 1,
            "offset": 0.02,
            "detection_probability": 1.0,
            "false_alarm_rate_per_h": 0.2,
            "delay_median_s": 0.004,
            "delay_p95_s": 0.010,
            "isolation_accuracy": 0.9,
        },
        {
            "fault_model": "actuator_effectiveness",
            "joint": 1,
            "factor": 0.0,
            "detection_probability": 1.0,
            "false_alarm_rate_per_h": 0.0,
            "delay_median_s": 0.002,
            "delay_p95_s": 0.003,
            "isolation_accuracy": 1.0,
        },
        {
            "fault_model": "amplifier_saturation",
            "joint": 2,
            "parameters": {"voltage": 5.0},
            "detection_probability": 0.5,
            "false_alarm_rate_per_h": 0.1,
            "delay_median_s": 0.005,
            "delay_p95_s": 0.02,
            "isolation_accuracy": 0.6,
        },
        {
            "fault_model": "actuator_torque",
            "joint": 2,
            "torque": -1.0,
            "detection_probability": 0.3,
            "false_alarm_rate_per_h": 0.0,
            "delay_median_s": float("nan"),
            "delay_p95_s": float("nan"),
            "isolation_accuracy": 0.5,
        },
    ]


def test_diagnostic_coverage_by_hand(tmp_path):
    chart = small_chart(tmp_path).with_measurements(small_records())
    # λ_d  = 200 + 400 + 300 + 100 + 1000 = 2000 FIT (the 5000 FIT gearbox row is not dangerous)
    # λ_dd = 200 × mean(0.8, 1.0) + 400 × 1.0 + 300 × 0.5 + 100 × 0 + 1000 × 0.6
    #      = 180 + 400 + 150 + 0 + 600 = 1330 FIT
    dc = chart.diagnostic_coverage()
    assert dc.lambda_d_per_h == pytest.approx(2000e-9)
    assert dc.lambda_dd_per_h == pytest.approx(1330e-9)
    assert dc.overall == pytest.approx(0.665)
    assert dc.band == "low"
    # joint 1: (180 + 400) / 600; joint 2: 150 / 400; system: 600 / 1000
    assert dc.per_joint == pytest.approx({1: 580 / 600, 2: 150 / 400})
    assert dc.per_joint_band == {1: "medium", 2: "none"}
    assert dc.system == pytest.approx(0.6)
    assert dc.assumed == ("cpu",) and dc.unmeasured == ()
    # ceiling: every simulated row detected: (200 + 400 + 300 + 0 + 600) / 2000
    assert dc.ceiling == pytest.approx(0.75)
    # without the assumed credit: 730 / 2000
    strict = chart.diagnostic_coverage(include_assumed=False)
    assert strict.overall == pytest.approx(0.365) and strict.band == "none"


def test_rate_per_hour_converts_to_the_right_occurrence_rank(tmp_path):
    chart = small_chart(tmp_path)
    mot = chart.row("mot@J1")
    assert mot.rate_fit == 400.0  # 4e-7 /h, not 399.99999999999994
    assert mot.occurrence == 7  # [300, 1000) FIT
    assert chart.row("enc@J1").occurrence == 6  # 200 FIT in [100, 300)
    assert chart.row("gbx@J2").occurrence == 9  # 5000 FIT in [3000, 10000)


@pytest.mark.parametrize(
    "dc, band",
    [
        (0.0, "none"),
        (0.5999, "none"),
        (0.60, "low"),
        (0.8999, "low"),
        (0.90, "medium"),
        (0.9899, "medium"),
        (0.99, "high"),
        (1.0, "high"),
        (math.nan, "n/a"),
    ],
)
def test_dc_bands(dc, band):
    assert dc_band(dc) == band


# ------------------------------------------------------------------------------- measurements


def test_with_measurements_fills_the_columns(tmp_path):
    base = small_chart(tmp_path)
    recs = small_records() + [
        {"fault_model": "joint_locked", "joint": 1, "detection_probability": 1.0}  # no such row
    ]
    chart = base.with_measurements(recs)
    assert all(r.measured is None for r in base.rows)  # the original is untouched
    enc = chart.row("enc@J1").measured
    assert enc.n_records == 2
    assert enc.detection_probability == pytest.approx(0.9)
    assert enc.false_alarm_rate_per_h == pytest.approx(0.1)
    assert enc.delay_median_s == pytest.approx(0.007)
    assert enc.delay_p95_s == pytest.approx(0.020)
    assert enc.isolation_accuracy == pytest.approx(0.8)
    gbx = chart.row("gbx@J2").measured
    assert math.isnan(gbx.delay_median_s) and gbx.detection_probability == pytest.approx(0.3)
    assert chart.row("brk@J2").measured is None and chart.row("cpu").measured is None
    assert [r["fault_model"] for r in chart.unmatched_records] == ["joint_locked"]

    md = chart.to_markdown()
    assert "P detect" in md and "| 0.900 |" in md
    table = list(csv.DictReader(io.StringIO(chart.to_csv())))
    by_key = {t["key"]: t for t in table}
    assert float(by_key["enc@J1"]["detection_probability"]) == pytest.approx(0.9)
    assert by_key["brk@J2"]["detection_probability"] == ""
    assert by_key["gbx@J2"]["delay_median_s"] == ""


def test_records_without_magnitude_match_all_magnitudes_and_dataframes_work(tmp_path):
    pd = pytest.importorskip("pandas")
    base = small_chart(tmp_path)
    from_df = base.with_measurements(pd.DataFrame(small_records()))
    from_list = base.with_measurements(small_records())
    assert from_df.row("enc@J1").measured == from_list.row("enc@J1").measured
    assert from_df.diagnostic_coverage().overall == pytest.approx(0.665)
    # a record that names a magnitude the row does not have does not match it
    off = base.with_measurements(
        [{"fault_model": "sensor_offset", "joint": 1, "offset": 0.5, "detection_probability": 1.0}]
    )
    assert off.row("enc@J1").measured is None and len(off.unmatched_records) == 1
    # without a magnitude, a record applies to the row
    anymag = base.with_measurements(
        [{"fault_model": "sensor_offset", "joint": 1, "detection_probability": 0.4}]
    )
    assert anymag.row("enc@J1").measured.detection_probability == pytest.approx(0.4)


@pytest.mark.parametrize(
    "rec, pattern",
    [
        (
            {"fault_model": "sensor_offset", "joint": 1, "detection_probability": 1.5},
            r"records\[0\]: detection_probability",
        ),
        (
            {"fault_model": "sensor_offset", "joint": 1},
            r"records\[0\]: detection_probability: required",
        ),
        (
            {"fault_model": "sensor_bias", "joint": 1, "detection_probability": 0.5},
            r"records\[0\]: fault_model",
        ),
        (
            {"fault_model": "sensor_offset", "joint": 0, "detection_probability": 0.5},
            r"records\[0\]: joint",
        ),
    ],
)
def test_bad_records_are_rejected(tmp_path, rec, pattern):
    with pytest.raises(FMECAError, match=pattern):
        small_chart(tmp_path).with_measurements([rec])


# ------------------------------------------------------------------------------- rendering


def _md_rpns(md: str) -> list[int]:
    return [int(m.group(1)) for m in re.finditer(r"^\| (\d+) \|", md, re.M)]


def test_rendering_sorts_by_rpn(shipped):
    rpns = _md_rpns(shipped.to_markdown())
    assert len(rpns) == len(shipped.rows)
    assert rpns == sorted(rpns, reverse=True)
    assert rpns[0] == max(r.rpn for r in shipped.rows)
    assert rpns != [r.rpn for r in shipped.rows]  # file order is not RPN order: sorting did work

    table = list(csv.DictReader(io.StringIO(shipped.to_csv())))
    csv_rpns = [int(t["rpn"]) for t in table]
    assert csv_rpns == rpns
    assert [t["key"] for t in table] == [r.key for r in shipped.sorted_rows()]

    page = shipped.to_html()
    assert (
        page.startswith("<!DOCTYPE html>")
        and "<style>" in page
        and page.rstrip().endswith("</html>")
    )
    html_rpns = [int(x) for x in re.findall(r"<tr[^>]*><td>(\d+)</td>", page)]
    assert html_rpns == rpns


def test_csv_round_trips_parameters_and_writes_files(tmp_path, shipped):
    out = tmp_path / "chart.csv"
    assert shipped.to_csv(out) is None
    table = list(csv.DictReader(out.open()))
    sat = next(t for t in table if t["key"] == "amplifier-saturation@J3")
    assert json.loads(sat["parameters"]) == {"voltage": [5.0, -5.0]}
    assert sat["fault_model"] == "amplifier_saturation"
    assert float(sat["rate_per_hour"]) == pytest.approx(float(sat["rate_fit"]) * 1e-9)


def test_markdown_escapes_pipes(tmp_path):
    p = write_chart(tmp_path, [row("g", "gearbox", "joint_locked", failure_mode="a | b")])
    md = load_fmeca(p).to_markdown(summary=False)
    body = md.splitlines()[2]
    assert "a \\| b" in body
    cells = re.split(r"(?<!\\)\|", body)
    assert len(cells) == len(md.splitlines()[0].split("|"))


def test_vocabulary_reads_the_registry():
    assert list(FAULT_PARAMETERS) == list(FAULT_MODELS)
    for kind, m in FAULT_MODELS.items():
        assert set(FAULT_PARAMETERS[kind]) == _parameters(kind)
        if m.parameter is not None:
            assert PARAMETER_UNITS[m.parameter] == m.unit
    assert set(PARAMETER_UNITS) == {m.parameter for m in FAULT_MODELS.values()} - {None}


def test_html_marks_dangerous_rows_and_cells_carry_the_registry_units(shipped):
    page = shipped.to_html()
    assert page.count('<tr class="dangerous">') == sum(r.dangerous for r in shipped.rows)
    md = shipped.to_markdown(summary=False)
    header = [h.strip() for h in md.splitlines()[0].strip("|").split("|")]
    assert "P detect" not in header  # nothing measured yet
    sat = next(line for line in md.splitlines()[2:] if "| amplifier-saturation@J3 |" in line)
    assert "amplifier_saturation (voltage = 5; -5 V)" in sat
    factor = next(line for line in md.splitlines()[2:] if "| cable-motor-broken@J2 |" in line)
    assert "actuator_effectiveness (factor = 0)" in factor  # dimensionless: no unit
    measured = shipped.with_measurements(
        [{"fault_model": "amplifier_saturation", "joint": 3, "detection_probability": 0.875}]
    )
    md = measured.to_markdown(summary=False)
    header = [h.strip() for h in md.splitlines()[0].strip("|").split("|")]
    i = header.index("P detect")
    row = next(line for line in md.splitlines()[2:] if "| amplifier-saturation@J3 |" in line)
    cells = [c.strip() for c in re.split(r"(?<!\\)\|", row.strip("|"))]
    assert cells[i] == "0.875"
