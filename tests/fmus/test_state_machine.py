"""The FMI 2.0 state machine, driven through fmpy on the shipped FMUs: calls out of order,
a step that jumps in time, a fixed parameter set after initialisation and a foreign or
unreadable FMU state are each an error naming the problem, never a silent OK."""

import pytest
from fmpy import extract
from fmpy.fmi1 import FMICallException

from support.fmu_instance import Instance

MODELS = {"PassiveArm": ("m3", "q3"), "SlidingController": ("lambda_s", "tau1_cmd"),
          "DCMotor": ("resistance", "tau")}


@pytest.fixture(scope="module")
def unzipped(fmu_paths):
    return {name: extract(str(fmu_paths[name])) for name in MODELS}


@pytest.fixture(params=sorted(MODELS))
def started(request, fmu_paths, unzipped):
    name = request.param
    parameter, output = MODELS[name]
    instance = Instance(fmu_paths[name], unzipped[name], [output], name=f"sm-{name}")
    instance.start()
    instance.parameter = parameter
    yield instance
    instance.slave.freeInstance()


def _refused(instance, call, *args, text):
    with pytest.raises(FMICallException):
        call(*args)
    assert text in instance.logger.text()


def test_a_step_after_terminate_is_refused(started):
    started.slave.doStep(0.0, 0.01)
    started.slave.terminate()
    _refused(started, started.slave.doStep, 0.01, 0.01,
             text="fmi2DoStep is not allowed in state terminated")


def test_a_step_that_jumps_back_or_ahead_is_refused(started):
    started.slave.doStep(0.0, 0.01)
    _refused(started, started.slave.doStep, 0.0, 0.01,
             text="fmi2DoStep at t = 0.0 s, but the instance is at t = 0.01 s")
    started.slave.terminate()


def test_a_fixed_parameter_set_in_step_mode_is_refused(started):
    started.slave.doStep(0.0, 0.01)
    _refused(started, started.set, {started.parameter: 1.0},
             text=f"parameter {started.parameter} is fixed")
    started.slave.terminate()


def test_an_unknown_reference_is_refused_by_name(started):
    _refused(started, started.slave.getReal, [987654],
             text="no variable has value reference 987654")
    started.slave.terminate()


def test_a_restored_state_sets_the_time_the_next_step_starts_at(started):
    started.slave.doStep(0.0, 0.01)
    state = started.slave.getFMUstate()
    started.slave.doStep(0.01, 0.01)
    started.slave.setFMUstate(state)
    started.slave.doStep(0.01, 0.01)
    started.slave.freeFMUstate(state)
    started.slave.terminate()


def test_a_garbage_state_blob_is_refused_on_restore(started):
    blob = started.slave.deSerializeFMUstate(b"\x00garbage\xff")
    _refused(started, started.slave.setFMUstate, blob, text="could not be read")
    started.slave.terminate()


def test_another_models_state_is_refused(fmu_paths, unzipped):
    arm = Instance(fmu_paths["PassiveArm"], unzipped["PassiveArm"], ["q3"], name="sm-arm")
    controller = Instance(fmu_paths["SlidingController"], unzipped["SlidingController"],
                          ["tau1_cmd"], name="sm-ctrl")
    arm.start()
    controller.start()
    foreign = controller.slave.serializeFMUstate(controller.slave.getFMUstate())
    _refused(arm, arm.slave.setFMUstate, arm.slave.deSerializeFMUstate(foreign),
             text="is not a state of this model")
    for instance in (arm, controller):
        instance.free()
