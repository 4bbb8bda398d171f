"""FDI on all five joints of paper5: residuals along the motion, thresholds, signature table,
isolation of every (fault type, joint) pair, the paper's joint-3 saturation target.

Two trajectories:

* the paper's: from ``home`` at rest to the operating point (about 0.75 s of motion), then at
  rest; joint 5 (tool roll) does not move on it;
* ``MOTION_START``: the same with the tool roll at 0.5 rad, so that every joint moves during
  the transient (a stuck encoder or a jam needs motion to be observable).

Isolation is scored twice: the Rust core's decision (``rust/decision/``, what campaigns
measure), and the rule proposed for it (``tests/isolation_oracle.py``, run on the
recorded residuals). Pairs that genuinely fail are marked ``xfail(strict=True)`` with the
reason, so a fix in the core turns them into XPASS failures and the marks must go.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from isolation_oracle import proposed_isolation

from faultarm.fdi import (
    DETECTION_FAMILIES,
    FDISetup,
    calibrate_thresholds,
    calibration_seeds,
    expected_isolation,
    isolation_table,
    nominal_fault,
    simulated_signatures,
    structural_signatures,
)
from faultarm.simulate import FAULT_MODELS, Fault, Sensors

SEED = 1
MOTION_ONSET = 0.3  # s, during the motion transient
REST_ONSET = 1.5  # s, at rest after the motion
#: loss of effectiveness shows only while torque is asked: the light joints 4 and 5 need
#: millivolts after the first 0.1 s of the move, so this fault starts earlier in the transient
ONSET_BY_MODEL = {"actuator_effectiveness": 0.05}
#: at 0.3 s joint 2's amplifier already delivers +4.85 V: a +5 V saturation is no fault there
MAGNITUDES = {("amplifier_saturation", 2): -5.0}
#: observable at rest (a stuck encoder or a jam needs motion; loss of effectiveness needs a
#: command: the equilibrium voltages of joints 1, 4, 5 are 0, 0.05 and 0 V)
REST_PAIRS = [
    (k, j)
    for k in ("sensor_offset", "sensor_drift", "actuator_torque", "amplifier_saturation")
    for j in range(1, 6)
] + [("actuator_effectiveness", 2), ("actuator_effectiveness", 3)]
MOTION_PAIRS = [(k, j) for k in FAULT_MODELS for j in range(1, 6)]

DRIFT_AS_ACTUATOR = (
    "core: a 0.05 rad/s drift steps the velocity estimate, the momentum residual fires first "
    "(K_O M_jj ρ over its threshold within 1-2 ms) and the core names an actuator at once; "
    "the proposed rule's coupling and persistence tests fix it"
)
LIGHT_JOINT_INNOVATION = (
    "core: on the light joint 5 the torque fault's acceleration (M⁻¹ f ≈ 500 rad/s²) lifts the "
    "innovation over its threshold within the isolation window, and the core's rule puts any "
    "innovation before the momentum: sensor; the proposed rule's jump test fixes it"
)
JAM_AS_SENSOR = (
    "core: the jam stops the measured motion at once, the innovation fires before the momentum "
    "(its velocity comes from the lagging observer), the core names a sensor; the proposed "
    "rule's coupling / abrupt-stop tests fix it"
)
STUCK2_AS_ACTUATOR = (
    "core: joint 2 moves slowly (0.05 rad/s) so the innovation stays low, the momentum fires "
    "first: actuator; the proposed rule's coupling test (joint 2-3 inertia) fixes it"
)
STUCK_IS_JAM = (
    "structural: on a dynamically decoupled joint (M_kj ≈ 0 for k ≠ j: joints 1, 4, 5) a stuck "
    "encoder in motion and a jam give the same measurements and commands until the runaway of "
    "the real joint couples into the others (hundreds of ms); no rule on these residuals "
    "separates them within the isolation window"
)

#: the core implements the proposed rule (rust/decision/): the same pairs fail, for the
#: same structural reason
CORE_XFAIL_MOTION = {("sensor_stuck", j): STUCK_IS_JAM for j in (1, 4, 5)}
CORE_XFAIL_REST: dict = {}
PROPOSED_XFAIL_MOTION = {("sensor_stuck", j): STUCK_IS_JAM for j in (1, 4, 5)}


def motion_start(robot):
    q0 = robot.configurations["home"].copy()
    q0[4] = 0.5
    return q0


def _params(pairs, xfails):
    return [
        pytest.param(k, j, marks=pytest.mark.xfail(strict=True, reason=xfails[(k, j)]))
        if (k, j) in xfails
        else (k, j)
        for k, j in pairs
    ]


# ------------------------------------------------------------------------------ fixtures


@pytest.fixture(scope="module")
def paper(paper5):
    """The paper's trajectory and thresholds from 10 fault-free runs of 2 s (motion + rest)."""
    setup = FDISetup.default(paper5)
    return setup, calibrate_thresholds(setup, n_runs=10, t_end=2.0, seed=0)


@pytest.fixture(scope="module")
def motion(paper5):
    setup = FDISetup.default(paper5, start=motion_start(paper5))
    return setup, calibrate_thresholds(setup, n_runs=10, t_end=2.0, seed=0)


def _onset(kind, default):
    return ONSET_BY_MODEL.get(kind, default) if default < 1.0 else default


def _runs(setup, thr, pairs, onset, duration=0.1):
    """One recorded, seeded run per pair (the core's events and the full residuals)."""
    out = {}
    for k, j in pairs:
        f = nominal_fault(k, j, _onset(k, onset), MAGNITUDES)
        cl = setup.closed_loop([f], seed=SEED, thresholds=thr.for_decision())
        out[(k, j)] = (f, cl.run(f.onset + duration))
    return out


@pytest.fixture(scope="module")
def motion_runs(motion):
    return _runs(*motion, MOTION_PAIRS, MOTION_ONSET)


@pytest.fixture(scope="module")
def rest_runs(paper):
    return _runs(*paper, REST_PAIRS, REST_ONSET)


# ------------------------------------------------------------------------------ residuals


def test_momentum_residual_stays_at_noise_level_along_the_motion(paper):
    setup, _ = paper
    res = setup.closed_loop([], seed=11).run(3.0)
    t = res.t
    mom = np.abs(res.r_momentum)
    motion, rest = mom[t < 1.0].max(axis=0), mom[t > 1.5].max(axis=0)
    # with encoders: the motion does not lift the momentum residual above its noise at rest
    assert np.all(motion <= 1.3 * rest + 1e-3), (motion, rest)
    # the paper's linearized residual does (this is why it raises false alarms)
    lue = np.abs(res.r_luenberger)
    assert np.max(lue[t < 1.0].max(axis=0) / lue[t > 1.5].max(axis=0)) > 10.0
    # with ideal sensors the momentum residual of the exact model stays near zero all along
    ideal = replace(setup, sensors=Sensors.ideal(setup.robot))
    r0 = ideal.closed_loop([]).run(2.0)
    assert np.abs(r0.r_momentum).max() < 0.15  # N m, against the 17.8 N m of the paper's fault


def test_momentum_residual_follows_a_step_torque_on_its_own_channel(paper):
    setup, _ = paper
    ideal = replace(setup, sensors=Sensors.ideal(setup.robot))
    f, j, t0, ko = 5.0, 3, 2.0, setup.residuals.momentum_gain
    res = ideal.closed_loop([Fault("actuator_torque", j, t0, f)]).run(2.2)
    m = res.t >= t0 + 0.02  # after the velocity estimate's lag (about 2 ms)
    tau = res.t[m] - t0
    r = res.r_momentum[m]
    np.testing.assert_allclose(r[:, j - 1], f * (1 - np.exp(-ko * tau)), atol=0.08 * f)
    others = np.delete(r, j - 1, axis=1)
    assert np.abs(others).max() < 0.01 * f


# ------------------------------------------------------------------------------ thresholds


def test_threshold_rule(paper):
    setup, thr = paper
    res = 2 * np.pi / (4000 * setup.robot.motors.gear_ratio)
    for fam in ("luenberger", *DETECTION_FAMILIES):
        floor = 0.05 if fam == "momentum" else 3 * res
        np.testing.assert_allclose(thr.floors[fam], np.broadcast_to(floor, (5,)))
        np.testing.assert_array_equal(
            thr.values[fam], np.maximum(1.5 * thr.peaks[fam], thr.floors[fam])
        )
    assert thr.n_runs == 10 and len(set(thr.seeds)) == 10
    # the calibration noise is a stream of its own
    assert not set(thr.seeds) & set(calibration_seeds(1, 10))
    # the peaks cover the motion: the paper's residual peaks there, far above its rest level
    assert thr.peaks["luenberger"][3] > 20 * thr.floors["luenberger"][3]


def test_paper_saturation_target(paper):
    """The paper's +5 V saturation of joint 3's amplifier at 3 s: detected and isolated
    within 5 ms; no false alarm in fault-free runs along the whole trajectory."""
    setup, thr = paper
    T = thr.for_decision()
    f = Fault("amplifier_saturation", 3, 3.0, 5.0)
    out = setup.run_batch(
        [([f], s) for s in (1, 2, 3)] + [([], s) for s in calibration_seeds(99, 12)],
        3.1,
        thresholds=T,
    )
    for o in out[:3]:
        det, iso = o["detection"], o["isolation"]
        assert det is not None and iso is not None
        assert 0.0 <= det[0] - 3.0 <= 5e-3
        assert 0.0 <= iso[0] - 3.0 <= 5e-3
        assert (iso[1], iso[2] + 1) == ("actuator", 3)
    for o in out[3:]:
        assert o["detection"] is None, o["detection"]
    # the paper's residual, with a threshold that stays quiet over the motion, is slower
    lue = setup.run_batch([([f], 1)], 3.1, thresholds={"luenberger": thr.values["luenberger"]})[0]
    assert lue["detection"] is not None and lue["detection"][0] - 3.0 > 5e-3


def test_batch_peaks_are_the_maxima_of_the_recorded_residuals(motion):
    """Campaign runs keep only running maxima of |r| (no time series): they equal the maxima
    of the recorded run's residuals before and after the split, family by family."""
    setup, thr = motion
    f = Fault("actuator_torque", 2, MOTION_ONSET, 5.0)
    t_end, watch_from = MOTION_ONSET + 0.05, 0.1
    out = setup.run_batch(
        [([f], SEED)], t_end, thresholds=thr.for_decision(), watch_from=watch_from
    )[0]
    res = setup.closed_loop([f], SEED, thr.for_decision()).run(t_end)
    t = res.t
    series = {
        "luenberger": res.r_luenberger,
        "momentum": res.r_momentum,
        "innovation": res.r_innovation,
        "observer_bank": res.r_bank,
    }
    before, after = (t >= watch_from) & (t < MOTION_ONSET), t >= MOTION_ONSET
    assert before.any() and after.any()
    for fam, r in series.items():
        assert r is not None, fam
        np.testing.assert_array_equal(out["peak_before"][fam], np.abs(r[before]).max(axis=0))
        np.testing.assert_array_equal(out["peak_after"][fam], np.abs(r[after]).max(axis=0))
    # the fault shows: joint 2's momentum channel peaks well above its motion level after it
    assert out["peak_after"]["momentum"][1] > 5 * out["peak_before"]["momentum"][1]


def test_lockstep_batches_give_the_single_runs_bit_for_bit(motion):
    """Batches step their runs four at a time with the dynamics in SIMD lanes; every summary
    equals the run's own, alone, exactly: events, times, peaks. The eight runs mix faults
    that lock a joint, clip a voltage, freeze a sensor, and none."""
    setup, thr = motion
    T = thr.for_decision()
    runs = [
        ([Fault("joint_locked", 2, MOTION_ONSET)], 1),
        ([Fault("amplifier_saturation", 3, MOTION_ONSET, 5.0)], 2),
        ([Fault("sensor_stuck", 4, MOTION_ONSET)], 3),
        ([], 4),
        ([Fault("actuator_torque", 5, MOTION_ONSET, 2.0)], 5),
        ([Fault("sensor_offset", 1, MOTION_ONSET, 0.05)], 6),
        ([Fault("actuator_effectiveness", 2, MOTION_ONSET, 0.5)], 7),
        ([], 8),
    ]
    t_end = MOTION_ONSET + 0.1
    # one thread: the eight runs make two groups of four on any machine
    together = setup.run_batch(runs, t_end, thresholds=T, watch_from=0.1, threads=1)
    alone = [setup.run_batch([r], t_end, thresholds=T, watch_from=0.1)[0] for r in runs]
    assert len(together) == len(alone) == 8
    assert all(o["lockstep"] for o in together) and not any(o["lockstep"] for o in alone)
    for a, b in zip(together, alone, strict=True):
        assert a.keys() == b.keys()
        for key in a.keys() - {"lockstep"}:
            if key.startswith("peak_"):
                assert a[key].keys() == b[key].keys()
                for fam in a[key]:
                    np.testing.assert_array_equal(a[key][fam], b[key][fam])
            else:
                assert a[key] == b[key], key
    # the faults were seen: the mix exercises the decision, not only quiet runs
    assert sum(o["detection"] is not None for o in together) >= 5


def test_faults_that_need_motion_are_invisible_at_rest(paper):
    setup, thr = paper
    faults = [
        Fault(k, j, REST_ONSET) for k in ("sensor_stuck", "joint_locked") for j in range(1, 6)
    ]
    out = setup.run_batch(
        [([f], SEED) for f in faults], REST_ONSET + 0.2, thresholds=thr.for_decision()
    )
    assert all(o["detection"] is None for o in out)


# ------------------------------------------------------------------------------ signatures


@pytest.mark.parametrize("where", ["rest", "motion"])
def test_signature_table_matches_simulation(where, paper, motion):
    setup, thr = paper if where == "rest" else motion
    onset = REST_ONSET if where == "rest" else MOTION_ONSET
    kinds = [
        k for k in FAULT_MODELS if where == "motion" or k not in ("sensor_stuck", "joint_locked")
    ]
    pred = structural_signatures(setup, thr, onset=onset, kinds=kinds)
    meas = simulated_signatures(setup, thr, onset=onset, kinds=kinds, seed=SEED)
    a = pred.agreement(meas)
    assert a["checked"] > 0.8 * pred.ratio.size
    assert a["disagreements"] == []
    # the structure: an actuator torque acts on its own momentum channel only ...
    for j in range(1, 6):
        row = pred.row("actuator_torque", j)
        assert all(row[("momentum", k)] == 0.0 for k in range(1, 6) if k != j)
        # ... and a sensor offset jumps the innovation of its own joint only
        row = pred.row("sensor_offset", j)
        assert row[("innovation", j)] > 10
        assert all(row[("innovation", k)] == 0.0 for k in range(1, 6) if k != j)


def test_signature_rows_of_stuck_encoder_and_jam_coincide_on_decoupled_joints(motion):
    """Why three pairs cannot be isolated: on joints 1, 4, 5 the predicted signatures of a
    stuck encoder in motion and of a jam are the same (on the coupled joints 2, 3 they differ
    in the momentum residual of the neighbour)."""
    setup, thr = motion
    pred = structural_signatures(
        setup, thr, onset=MOTION_ONSET, kinds=["sensor_stuck", "joint_locked"]
    )
    sig = pred.signature()
    rows = {(k, j): i for i, (k, j, _) in enumerate(pred.faults)}
    mom = [c for c, (f, _) in enumerate(pred.columns) if f == "momentum"]
    for j in (1, 4, 5):
        assert (sig[rows[("sensor_stuck", j)], mom] == sig[rows[("joint_locked", j)], mom]).all()
    for j in (2, 3):
        assert (sig[rows[("sensor_stuck", j)], mom] != sig[rows[("joint_locked", j)], mom]).any()


# ------------------------------------------------------------------------------ isolation


def _check_core(run):
    f, res = run
    assert res.detection is not None, "not detected"
    assert res.detection.t >= f.onset, f"false alarm at {res.detection.t}"
    assert res.isolation is not None, "not isolated"
    final = res.confirmed or res.isolation
    assert (final.kind, final.joint) == expected_isolation(f)


def _check_proposed(run, thr, robot):
    f, res = run
    d = proposed_isolation(res, thr, robot)
    assert d.detection_t >= f.onset
    assert d.final is not None and d.final[:2] == expected_isolation(f), d


@pytest.mark.parametrize("kind,joint", _params(MOTION_PAIRS, CORE_XFAIL_MOTION))
def test_core_isolation_fault_during_motion(kind, joint, motion_runs):
    _check_core(motion_runs[(kind, joint)])


@pytest.mark.parametrize("kind,joint", _params(REST_PAIRS, CORE_XFAIL_REST))
def test_core_isolation_fault_at_rest(kind, joint, rest_runs):
    _check_core(rest_runs[(kind, joint)])


@pytest.mark.parametrize("kind,joint", _params(MOTION_PAIRS, PROPOSED_XFAIL_MOTION))
def test_proposed_isolation_fault_during_motion(kind, joint, motion_runs, motion, paper5):
    _check_proposed(motion_runs[(kind, joint)], motion[1], paper5)


@pytest.mark.parametrize("kind,joint", REST_PAIRS)
def test_proposed_isolation_fault_at_rest(kind, joint, rest_runs, paper, paper5):
    _check_proposed(rest_runs[(kind, joint)], paper[1], paper5)


def test_proposed_isolation_meets_the_5ms_target(paper, paper5):
    setup, thr = paper
    res = setup.closed_loop([Fault("amplifier_saturation", 3, 3.0, 5.0)], seed=SEED).run(3.03)
    d = proposed_isolation(res, thr, paper5)
    assert d.provisional[:2] == ("actuator", 3) and d.provisional[2] - 3.0 <= 5e-3
    assert d.final[:2] == ("actuator", 3)


def test_isolation_table_in_one_batch_matches_the_recorded_runs(motion, motion_runs):
    """The pairs through run_batch (what campaigns use) give the recorded runs' events."""
    setup, thr = motion
    kinds = ["sensor_offset", "sensor_drift", "actuator_torque", "amplifier_saturation"]
    rows = isolation_table(
        setup, thr, kinds=kinds, onset=MOTION_ONSET, duration=0.1, magnitudes=MAGNITUDES, seed=SEED
    )
    assert len(rows) == 20
    for r in rows:
        _, res = motion_runs[(r["fault_model"], r["joint"])]
        assert r["detected"] and math.isclose(r["delay_s"] + r["onset"], res.detection.t)
        final = res.confirmed or res.isolation
        assert (r["isolated_class"], r["isolated_joint"]) == (final.kind, final.joint)
        assert r["correct"] == (
            (r["isolated_class"], r["isolated_joint"])
            == expected_isolation(
                nominal_fault(r["fault_model"], r["joint"], MOTION_ONSET, MAGNITUDES)
            )
        )
