"""Plant and model mismatch (issue 19): each option changes the plant or the model as stated,
the options parse from scenario files and campaign specs (errors naming the key), and the grid's
statistics are the counts over its runs."""

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import faultarm as fa
from faultarm.campaign import CampaignSpec, run_campaign
from faultarm.campaign.grid import GridSpec, cell_metrics, run_grid
from faultarm.errors import RobotFileWarning, ScenarioError
from faultarm.fdi import FDISetup
from faultarm.scenario import Scenario
from faultarm.simulation import ClosedLoop, Residuals, Sensors
from faultarm.variants import Mismatch, Payload, perturbed_robot, with_friction, with_payload


@pytest.fixture(scope="module")
def puma():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        return fa.Robot.load("puma560")


def _point_mass_gravity(robot, m, com_tool, q, h=1e-6):
    """The joint torque of gravity on a point mass m at com_tool (tool frame): ∂U/∂q of
    U = −m g·p(q), p from the forward kinematics (central differences)."""
    g = robot.gravity_vector

    def u(qq):
        t = robot.fk(qq)
        p = t[:3, :3] @ np.asarray(com_tool) + t[:3, 3]
        return -m * float(g @ p)

    out = np.zeros(robot.n)
    for i in range(robot.n):
        dq = np.zeros(robot.n)
        dq[i] = h
        out[i] = (u(q + dq) - u(q - dq)) / (2 * h)
    return out


@pytest.mark.parametrize("name", ["paper5", "puma560"])
def test_payload_adds_m_g_lever_to_the_gravity_torque(name, puma, paper5):
    robot = paper5 if name == "paper5" else puma
    rng = np.random.default_rng(1)
    p = Payload(2.5, com=(0.01, -0.02, 0.07))
    heavy = with_payload(robot, p)
    for _ in range(5):
        q = rng.uniform(-1, 1, robot.n)
        dg = heavy.gravity(q) - robot.gravity(q)
        ref = _point_mass_gravity(robot, p.mass, p.com, q)
        np.testing.assert_allclose(dg, ref, atol=1e-7 * max(1.0, abs(ref).max()))
        assert abs(ref).max() > 0.1  # the payload weighs on some joint
    # a payload with an inertia changes the mass matrix by its parallel-axis inertia only
    pi = Payload(1.0, com=(0.0, 0.0, 0.05), inertia=np.diag([0.01, 0.02, 0.03]))
    a, b = with_payload(robot, pi), with_payload(robot, Payload(1.0, com=(0.0, 0.0, 0.05)))
    q = rng.uniform(-1, 1, robot.n)
    np.testing.assert_allclose(a.gravity(q), b.gravity(q), atol=1e-12)
    assert not np.allclose(a.mass_matrix(q), b.mass_matrix(q))


def test_payload_switches_the_plant_in_the_core_at_its_time(paper5):
    """The core's plant takes the payload at t: the run is the run without it up to t
    exactly, and after it the momentum residual (whose model is the nominal arm) settles on
    the payload's gravity torque, robot.gravity of the robot with the payload less the
    robot's, at the held configuration."""
    t_pick = 2.0
    p = Payload(1.5, com=(0.0, 0.0, 0.05), time=t_pick)
    s0 = FDISetup.default(paper5)
    s1 = FDISetup.default(paper5, payload=p)
    sensors = Sensors.ideal(paper5)
    runs = []
    for s in (s0, s1):
        cl = ClosedLoop(
            s.robot,
            s.design,
            s.x0,
            sensors=sensors,
            residuals=Residuals.fdi(),
            payload=s.payload,
        )
        runs.append(cl.run(5.0))
    a, b = runs
    k = int(np.searchsorted(a.t, t_pick - 1e-12))
    assert a.t[k] == pytest.approx(t_pick)
    np.testing.assert_array_equal(a.q[: k + 1], b.q[: k + 1])
    assert not np.array_equal(a.q[k + 2], b.q[k + 2])
    q_end = b.q[-1]
    dg = with_payload(paper5, p).gravity(q_end) - paper5.gravity(q_end)
    assert abs(b.qd[-1]).max() < 1e-3
    r = b.r_momentum[-1]
    # r estimates the torque the model does not explain: minus the extra gravity load
    np.testing.assert_allclose(-r, dg, atol=0.02 * abs(dg).max())
    assert abs(a.r_momentum[-1]).max() < 0.02 * abs(dg).max()
    assert abs(dg).max() > 1.0


def test_friction_variants(puma):
    none = with_friction(puma, coulomb="none", viscous="none")
    d = puma.to_dict()
    for jt in d["joints"]:
        jt["motor"].pop("coulomb_friction", None)
        jt["motor"]["viscous_friction"] = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        manual = fa.Robot.from_dict(d)
    assert none.to_dict() == manual.to_dict()
    qd = np.linspace(-1.0, 1.0, puma.n)
    np.testing.assert_array_equal(none.friction(qd), np.zeros(puma.n))
    assert abs(puma.friction(qd)).max() > 1.0
    # the friction is viscous + Coulomb, each scaled by its factor
    coul = with_friction(puma, viscous="none").friction(qd)
    visc = with_friction(puma, coulomb="none").friction(qd)
    np.testing.assert_allclose(puma.friction(qd), coul + visc, rtol=1e-12, atol=1e-12)
    scaled = with_friction(puma, coulomb=0.5, viscous=2.0).friction(qd)
    np.testing.assert_allclose(scaled, 0.5 * coul + 2.0 * visc, rtol=1e-12, atol=1e-12)
    assert with_friction(puma) is puma
    with pytest.raises(ValueError, match="coulomb"):
        with_friction(puma, coulomb="some")
    with pytest.raises(ValueError, match="viscous"):
        with_friction(puma, viscous=-1.0)


def test_parameter_error_and_its_old_home(paper5):
    from faultarm import fdi
    from faultarm.fdi import setup as fdi_setup

    assert fdi.perturbed_robot is perturbed_robot is fdi_setup.perturbed_robot
    e = 0.05
    r = perturbed_robot(paper5, e, seed=3)
    for a, b in zip(paper5.to_dict()["joints"], r.to_dict()["joints"], strict=True):
        ratio = b["link"]["mass"] / a["link"]["mass"]
        assert min(abs(ratio - 1 - e), abs(ratio - 1 + e)) < 1e-12
        for k in ("rotor_inertia", "viscous_friction", "torque_constant"):
            ratio = b["motor"][k] / a["motor"][k]
            assert min(abs(ratio - 1 - e), abs(ratio - 1 + e)) < 1e-12
        assert a["motor"]["gear_ratio"] == b["motor"]["gear_ratio"]


def test_mismatch_builds_the_plant_and_the_model(puma):
    m = Mismatch(parameter_error=0.05, plant_coulomb="none", model_coulomb=2.0)
    plant = m.plant(puma)
    assert not np.any(plant.motors.coulomb_friction)
    model = m.residual_model(plant)
    ref = perturbed_robot(plant, 0.05, 0)
    assert model.to_dict() == ref.to_dict()  # twice no Coulomb friction is none
    m2 = Mismatch(model_coulomb="none")
    assert m2.plant(puma) is puma
    np.testing.assert_array_equal(
        m2.residual_model(puma).motors.coulomb_friction, np.zeros((puma.n, 2))
    )
    assert Mismatch().residual_model(puma) is None and Mismatch().exact
    setup = FDISetup.default(puma, mismatch=Mismatch(model_coulomb="none"))
    assert not np.any(setup.residual_model.motors.coulomb_friction)
    assert np.any(setup.robot.motors.coulomb_friction)
    with pytest.raises(ValueError, match="not both"):
        FDISetup.default(puma, mismatch=Mismatch(), residual_model=puma)
    for bad in ({"parameter_error": 1.0}, {"model_viscous": "half"}, {"parameter_error_seed": -1}):
        with pytest.raises(ValueError):
            Mismatch(**bad)


SCENARIO = """
robot = "paper5"
t_end_s = 0.3
[sensors]
noise_counts = 2.0
[mismatch]
parameter_error = 0.05
parameter_error_seed = 4
model_coulomb = "none"
model_viscous = 0.5
[payload]
mass_kg = 1.5
com_m = [0.0, 0.0, 0.05]
time_s = 0.1
"""


def test_scenario_file_options(tmp_path, paper5):
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO)
    sc = Scenario.from_toml(p)
    assert sc.payload == Payload(1.5, com=(0.0, 0.0, 0.05), time=0.1)
    ref = with_friction(perturbed_robot(paper5, 0.05, 4), coulomb="none", viscous=0.5)
    assert sc.residuals.model.to_dict() == ref.to_dict()
    # the noise reaches the sensors: 2 counts of the 4000-count encoders on the motor side
    step = 2 * math.pi / (4000 * np.abs(paper5.motors.gear_ratio))
    np.testing.assert_allclose(sc.sensors.noise_std, 2.0 * step)
    res = sc.run()
    assert res.t[-1] == pytest.approx(0.3, abs=2e-4)
    bad = {
        'model_coulomb = "none"': ('model_coulomb = "sometimes"', "model_coulomb"),
        "mass_kg = 1.5": ("mass_kg = -1.5", "mass_kg"),
        "time_s = 0.1": ("time_s = 0.5", "time_s"),
        "parameter_error = 0.05": ("parameter_error = 1.5", "parameter_error"),
        "com_m = [0.0, 0.0, 0.05]": ("com_m = [0.0, 0.05]", "com_m"),
    }
    for old, (new, key) in bad.items():
        p.write_text(SCENARIO.replace(old, new))
        with pytest.raises(ScenarioError) as e:
            Scenario.from_toml(p)
        msg = str(e.value)
        assert key in msg and str(p) in msg and "line" in msg, msg
    p.write_text(SCENARIO + "\n[payload.extra]\n")
    with pytest.raises(ScenarioError, match="extra"):
        Scenario.from_toml(p)


SPEC = """
[campaign]
duration = 1.0
fault_free_runs = 1
[scenario]
robot = "puma560"
noise_counts = 1.5
parameter_error = 0.02
plant_coulomb = 0.5
model_coulomb = "none"
model_viscous = "exact"
[payload]
mass = 2.0
com = [0.0, 0.0, 0.1]
inertia = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]
time = 0.5
[faults]
models = ["actuator_torque"]
joints = [2]
onsets = [0.6]
[thresholds]
runs = 2
"""


def test_campaign_spec_options(tmp_path, puma):
    p = tmp_path / "c.toml"
    p.write_text(SPEC)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        spec = CampaignSpec.from_toml(p)
        setup = spec.setup()
    m = spec.mismatch()
    assert m.payload.mass == 2.0 and m.payload.time == 0.5
    np.testing.assert_allclose(
        setup.robot.motors.coulomb_friction, 0.5 * puma.motors.coulomb_friction
    )
    assert not np.any(setup.residual_model.motors.coulomb_friction)
    assert setup.payload == m.payload
    assert setup.payload_robot.to_dict()["joints"][-1]["link"]["mass"] == pytest.approx(
        puma.to_dict()["joints"][-1]["link"]["mass"] + 2.0
    )
    step = 2 * math.pi / (4000 * np.abs(puma.motors.gear_ratio))
    np.testing.assert_allclose(setup.sensors.noise_std, 1.5 * step)
    assert CampaignSpec.from_dict(spec.to_dict()) == spec
    bad = {
        'model_coulomb = "none"': ('model_coulomb = "off"', "model_coulomb"),
        "plant_coulomb = 0.5": ("plant_coulomb = -0.5", "plant_coulomb"),
        "time = 0.5": ("time = 2.0", "time"),
        "mass = 2.0": ("mass = -2.0", "mass"),
        "inertia = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]": (
            "inertia = [[0.01, 0.0], [0.0, 0.01]]",
            "inertia",
        ),
    }
    for old, (new, key) in bad.items():
        p.write_text(SPEC.replace(old, new))
        with pytest.raises(ScenarioError) as e, warnings.catch_warnings():
            warnings.simplefilter("ignore", RobotFileWarning)
            CampaignSpec.from_toml(p)
        msg = str(e.value)
        assert key in msg and str(p) in msg and "line" in msg, msg


def test_a_campaign_with_payload_runs_the_same_in_batch_and_alone(puma):
    """A payload in a campaign: run_batch (lockstep lanes) gives the peaks and events a
    ClosedLoop of the same run records."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        setup = FDISetup.default(puma, payload=Payload(3.0, com=(0.0, 0.0, 0.1), time=0.4))
    thr = {"momentum": np.full(puma.n, 1e3)}
    runs = [([], s) for s in range(8)]
    out = setup.run_batch(runs, 0.8, thresholds=thr, splits=[0.4] * 8)
    assert any(o["lockstep"] for o in out)
    cl = setup.closed_loop([], seed=5, thresholds=thr)
    rec = cl.run(0.8)
    before = rec.t < 0.4 - 1e-12
    for fam, series in (("momentum", rec.r_momentum), ("innovation", rec.r_innovation)):
        np.testing.assert_array_equal(out[5]["peak_before"][fam], abs(series[before]).max(axis=0))
        np.testing.assert_array_equal(out[5]["peak_after"][fam], abs(series[~before]).max(axis=0))
    # the payload shows after its time, on the momentum residual of the loaded joints
    assert out[5]["peak_after"]["momentum"][1] > 5 * out[5]["peak_before"]["momentum"][1]


def test_a_decision_rule_decides_the_runs(paper5):
    spec = CampaignSpec(
        fault_models=("actuator_torque",), joints=(1,), onsets=(0.5,), duration=1.0,
        fault_free_runs=1, calibration_runs=2,
    )  # fmt: skip
    seen = {}

    def deaf(setup, thresholds, calibration):
        seen["calibration"] = len(calibration)
        return setup.decision({k: 1e6 * v for k, v in thresholds.for_decision().items()})

    plain = run_campaign(spec, progress=False)
    ruled = run_campaign(spec, progress=False, decision=deaf)
    assert seen["calibration"] == 2
    assert plain.faulty_runs[0]["outcome"] == "detected"
    assert ruled.faulty_runs[0]["outcome"] == "missed"
    assert ruled.thresholds.to_dict() == plain.thresholds.to_dict()


def test_a_small_grid_counts_its_runs(tmp_path):
    base = CampaignSpec(
        fault_models=("actuator_torque", "sensor_offset", "sensor_stuck"), onsets=(0.4,),
        duration=0.9, fault_free_runs=2, calibration_runs=2,
    )  # fmt: skip
    grid = GridSpec(
        base=base,
        robots=("paper5",),
        joints=(1, 3),
        model_errors=(0.0, 0.1),
        plant_friction=("none", "published"),
        residual_models=("nominal", "identified"),
        decisions=("fixed", "sequential"),
        target_error=0.1,
        target_fault_free_hours=0.001,
    )
    res = run_grid(grid, progress=False, identify=None)
    assert len(res.cells) == 1 * 2 * 2 * 2 * 2
    ran = [c for c in res.cells if c.result is not None]
    # per decision: nominal at 0 and 10 %, identified (pending: the exact model) once
    assert len(ran) == 6
    for c in res.cells:
        if c.decision == "sequential" and c.result is not None:
            assert c.result.spec.rule == "cusum" and "per 100 h" in c.note
        if c.plant_friction == "published":  # paper5 has no published Coulomb friction
            assert c.status.startswith("same_as")
            twin = res.cell(c.robot, c.model_error, "none", c.residual_model, c.decision)
            assert c.metrics == twin.metrics
        elif c.residual_model == "identified":
            assert c.status == "identified: pending"
    # the target cell ran the fault-free hours asked for
    t = res.cell("paper5", 0.1, "none", "nominal", "fixed")
    assert t.result.spec.fault_free_runs == math.ceil(0.001 * 3600 / 0.9)
    # every statistic is the count over the cell's runs
    for c in ran:
        runs = c.result.runs
        iso = {tuple(m) for m in c.isolable}
        faulty = [r for r in runs if r["fault_model"] != "none"]
        det = [
            r for r in faulty if not math.isnan(r["detection_t"]) and r["detection_t"] >= r["onset"]
        ]
        missed = [r for r in faulty if math.isnan(r["detection_t"])]
        m = c.metrics
        assert m["detected"] == len(det) and m["missed"] == len(missed)
        assert m["detection_probability"] == len(det) / (len(det) + len(missed))
        det_iso = [r for r in det if (r["fault_model"], r["joint"], r["value"], r["onset"]) in iso]
        right = [
            r for r in det_iso
            if (r["isolated_class"], r["isolated_joint"])
            == (fa.faults.fault_class(r["fault_model"]), r["joint"])
        ]  # fmt: skip
        assert m["isolated_correctly"] == len(right)
        assert m["isolation_accuracy"] == len(right) / len(det_iso)
        dete = {tuple(x) for x in c.detectable}
        assert iso <= dete  # an isolable mode is detectable

        def key(r):
            return (r["fault_model"], r["joint"], r["value"], r["onset"])

        det_d = [r for r in det if key(r) in dete]
        missed_d = [r for r in missed if key(r) in dete]
        assert m["detectable_detected"] == len(det_d)
        assert m["detectable_missed"] == len(missed_d)
        assert m["detection_probability_detectable"] == len(det_d) / (len(det_d) + len(missed_d))
        alarms = sum(
            1 for r in runs
            if not math.isnan(r["detection_t"]) and (r["fault_model"] == "none" or r["detection_t"] < r["onset"])
        )  # fmt: skip
        hours = sum(
            (min(r["detection_t"], r["t_end"]) if r["fault_model"] == "none" and not math.isnan(r["detection_t"])
             else r["t_end"] if r["fault_model"] == "none"
             else min(r["detection_t"], r["onset"]) if not math.isnan(r["detection_t"])
             else r["onset"])
            for r in runs
        ) / 3600  # fmt: skip
        assert m["false_alarms"] == alarms
        assert m["fault_free_hours"] == pytest.approx(hours, rel=1e-12)
        delays = sorted(r["detection_t"] - r["onset"] for r in det)
        assert m["delay_median_s"] == pytest.approx(float(np.median(delays)), abs=1e-12)
        assert c.roc["scale"] and len(c.roc["detection_probability"]) == len(c.roc["scale"])
    # the isolable modes come from the structure; with none, nothing counts for isolation
    assert ran[0].isolable
    assert math.isnan(cell_metrics(ran[0].result, set())["isolation_accuracy"])
    # the outputs
    md = res.table_markdown()
    assert md.count("\n") == len(res.cells) + 2
    assert "identified: pending" in md
    s = res.summary()
    assert s["cost"]["cells_run"] == 6 and s["cost"]["steps"] > 0


def test_grid_spec_file(tmp_path):
    p = tmp_path / "g.toml"
    p.write_text('[campaign]\nduration = 4.0\n[grid]\nrobots = ["paper5"]\nmodel_errors = [0.0]\n')
    g = GridSpec.from_toml(p)
    assert g.robots == ("paper5",) and g.model_errors == (0.0,) and g.base.duration == 4.0
    p.write_text('[grid]\nresidual_models = ["nominal", "guessed"]\n')
    with pytest.raises(ScenarioError) as e:
        GridSpec.from_toml(p)
    assert "residual_models" in str(e.value) and "line 2" in str(e.value)
    p.write_text("[grid]\nrobotz = 1\n")
    with pytest.raises(ScenarioError, match="robotz"):
        GridSpec.from_toml(p)
    example = Path(fa.__file__).parent / "models" / "grid_example.toml"
    g = GridSpec.from_toml(example)
    assert g.robots == ("paper5", "puma560") and g.target_fault_free_hours == 1.0


def test_isolable_modes_by_their_predicted_signatures(paper5):
    """A mode is isolable when its predicted signature is not empty and differs from those of
    the modes of another class or joint: a jam at rest (no motion, no signature) is not; a
    torque on joint 1 is; a mode whose signature another class or joint shares is not."""
    from faultarm.fdi import (
        ISOLABILITY_WINDOW,
        calibrate_thresholds,
        isolable_modes,
        structural_signatures,
    )

    setup = FDISetup.default(paper5)
    thr = calibrate_thresholds(setup, n_runs=2)
    modes = [
        ("actuator_torque", 1, 5.0, 3.0),
        ("actuator_torque", 2, 5.0, 3.0),
        ("joint_locked", 2, 0.0, 3.0),
        ("sensor_offset", 1, 0.01, 3.0),
        ("sensor_drift", 1, 0.02, 3.0),
    ]
    runs = [{"fault_model": k, "joint": j, "value": v, "onset": t} for k, j, v, t in modes]
    iso = isolable_modes(setup, thr, runs)

    def sig(k, j, v, t):
        table = structural_signatures(
            setup, thr, onset=t, window=ISOLABILITY_WINDOW, kinds=[k], joints=[j],
            magnitudes={k: v},
        )  # fmt: skip
        return tuple(table.signature()[0])

    sigs = {m: sig(*m) for m in modes}
    assert not any(sigs[("joint_locked", 2, 0.0, 3.0)])
    assert ("joint_locked", 2, 0.0, 3.0) not in iso
    assert ("actuator_torque", 1, 5.0, 3.0) in iso
    for m in modes:
        who = (fa.faults.fault_class(m[0]), m[1])
        others = [sigs[o] for o in modes if (fa.faults.fault_class(o[0]), o[1]) != who]
        assert (m in iso) == (any(sigs[m]) and sigs[m] not in others)


def test_detectable_modes_by_their_predicted_signatures(paper5):
    """A mode is structurally detectable when its predicted signature from the onset to the
    end of the run is not empty. paper5's
    joint 1 (a vertical axis) carries no torque at rest, so losing 70 % of its drive's
    effectiveness there changes nothing a residual can see; during the motion it does; its
    elbow, holding against gravity, answers at rest too."""
    from faultarm.fdi import calibrate_thresholds, detectable_modes, predicted_signatures
    from faultarm.fdi.setup import onset_state

    setup = FDISetup.default(paper5)
    thr = calibrate_thresholds(setup, n_runs=2)
    modes = [
        ("actuator_effectiveness", 1, 0.3, 3.0),
        ("actuator_effectiveness", 1, 0.3, 0.3),
        ("actuator_effectiveness", 2, 0.3, 3.0),
        ("joint_locked", 2, 0.0, 3.0),
        ("actuator_torque", 1, 5.0, 3.0),
    ]
    runs = [{"fault_model": k, "joint": j, "value": v, "onset": t} for k, j, v, t in modes]
    sigs = predicted_signatures(setup, thr, runs, horizon=5.0)
    dete = detectable_modes(setup, thr, runs, horizon=5.0)
    assert dete == {m for m in modes if any(sigs[m])}
    # over the rest of the run, not 20 ms: a slow answer still counts
    assert dete >= {m for m, s in predicted_signatures(setup, thr, runs).items() if any(s)}
    assert dete == {
        ("actuator_effectiveness", 1, 0.3, 0.3),
        ("actuator_effectiveness", 2, 0.3, 3.0),
        ("actuator_torque", 1, 5.0, 3.0),
    }
    # the defining property behind the first: joint 1's torque at rest, so the torque a loss
    # of effectiveness removes, is far below its momentum threshold
    st = onset_state(setup, 3.0)
    lost = 0.7 * abs(paper5.motors.torque_per_volt[0] * st.v[0])
    assert lost < 0.01 * thr.values["momentum"][0]
    assert abs(paper5.gravity(st.q)[0]) < 1e-9


def test_the_grid_command(tmp_path):
    from click.testing import CliRunner

    from faultarm.cli import main

    spec = tmp_path / "g.toml"
    spec.write_text(
        "[campaign]\nduration = 0.8\nfault_free_runs = 1\n[faults]\n"
        'models = ["actuator_torque"]\nonsets = [0.4]\n[thresholds]\nruns = 2\n'
        '[grid]\nrobots = ["paper5"]\njoints = [2]\nmodel_errors = [0.05]\n'
        'plant_friction = ["none"]\nresidual_models = ["nominal"]\ntarget_fault_free_hours = 0\n'
        'decisions = ["fixed"]\n'
    )
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["grid", str(spec), "--out", str(out)], env={"COLUMNS": "400"})
    assert r.exit_code == 0, r.output
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "error_paper5.png", "roc_paper5.png", "runs.csv", "summary.json", "table.md"
    ]  # fmt: skip
    import json

    s = json.loads((out / "summary.json").read_text())
    assert len(s["cells"]) == 1 and s["cells"][0]["metrics"]["faulty_runs"] == 1
    assert len((out / "runs.csv").read_text().splitlines()) == 1 + 2  # header, faulty, fault-free
    spec.write_text(
        spec.read_text().replace('residual_models = ["nominal"]', 'residual_models = ["x"]')
    )
    bad = tmp_path / "bad"
    r = CliRunner().invoke(main, ["grid", str(spec), "--out", str(bad)], env={"COLUMNS": "400"})
    assert r.exit_code == 2 and "residual_models" in r.output and "line" in r.output
    assert len(r.output.strip().splitlines()) == 1 and not bad.exists()


def test_the_grid_identifies_and_decides_by_default():
    # the default hooks: each decision runs (none pending), the identified cells identify
    base = CampaignSpec(
        fault_models=("actuator_torque",), onsets=(0.4,), duration=0.9, fault_free_runs=1,
        calibration_runs=3,
    )  # fmt: skip
    grid = GridSpec(
        base=base, robots=("paper5",), joints=(2,), model_errors=(0.05,),
        plant_friction=("none",), residual_models=("identified",), target_fault_free_hours=0,
    )  # fmt: skip
    assert grid.decisions == ("fixed", "adaptive", "sequential")
    res = run_grid(grid, progress=False)
    rules = {}
    for c in res.cells:
        assert c.status == "run" and c.metrics and c.result is not None, c.status
        assert "identified from" in c.note and c.model is not None
        rules[c.decision] = c.result.spec.rule
    assert rules == {"fixed": "fixed", "adaptive": "adaptive", "sequential": "cusum"}
    # the adaptive and CUSUM decisions were calibrated on the cell's calibration runs
    cal = res.cell("paper5", 0.05, "none", "identified", "sequential").result.calibration
    assert cal is not None and cal["cusum_mtbfa_h"] == 100.0
    assert res.summary()["cells"][2]["calibration"]["cusum_h_s"] == cal["cusum_h_s"]


def test_the_default_identification_holds_the_estimate():
    from faultarm.campaign.grid import (
        excitation_data,
        identification_prior,
        identify_robot,
    )

    setup = FDISetup.default(fa.Robot.load("paper5"))
    model = perturbed_robot(setup.robot, 0.05, 0)
    prior = identification_prior(setup.robot, model)
    # the drive constants are the plant's, every other parameter the perturbed model's
    assert np.array_equal(prior.motors.torque_constant, setup.robot.motors.torque_constant)
    assert not np.array_equal(model.motors.torque_constant, setup.robot.motors.torque_constant)
    assert np.array_equal(prior.motors.rotor_inertia, model.motors.rotor_inertia)
    p_true, _ = setup.robot.dynamic_parameters()
    data = excitation_data(setup, prior, 1, seed=0)
    ident, note = identify_robot(prior, data, hold=setup.design.dt)
    out = prior.identify(data[0], hold=setup.design.dt, cutoff=80.0, coulomb=True)
    assert out.robot is not None and "identified from" in note
    p_id, _ = ident.dynamic_parameters()
    p_prior, _ = prior.dynamic_parameters()
    # its base parameters are the estimate (but the motor constants the estimate made
    # negative, noise about paper5's zero Coulomb friction, which the robot holds at 0), and
    # they differ from the prior's
    b_id = out.base.of(p_id)
    same = np.isclose(b_id, out.estimate, rtol=1e-6, atol=1e-9)
    assert same.sum() >= out.base.r - len(out.clipped) and same.sum() > 0.8 * out.base.r
    off = ~same
    assert np.all(b_id[off] == 0) and np.all(out.estimate[off] < 0)
    assert np.all(out.base.of(p_true)[off] == 0)  # the plant's own value there is zero
    assert np.max(np.abs(out.base.of(p_id) - out.base.of(p_prior)) / out.std) > 10
    # and the estimate is nearer the plant's base parameters than the prior is
    tb = out.base.of(p_true)
    assert np.linalg.norm(out.estimate - tb) < 0.2 * np.linalg.norm(out.prior - tb)


def test_the_default_identification_without_a_physical_robot():
    # puma560: no physical robot holds the estimate (a wrist link); the grid takes the
    # minimum-norm correction, indefinite inertias clipped, when its mass matrix is positive
    # definite, and says so
    from faultarm.campaign.grid import excitation_data, identification_prior, identify_robot
    from faultarm.identification.estimate import random_states

    setup = FDISetup.default(fa.Robot.load("puma560"))
    prior = identification_prior(setup.robot, perturbed_robot(setup.robot, 0.05, 0))
    data = excitation_data(setup, prior, 1, seed=0)
    out = prior.identify(data[0], hold=setup.design.dt, cutoff=80.0, coulomb=True)
    assert out.robot is None
    model, note = identify_robot(prior, data, hold=setup.design.dt)
    assert model is not prior and "minimum-norm correction" in note
    q, _, _ = random_states(prior, 50, seed=5)  # other states than the check's
    assert all(np.linalg.eigvalsh(model.mass_matrix(qk))[0] > 0 for qk in q)
    p_m, _ = model.dynamic_parameters()
    z = np.abs(out.base.of(p_m) - out.estimate) / out.std
    p_prior, _ = prior.dynamic_parameters()
    z_prior = np.abs(out.base.of(p_prior) - out.estimate) / out.std
    assert z.max() < 3.0 < z_prior.max()  # within 3 std of the estimate, not near the prior
