"""Actuator FMUs: build, validate, state, FMI errors, swap into the paper scenario by the
scenario key alone, step convergence of the DC-motor co-simulation."""

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from passive_arm.engine.fmi import FmuLogger
from passive_arm.engine.master import run
from passive_arm.studies.paper import load

MODELS = ("IdealActuator", "TorqueLoopActuator", "DCMotor")
FRAGMENTS = {"ideal": "IdealActuator", "torque_loop": "TorqueLoopActuator",
             "dc_motor": "DCMotor"}


@pytest.mark.parametrize("model", MODELS)
def test_fmu_builds_validates_and_has_the_shared_interface(fmu_dir, model):
    path = fmu_dir / f"{model}.fmu"
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    by_causality = {}
    for v in md.modelVariables:
        by_causality.setdefault(v.causality, set()).add(v.name)
    assert by_causality["input"] == {"command", "omega", "q"}
    assert by_causality["output"] == {"tau", "current", "voltage", "power"}
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["tau"] == "N.m" and units["current"] == "A" and units["power"] == "W"
    assert units["command"] == ("V" if model == "DCMotor" else "N.m")


def _instance(fmu_dir, model, logger):
    path = str(fmu_dir / f"{model}.fmu")
    md = read_model_description(path)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=model)
    slave.instantiate(loggingOn=True, callbacks=logger.callbacks)
    return slave, {v.name: v.valueReference for v in md.modelVariables}


def test_dc_motor_fmu_state_round_trip(fmu_dir):
    slave, vr = _instance(fmu_dir, "DCMotor", FmuLogger())
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    outputs = [vr[n] for n in ("tau", "current", "voltage", "power")]
    for k in range(5):
        slave.doStep(k * 1e-3, 1e-3)
    state = slave.getFMUstate()
    for k in range(5, 10):
        slave.doStep(k * 1e-3, 1e-3)
    ahead = slave.getReal(outputs)
    slave.setFMUstate(slave.deSerializeFMUstate(slave.serializeFMUstate(state)))
    for k in range(5, 10):
        slave.doStep(k * 1e-3, 1e-3)
    assert slave.getReal(outputs) == ahead
    slave.freeFMUstate(state)
    slave.terminate()
    slave.freeInstance()


@pytest.mark.parametrize("model, name", [("DCMotor", "resistance"),
                                         ("DCMotor", "gear_ratio"),
                                         ("TorqueLoopActuator", "natural_frequency"),
                                         ("IdealActuator", "tau_max")])
def test_bad_parameter_gives_an_fmi_error_naming_it(fmu_dir, model, name):
    logger = FmuLogger()
    slave, vr = _instance(fmu_dir, model, logger)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setReal([vr[name]], [-1.0])
    with pytest.raises(Exception, match="status"):
        slave.exitInitializationMode()
    assert name in logger.text()
    # Left alone after fmi2Fatal: pythonfmu 0.7.0 corrupts the heap on terminate/free then.


def _run(law, actuator, fmu_dir, stop=0.5, extra=()):
    scenario = load(law, [f"actuator={actuator}", *extra], stop_time=stop)
    result = run(scenario, fmu_dir, build=False)
    assert result.ok, result.error
    return scenario, result


@pytest.fixture(scope="module")
def direct_run(fmu_dir):
    return _run("paper_csmc", "direct", fmu_dir)[1]


@pytest.mark.parametrize("actuator", sorted(FRAGMENTS))
def test_actuator_swaps_into_the_paper_scenario_by_the_key_alone(fmu_dir, direct_run,
                                                                 actuator):
    scenario, result = _run("paper_csmc", actuator, fmu_dir)
    assert scenario.components["actuator"].fmu == FRAGMENTS[actuator]
    assert "actuator.tau -> plant.tau1" in [str(c) for c in scenario.connections]
    s, d = result.signals, direct_run.signals
    q3_gap = np.abs(s["plant.q3"] - d["plant.q3"]).max()
    if actuator == "ideal":
        # Same physics as no actuator: torque = command (far below the limit).
        assert q3_gap == 0.0
        assert np.array_equal(s["actuator.tau"][1:], s["controller.tau1_cmd"][1:])
    else:
        assert 0.0 < q3_gap < 0.05
    if actuator == "dc_motor":
        assert scenario.components["controller"].parameters["output_mode"] == 1
        voltage = s["controller.voltage_cmd"]
        assert np.abs(voltage).max() > 0.0
        # Below the supply and current limits the motor gets the commanded voltage.
        assert np.abs(s["actuator.current"]).max() < 12.0
        assert np.allclose(s["actuator.voltage"][1:], voltage[1:], atol=1e-12)
    else:
        assert not np.any(s["controller.voltage_cmd"])


def test_dc_motor_co_simulation_converges_as_the_step_shrinks(fmu_dir):
    """AFSC + DCMotor, 0.3 s, against a 25 µs run (plant's RK4 at the step, no random
    disturbance: its draws depend on the step): the error at 1, 0.5, 0.1 ms decreases."""
    steps = (1e-3, 5e-4, 1e-4, 2.5e-5)
    q3 = {}
    for h in steps:
        _, result = _run("paper_afsc", "dc_motor", fmu_dir, stop=0.3, extra=(
            f"experiment.step={h}", "experiment.record_interval=0.001",
            f"plant.internal_step={h}", "plant.disturbance_std=0.0"))
        q3[h] = result.signals["plant.q3"]
    errors = [float(np.abs(q3[h] - q3[steps[-1]]).max()) for h in steps[:-1]]
    print("DC motor step convergence, max |q3 - q3_ref| at 1, 0.5, 0.1 ms:", errors)
    assert errors[0] > errors[1] > errors[2] > 0.0
    # First order in the step (zero-order-hold coupling): the 10x smaller step gains > 5x.
    assert errors[0] / errors[2] > 5.0


def test_controller_fmu_rejects_an_unknown_output_mode(fmu_dir):
    logger = FmuLogger()
    slave, vr = _instance(fmu_dir, "SlidingController", logger)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setInteger([vr["output_mode"]], [2])
    with pytest.raises(Exception, match="status"):
        slave.exitInitializationMode()
    assert "output_mode" in logger.text()
