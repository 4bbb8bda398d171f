"""The fault registry (faultarm.faults) against the core's own list of fault models."""

import math

import pytest

from faultarm import _core
from faultarm.errors import ScenarioError
from faultarm.faults import (
    ACTUATOR_FAULTS,
    FAULT_MODELS,
    SENSOR_FAULTS,
    Fault,
    fault_class,
    fault_model,
)
from faultarm.fdi import FDISetup
from faultarm.fdi.signatures import EQUIVALENT_INPUT


def test_registry_is_the_cores_list_in_the_cores_order():
    core = _core.fault_kinds()
    assert [k for k, *_ in core] == list(FAULT_MODELS)
    for kind, cls, parameter, unit in core:
        m = FAULT_MODELS[kind]
        assert (m.kind, m.fault_class, m.parameter, m.unit) == (kind, cls, parameter, unit)


def test_classes_partition_the_models():
    assert set(SENSOR_FAULTS) | set(ACTUATOR_FAULTS) == set(FAULT_MODELS)
    assert not set(SENSOR_FAULTS) & set(ACTUATOR_FAULTS)
    assert all(fault_class(k) == "sensor" for k in SENSOR_FAULTS)
    assert all(fault_class(k) == "actuator" for k in ACTUATOR_FAULTS)


@pytest.mark.parametrize("kind", list(FAULT_MODELS))
def test_file_keys_say_their_unit(kind):
    m = FAULT_MODELS[kind]
    # a parameter has a file key exactly when it has a unit; keys in degrees say so and scale by pi/180
    assert (m.parameter is None) == (m.file_key is None) == (m.unit is None)
    if m.file_key is not None and m.file_key.endswith(("_deg", "_deg_per_s")):
        assert m.file_scale == math.pi / 180 and m.unit in ("rad", "rad/s")
    elif m.file_key is not None:
        assert m.file_scale == 1.0
    assert m.nominal >= 0.0 and (m.parameter is not None or m.nominal == 0.0)


def test_the_core_builds_every_registered_model_and_refuses_others(paper5):
    # each registered kind, in the form Fault.to_core gives it, is accepted by the core's
    # configuration reader (rust/python/config.rs); a kind the registry lacks is refused
    setup = FDISetup.default(paper5)
    for kind, m in FAULT_MODELS.items():
        f = Fault(kind, 2, 0.1, m.nominal)
        assert f.to_core() == (kind, 1, 0.1, math.inf, m.nominal)
        sim = _core.Simulation(paper5._core, setup.config([f]), setup.x0, setup.z0)
        assert sim.t == 0.0
    config = setup.config([])
    config["faults"] = [("sensor_melt", 1, 0.1, math.inf, 0.0)]
    with pytest.raises(ValueError, match="unknown fault kind `sensor_melt`"):
        _core.Simulation(paper5._core, config, setup.x0, setup.z0)


def test_unknown_kind_names_the_known_ones():
    with pytest.raises(ScenarioError, match="known: sensor_offset, sensor_drift"):
        fault_model("sensor_ofset")
    with pytest.raises(ScenarioError, match="unknown kind 'jam'"):
        Fault("jam", 1, 0.0)


def test_every_model_has_its_equivalent_input_in_the_signature_table():
    assert set(EQUIVALENT_INPUT) == set(FAULT_MODELS)
    # the class follows from the form: measurement faults are output steps or ramps
    for kind, (form, _) in EQUIVALENT_INPUT.items():
        assert (form.startswith("output")) == (FAULT_MODELS[kind].fault_class == "sensor"), kind


def test_one_range_per_parameter_for_every_reader(paper5):
    # the registry's bounds are what Fault, scenario files (in their units), campaign specs and
    # FMECA charts accept, and the no-fault value what a chart's failure mode cannot take
    from faultarm.scenario.keys import FAULT_PARAMETERS

    m = FAULT_MODELS["actuator_effectiveness"]
    assert m.bounds == (0.0, 1.0) and m.identity == 1.0
    assert FAULT_MODELS["sensor_offset"].bounds == (-math.pi, math.pi)
    Fault("actuator_effectiveness", 1, 0.0, 1.0)  # the edge is valid in a simulation
    with pytest.raises(ScenarioError, match=r"factor must be in \[0, 1\], got 1.5"):
        Fault("actuator_effectiveness", 1, 0.0, 1.5)
    with pytest.raises(ScenarioError, match=r"offset must be in \[-3.14159, 3.14159\]"):
        Fault("sensor_offset", 1, 0.0, 4.0)
    key = FAULT_PARAMETERS["sensor_offset"]
    assert (key.min, key.max) == (-180.0, 180.0)
