"""The FMU framework on a toy model: units, validation, state, error text."""

import math
import zipfile

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from passive_arm.fmus.build import ModelSource, build_fmu
from passive_arm.engine.fmi import FmuLogger

TOY = '''
from ..framework import CoreSlave, input, output, parameter


class Integrator:
    def __init__(self, gain):
        if not gain > 0:
            raise ValueError(f"gain = {gain!r} must be > 0")
        self.gain = gain
        self.y = 0.0

    def step(self, u, dt):
        self.y += self.gain * u * dt


class ToyIntegrator(CoreSlave):
    description = "y' = gain * u"
    variables = (
        parameter("gain", 2.0, "1/s", "integrator gain"),
        input("u", 1.0, "rad/s", "rate"),
        output("y", "rad", "integral"),
    )

    def create_core(self):
        self.core = Integrator(self.gain)

    def step_core(self, t, dt):
        if not abs(self.u) < 1e6:
            raise ValueError(f"input u = {self.u!r} is not a finite rate")
        self.core.step(self.u, dt)
        self.update_outputs()

    def update_outputs(self):
        self.y = self.core.y

    def core_state(self):
        return {"y": self.core.y}

    def restore_core_state(self, state):
        self.core.y = state["y"]
'''


@pytest.fixture(scope="module")
def toy_fmu(tmp_path_factory):
    module = tmp_path_factory.mktemp("models") / "toy_integrator.py"
    module.write_text(TOY)
    module.with_suffix(".md").write_text("# ToyIntegrator\n")
    return build_fmu(ModelSource(module), tmp_path_factory.mktemp("fmus"))


def _slave(path, logger, name="toy"):
    md = read_model_description(path)
    unzipped = extract(path)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate(loggingOn=True, callbacks=logger.callbacks)
    refs = {v.name: v.valueReference for v in md.modelVariables}
    return slave, refs


def test_model_description_has_units_capabilities_and_validates(toy_fmu):
    md = read_model_description(toy_fmu)
    units = {v.name: v.declaredType or v.unit for v in md.modelVariables}
    assert units == {"gain": "1/s", "u": "rad/s", "y": "rad"}
    assert {u.name for u in md.unitDefinitions} == {"1/s", "rad/s", "rad"}
    assert md.coSimulation.canGetAndSetFMUstate
    assert md.coSimulation.canSerializeFMUstate
    assert validate_fmu(str(toy_fmu)) == []
    with zipfile.ZipFile(toy_fmu) as archive:
        names = set(archive.namelist())
        entry = archive.read("resources/slavemodule.txt").decode()
    package = entry.removesuffix("_slave")
    assert package.startswith("passive_arm_fmu_ToyIntegrator_")
    assert {"resources/requirements.txt", f"resources/{entry}.py",
            f"resources/{package}/fmus/framework.py",
            f"resources/{package}/fmus/models/toy_integrator.py",
            f"resources/{package}/plant/__init__.py",
            f"resources/{package}/controller/__init__.py",
            "documentation/README.md"} <= names
    # Nothing under a generic top-level name a host or another FMU could also have.
    tops = {n.split("/")[1] for n in names if n.startswith("resources/") and n.count("/") > 1}
    assert tops == {package, "pythonfmu"}


def test_steps_and_state_round_trip(toy_fmu):
    logger = FmuLogger()
    slave, vr = _slave(toy_fmu, logger)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(0.0, 0.5)
    state = slave.getFMUstate()
    slave.doStep(0.5, 0.5)
    after = slave.getReal([vr["y"]])[0]
    assert after == pytest.approx(2.0)
    slave.setFMUstate(state)
    assert slave.getReal([vr["y"]])[0] == pytest.approx(1.0)
    slave.doStep(0.5, 0.5)
    assert slave.getReal([vr["y"]])[0] == after
    serialized = slave.serializeFMUstate(state)
    slave.setFMUstate(slave.deSerializeFMUstate(serialized))
    assert slave.getReal([vr["y"]])[0] == pytest.approx(1.0)
    slave.freeFMUstate(state)
    slave.terminate()
    slave.freeInstance()


@pytest.mark.parametrize("name, value, where", [("gain", -1.0, "init"),
                                                 ("gain", math.nan, "init"),
                                                 ("u", math.inf, "step")])
def test_bad_values_give_fmi_error_naming_the_variable(toy_fmu, name, value, where):
    logger = FmuLogger()
    slave, vr = _slave(toy_fmu, logger, name="bad")
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    with pytest.raises(Exception, match="status 4"):
        slave.setReal([vr[name]], [value])
        slave.exitInitializationMode()
        slave.doStep(0.0, 0.1)
    assert name in logger.text()
    # FMI 2.0 allows no further call on an instance after fmi2Fatal (pythonfmu 0.7.0 indeed
    # corrupts the heap when an instance whose model raised is freed), so it is left alone.
