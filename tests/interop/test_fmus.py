"""Every FMU is fit for other FMI tools: it validates, documents itself, and its state
(hidden state included) can be saved, serialised and restored."""

import math

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from passive_arm.fmus.build import discover_models
from passive_arm.engine.fmi import FmuLogger

MODELS = discover_models()
STEPS = 25


@pytest.fixture(params=[m.model_identifier for m in MODELS])
def fmu(request, fmu_paths):
    return fmu_paths[request.param]


def test_validates_without_problems(fmu):
    assert validate_fmu(str(fmu)) == []


def test_units_descriptions_default_experiment_and_flags(fmu):
    md = read_model_description(str(fmu))
    assert md.description
    for variable in md.modelVariables:
        assert variable.description, f"{variable.name} has no description"
        if variable.type == "Real":
            assert variable.unit, f"{variable.name} has no unit"
    assert {v.unit for v in md.modelVariables if v.unit} <= {u.name for u in md.unitDefinitions}
    experiment = md.defaultExperiment
    assert experiment is not None and float(experiment.stopTime) > 0
    assert float(experiment.stepSize) > 0
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    # A Python interpreter (the host's, or one preloaded into a native host) runs the model.
    assert cs.needsExecutionTool
    assert cs.canHandleVariableCommunicationStepSize
    assert not cs.canBeInstantiatedOnlyOncePerProcess
    assert not cs.canInterpolateInputs


def _instance(fmu, name):
    md = read_model_description(str(fmu))
    logger = FmuLogger()
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate(loggingOn=True, callbacks=logger.callbacks)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"
               and v.type == "Real"]
    inputs = [(v.valueReference, float(v.start)) for v in md.modelVariables
              if v.causality == "input" and v.type == "Real"]
    return slave, (inputs, outputs), float(md.defaultExperiment.stepSize), logger


def _run(slave, io, t0, step, n):
    """n steps from t0 with every Real input wobbling between 0.9 and 1 times its start
    value (inside any range the start value is in, e.g. a brake command in [0, 1])."""
    inputs, outputs = io
    trajectory = []
    for k in range(n):
        t = t0 + k * step
        for reference, start in inputs:
            slave.setReal([reference], [start * (1.0 - 0.05 * (1.0 + math.sin(40 * t)))])
        slave.doStep(t, step)
        trajectory.append(slave.getReal(outputs))
    return trajectory


def test_state_round_trip_restores_hidden_state(fmu):
    slave, io, step, logger = _instance(fmu, "state")
    _run(slave, io, 0.0, step, STEPS)
    t = STEPS * step
    state = slave.getFMUstate()
    first = _run(slave, io, t, step, STEPS)
    assert first[0] != first[-1], "the outputs do not move; the test would prove nothing"
    slave.setFMUstate(state)
    assert _run(slave, io, t, step, STEPS) == first
    restored = slave.deSerializeFMUstate(slave.serializeFMUstate(state))
    slave.setFMUstate(restored)
    assert _run(slave, io, t, step, STEPS) == first, logger.text()
    for s in (state, restored):
        slave.freeFMUstate(s)
    slave.terminate()
    slave.freeInstance()


def test_two_instances_in_one_process_are_independent(fmu):
    """canBeInstantiatedOnlyOncePerProcess=false: a second instance stepping in between
    leaves the first one's trajectory unchanged (no shared module state)."""
    a, io, step, _ = _instance(fmu, "a")
    alone = _run(a, io, 0.0, step, STEPS)
    a.terminate()
    a.freeInstance()
    a, _, _, _ = _instance(fmu, "a")
    b, _, _, _ = _instance(fmu, "b")
    together = []
    for k in range(STEPS):
        together += _run(a, io, k * step, step, 1)
        _run(b, io, k * step, step, 1)
    assert together == alone
    for s in (a, b):
        s.terminate()
        s.freeInstance()


def test_outputs_follow_parameters_and_inputs_in_initialization_mode(fmu_paths):
    """Importers such as libcosim and fmpy's container FMU read outputs before
    exitInitializationMode to pass initial values along connections."""
    if "PassiveArm" not in fmu_paths:
        pytest.skip("no PassiveArm FMU yet")
    fmu = fmu_paths["PassiveArm"]
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="init")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setReal([vr["q3_0"]], [0.7])
    assert slave.getReal([vr["q3"]]) == [0.7]
    slave.setReal([vr["q3_0"]], [-0.2])
    assert slave.getReal([vr["q3"]]) == [-0.2]
    slave.exitInitializationMode()
    assert slave.getReal([vr["q3"]]) == [-0.2]
    slave.terminate()
    slave.freeInstance()
