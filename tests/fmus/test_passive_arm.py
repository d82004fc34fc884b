"""The PassiveArm FMU: interface, default experiment, validation, state, error text."""

import math

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from support.fmu_instance import Instance as FmuInstance
from passive_arm.plant.arm import ArmParameters
from passive_arm.plant.simulator import PassiveArmSimulator

PARAMETERS = {"l1", "l2", "l3", "m1", "m2", "m3", "g", "inclination", "q1_0", "q2_0", "q3_0",
              "qd1_0", "qd2_0", "qd3_0", "brake2_capacity", "brake3_capacity",
              "f_uncertainty", "b_uncertainty", "uncertainty_period", "friction_viscous",
              "friction_coulomb", "friction_smoothing_speed", "disturbance_std",
              "disturbance_seed", "hf_disturbance_amplitude", "hf_disturbance_frequency",
              "internal_step"}
INPUTS = {"tau1", "brake2", "brake3", "payload_mass"}
OUT_NAMES = ["q1", "q2", "q3", "qd1", "qd2", "qd3", "qdd1", "qdd2", "qdd3", "brake2_torque",
             "brake3_torque", "x_tip", "y_tip", "energy"]
DT = 1e-3


@pytest.fixture(scope="module")
def fmu(fmu_paths):
    return fmu_paths["PassiveArm"]


@pytest.fixture(scope="module")
def unzipped(fmu):
    return extract(str(fmu))


def arm_instance(fmu, unzipped, name="arm"):
    return FmuInstance(fmu, unzipped, OUT_NAMES, name=name)


def test_variables_are_the_conventions(fmu):
    md = read_model_description(str(fmu))
    by_causality = {}
    for v in md.modelVariables:
        by_causality.setdefault(v.causality, set()).add(v.name)
    assert by_causality == {"parameter": PARAMETERS, "input": INPUTS,
                            "output": set(OUT_NAMES)}
    units = {v.name: v.unit for v in md.modelVariables}
    assert (units["tau1"], units["qd2"], units["qdd3"], units["energy"],
            units["x_tip"]) == ("N.m", "rad/s", "rad/s2", "J", "m")
    assert md.coSimulation.canGetAndSetFMUstate


def test_validates_without_problems(fmu):
    assert validate_fmu(str(fmu)) == []


def test_default_experiment_is_the_core_and_does_work(fmu):
    """Joint 2 braked, link 3 swung through the coupling by tau1 = 2 N·m from rest in the
    horizontal plane: the energy is the work tau1 (q1 - q1_0), joint 2 does not move."""
    result = simulate_fmu(str(fmu), output=OUT_NAMES, validate=False)
    md = read_model_description(str(fmu))
    step = float(md.defaultExperiment.stepSize)
    assert result["time"][-1] == pytest.approx(float(md.defaultExperiment.stopTime))
    core = PassiveArmSimulator(ArmParameters())
    core.reset((0.0, 0.0, 0.0))
    core.initialize(0.0, 2.0, 1.0, 0.0)
    rows = [core.q + core.qd + core.qdd + (core.brake2_torque, core.brake3_torque)
            + core.tip + (core.energy,)]
    for k in range(len(result) - 1):
        core.step(k * step, step, 2.0, 1.0, 0.0)
        rows.append(core.q + core.qd + core.qdd + (core.brake2_torque, core.brake3_torque)
                    + core.tip + (core.energy,))
    # fmpy's step sizes are differences of communication times, off by an ulp or so.
    np.testing.assert_allclose(np.array([list(r)[1:] for r in result]), np.array(rows),
                               rtol=1e-12, atol=1e-14)
    assert np.all(result["q2"] == 0.0) and np.ptp(result["q3"]) > 1.0
    np.testing.assert_allclose(result["energy"], 2.0 * result["q1"], rtol=1e-9, atol=1e-12)


def test_fmu_state_round_trip_includes_hidden_state(fmu, unzipped):
    """Finite brakes (stick-slip), random and sinusoidal disturbances, uncertainty: the
    continuation after setFMUstate (and after a serialize round trip) is identical."""
    inst = arm_instance(fmu, unzipped)
    inst.start({"inclination": math.pi / 2, "brake2_capacity": 30.0, "brake3_capacity": 8.0,
                "f_uncertainty": 0.9, "b_uncertainty": 0.2, "disturbance_std": 0.3,
                "friction_viscous": 0.02, "hf_disturbance_amplitude": 0.2,
                "qd2_0": 0.5, "q3_0": -0.3}, {"disturbance_seed": 7})

    def inputs(k):
        return {"tau1": 20.0 * math.sin(2.0 * k * DT), "brake2": 1.0,
                "brake3": 0.7 if (k // 100) % 2 else 0.0}

    for k in range(300):
        inst.set(inputs(k))
        inst.slave.doStep(k * DT, DT)

    def continuation():
        rows = []
        for k in range(300, 700):
            inst.set(inputs(k))
            inst.slave.doStep(k * DT, DT)
            rows.append(inst.outputs())
        return rows

    first = inst.check_state_round_trip(continuation)
    speeds3 = np.array(first)[:, 5]
    assert np.any(speeds3 == 0.0) and np.any(speeds3 != 0.0)  # joint 3 sticks and slips
    inst.free()


def test_outputs_at_initialisation(fmu, unzipped):
    inst = arm_instance(fmu, unzipped)
    inst.start({"q3_0": 0.5, "qd3_0": 0.2})
    init = dict(zip(OUT_NAMES, inst.outputs()))
    assert init["q3"] == 0.5 and init["qd3"] == 0.2
    assert init["qdd3"] != 0.0 and init["brake2_torque"] != 0.0  # tau1 = 2 N·m acts
    assert init["x_tip"] == pytest.approx(1.51 + 1.3 + 1.2 * math.cos(0.5))
    inst.free()


@pytest.mark.parametrize("reals, integers, when, name", [
    ({"tau1": math.nan}, {}, "step", "tau1"),
    ({"payload_mass": -1.0}, {}, "step", "payload_mass"),
    ({"brake3": 2.0}, {}, "step", "brake3"),
    ({"m2": -0.75}, {}, "init", "m2"),
    ({"l1": 0.0}, {}, "init", "l1"),
    ({"g": math.inf}, {}, "init", "g"),
    ({"internal_step": 0.0}, {}, "init", "internal_step"),
    ({"internal_step": 2e-3}, {}, "init", "internal_step"),  # > the 1 ms step: at doStep
    ({"brake2_capacity": -5.0}, {}, "init", "brake2_capacity"),
    ({}, {"disturbance_seed": -1}, "init", "disturbance_seed"),
])
def test_bad_input_gives_an_fmi_error_naming_the_variable(fmu, unzipped, reals, integers,
                                                          when, name):
    inst = arm_instance(fmu, unzipped, name="bad")
    inst.slave.setupExperiment(startTime=0.0)
    inst.slave.enterInitializationMode()
    with pytest.raises(Exception, match="status [34]"):
        if when == "init":
            inst.set(reals, integers)
        inst.slave.exitInitializationMode()
        inst.set(reals, integers)
        inst.slave.doStep(0.0, DT)
    assert name in inst.logger.text()
    inst.free()
