"""The SlidingController FMU: interface, validation, stepping, state, error text."""

import math

import pytest
from fmpy import extract, read_model_description
from fmpy.validation import validate_fmu

from passive_arm.controller.digital import SlidingController as Core
from support.fmu_instance import Instance as FmuInstance

PARAMETERS = {"law", "mode", "lambda_s", "K", "phi", "gamma", "k_robust", "tau_max", "l1",
              "l2", "l3", "m1", "m2", "m3", "g", "inclination", "ref_amplitude",
              "ref_frequency", "ref_offset", "target_q1", "target_q2", "target_q3",
              *(f"{p}_{i}" for p in ("theta0", "mf_center", "mf_width") for i in range(1, 6)),
              "output_mode", "current_loop_bandwidth",
              *(f"motor_{n}" for n in ("resistance", "inductance", "torque_constant",
                                       "back_emf_constant", "gear_ratio", "gear_efficiency",
                                       "voltage_max", "current_max"))}
INPUTS = {"q1", "q2", "q3", "qd1", "qd2", "qd3", "current"}
OUTPUTS = {"tau1_cmd", "brake2_cmd", "brake3_cmd", "S", "e", "q_ref", "d_hat", "singular",
           "voltage_cmd", *(f"theta_{i}" for i in range(1, 6))}
OUT_NAMES = ["tau1_cmd", "brake2_cmd", "brake3_cmd", "S", "e", "q_ref", "d_hat",
             "theta_1", "theta_2", "theta_3", "theta_4", "theta_5"]
DT = 1e-3


@pytest.fixture(scope="module")
def fmu(fmu_paths):
    return fmu_paths["SlidingController"]


@pytest.fixture(scope="module")
def unzipped(fmu):
    return extract(str(fmu))


def controller_instance(fmu, unzipped, name="ctrl"):
    return FmuInstance(fmu, unzipped, OUT_NAMES, ["singular"], name=name)


def _measurement(k):
    return {"q1": 0.01 * k, "q2": 0.0, "q3": 1.0 - 0.002 * k, "qd1": 0.1, "qd2": 0.0,
            "qd3": -0.4}


def test_variables_are_exactly_the_conventions(fmu):
    md = read_model_description(str(fmu))
    by_causality = {}
    for v in md.modelVariables:
        by_causality.setdefault(v.causality, set()).add(v.name)
    assert by_causality == {"parameter": PARAMETERS, "input": INPUTS, "output": OUTPUTS}
    types = {v.name: v.type for v in md.modelVariables}
    assert types["law"] == types["mode"] == types["singular"] == "Integer"
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["tau1_cmd"] == "N.m" and units["S"] == "rad/s" and units["qd3"] == "rad/s"
    assert float(md.defaultExperiment.stepSize) == pytest.approx(0.01)


def test_validates_without_problems(fmu):
    assert validate_fmu(str(fmu)) == []


def test_fmpy_steps_it_like_the_core(fmu, unzipped):
    inst = controller_instance(fmu, unzipped)
    inst.start({"gamma": 3.0})
    core = Core.from_parameters(law="afsc", mode=3, gamma=3.0)
    for k in range(200):
        meas = _measurement(k)
        inst.set(meas)
        inst.slave.doStep(k * DT, DT)
        out = core.step(k * DT, DT, *meas.values())
        expected = [getattr(out, n) for n in OUT_NAMES[:7]] + list(out.theta)
        assert inst.outputs() == expected + [int(out.singular)]
    inst.free()


def test_outputs_at_initialisation_are_the_first_sample(fmu, unzipped):
    inst = controller_instance(fmu, unzipped)
    inst.start()
    init = inst.outputs()
    inst.slave.doStep(0.0, DT)  # inputs unchanged: the same sample, now committed
    assert inst.outputs() == init
    assert init[0] != 0.0  # the 1 rad start error gives a torque
    inst.free()


def test_fmu_state_round_trips_theta_and_supervisor(fmu, unzipped):
    inst = controller_instance(fmu, unzipped)
    inst.start({"gamma": 5.0}, {"mode": 0})
    for k in range(100):
        inst.set(_measurement(k))
        inst.slave.doStep(k * DT, DT)

    def continuation():
        rows = []
        for k in range(100, 150):
            inst.set(_measurement(k))
            inst.slave.doStep(k * DT, DT)
            rows.append(inst.outputs())
        return rows

    first = inst.check_state_round_trip(continuation)
    assert first[-1][7:12] != first[0][7:12]  # θ moved, so a lost θ would show
    inst.free()


@pytest.mark.parametrize("reals, integers, when, name", [
    ({"q2": math.nan}, {}, "step", "q2"),
    ({"qd1": math.nan}, {}, "init", "qd1"),
    ({"gamma": 0.0}, {}, "init", "gamma"),
    ({"gamma": -0.07}, {}, "init", "gamma"),
    ({"lambda_s": -1.0}, {}, "init", "lambda_s"),
    ({}, {"law": 7}, "init", "law"),
    ({}, {"mode": 5}, "init", "mode"),
])
def test_bad_input_gives_an_fmi_error_naming_the_variable(fmu, unzipped, reals, integers,
                                                          when, name):
    inst = controller_instance(fmu, unzipped, name="bad")
    inst.slave.setupExperiment(startTime=0.0)
    inst.slave.enterInitializationMode()
    with pytest.raises(Exception, match="status 4"):
        if when == "init":
            inst.set(reals, integers)
        inst.slave.exitInitializationMode()
        inst.set(reals, integers)
        inst.slave.doStep(0.0, DT)
    assert name in inst.logger.text()
    # After fmi2Fatal the FMI standard allows no further call on the instance. With
    # pythonfmu 0.7.0, terminating and freeing an instance whose Python code raised
    # corrupts the heap (segfaults within a few such cycles, seen here), so it is left.
