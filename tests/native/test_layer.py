"""The native FMUs as FMUs: both FMI versions validate and need no tool, carry complete
sources, equal their references and each other, follow the FMI state machine, refuse bad
calls with an error naming the problem, and survive many instances in one process."""

import ctypes
import math
import os
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from passive_arm.devtools.references import compare, output_names
from passive_arm.engine.fmi import FmuLogger
from passive_arm.fmus.build import discover_models

MODELS = {m.model_identifier: m for m in discover_models()}
VERSIONS = ("2.0", "3.0")
# Relative, against the Python FMUs' reference results (the 1e-9 absolute floor is for
# signals passing through zero).
REFERENCE_RTOL, REFERENCE_ATOL = 1e-12, 1e-12
SANITIZED = "-fsanitize" in os.environ.get("PASSIVE_ARM_NATIVE_CFLAGS", "")


def _all(native_fmu_paths):
    return [(version, name, path) for version, paths in native_fmu_paths.items()
            for name, path in paths.items()]


@pytest.mark.parametrize("version", VERSIONS)
def test_every_model_validates_needs_no_tool_and_carries_its_sources(native_fmu_paths,
                                                                     version):
    assert set(native_fmu_paths[version]) == set(MODELS)
    for name, path in native_fmu_paths[version].items():
        assert validate_fmu(str(path)) == [], name
        md = read_model_description(str(path))
        assert md.fmiVersion == version and not md.coSimulation.needsExecutionTool
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
        assert {"sources/model.c", "sources/instance.c", "sources/model_variables.h",
                f"sources/fmi{version[0]}_functions.c"} <= names, name
        if version == "3.0":
            assert "sources/buildDescription.xml" in names
        # Only this FMI version's entry points, none of the other's.
        other = "sources/fmi3_functions.c" if version == "2.0" else "sources/fmi2_functions.c"
        assert other not in names


@pytest.mark.parametrize("version", VERSIONS)
def test_variables_are_those_of_the_python_fmu(native_fmu_paths, fmu_paths, version):
    for name, path in native_fmu_paths[version].items():
        native = read_model_description(str(path)).modelVariables
        python = read_model_description(str(fmu_paths[name])).modelVariables
        kinds = {"Float64": "Real", "Int32": "Integer"}
        got = [(v.name, v.valueReference, v.causality, v.variability,
                kinds.get(v.type, v.type), v.unit, v.min, v.max, v.description)
               for v in native if v.causality != "independent"]
        want = [(v.name, v.valueReference, v.causality, v.variability, v.type,
                 v.unit or (v.declaredType.unit if v.declaredType else None), v.min, v.max,
                 v.description) for v in python]
        assert len(got) == len(want), name
        for g, w in zip(got, want):
            assert g[:5] == w[:5] and g[8] == w[8], (name, g, w)
            assert g[5] == w[5], (name, g[0], "unit")
            for bound_got, bound_want in zip(g[6:8], w[6:8]):
                assert (bound_got is None) == (bound_want is None), (name, g[0])
                if bound_got is not None:
                    assert float(bound_got) == float(bound_want), (name, g[0])


@pytest.mark.parametrize("name", sorted(MODELS))
def test_default_experiment_equals_the_reference_and_fmi3_equals_fmi2(native_fmu_paths,
                                                                      name):
    model = MODELS[name]
    results = {}
    for version in VERSIONS:
        path = native_fmu_paths[version][name]
        results[version] = simulate_fmu(str(path), output=output_names(path),
                                        validate=False)
        assert compare(results[version], model.reference, rtol=REFERENCE_RTOL,
                       atol=REFERENCE_ATOL) == [], (name, version)
    for signal in results["2.0"].dtype.names:
        np.testing.assert_array_equal(results["3.0"][signal], results["2.0"][signal],
                                      err_msg=f"{name}.{signal}: FMI 3.0 != FMI 2.0")


def test_the_binaries_need_no_python(native_fmu_paths, tmp_path):
    nm = subprocess.run(["nm", "--version"], capture_output=True)
    if nm.returncode != 0:
        pytest.skip("no nm")
    for version, name, path in _all(native_fmu_paths):
        folder = tmp_path / version / name
        with zipfile.ZipFile(path) as archive:
            archive.extractall(folder)
        (binary,) = folder.glob("binaries/*/*.so")
        symbols = subprocess.run(["nm", "-D", str(binary)], capture_output=True,
                                 text=True, check=True).stdout
        assert "Py" not in symbols, (version, name)
        needed = {line.split()[-1] for line in subprocess.run(
            ["objdump", "-p", str(binary)], capture_output=True, text=True,
            check=True).stdout.splitlines() if line.strip().startswith("NEEDED")}
        if SANITIZED:  # the sanitizer run's FMUs link the sanitizer runtimes
            needed = {n for n in needed if not n.startswith(("libasan", "libubsan"))}
        assert needed <= {"libc.so.6", "libm.so.6"}, (version, name, needed)


# -- the FMI state machine and bad calls, on every model -------------------------------------

class Native:
    """One instance of a native FMU of either version, driven through fmpy's raw calls,
    with its log collected."""

    def __init__(self, path, name="native"):
        self.md = read_model_description(str(path))
        self.version = self.md.fmiVersion
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.log = []
        unzipped = extract(str(path))
        cls = FMU2Slave if self.version == "2.0" else FMU3Slave
        self.slave = cls(guid=self.md.guid, unzipDirectory=unzipped,
                         modelIdentifier=self.md.coSimulation.modelIdentifier,
                         instanceName=name)
        if self.version == "2.0":
            self.logger = FmuLogger()
            self.slave.instantiate(loggingOn=True, callbacks=self.logger.callbacks)
        else:
            self.slave.instantiate(loggingOn=True, logMessage=self._log3)

    def _log3(self, _env, status, _category, message):
        self.log.append(message.decode())

    def log_text(self) -> str:
        return self.logger.text() if self.version == "2.0" else "\n".join(self.log)

    def start(self):
        if self.version == "2.0":
            self.slave.setupExperiment(startTime=0.0)
            self.slave.enterInitializationMode()
        else:
            self.slave.enterInitializationMode(startTime=0.0)
        self.slave.exitInitializationMode()

    def set_real(self, names_values):
        refs, values = [self.vr[n] for n in names_values], list(names_values.values())
        if self.version == "2.0":
            self.slave.setReal(refs, values)
        else:
            self.slave.setFloat64(refs, values)

    def get_real(self, refs):
        return (self.slave.getReal(refs) if self.version == "2.0"
                else self.slave.getFloat64(refs))

    def step(self, t, dt):
        self.slave.doStep(t, dt)

    def free(self):
        if self.version == "2.0":
            self.slave.fmi2FreeInstance(self.slave.component)
        else:
            self.slave.fmi3FreeInstance(self.slave.component)


@pytest.fixture(params=[(v, n) for v in VERSIONS for n in sorted(MODELS)],
                ids=lambda p: f"{p[1]}-fmi{p[0][0]}")
def native(request, native_fmu_paths):
    version, name = request.param
    instance = Native(native_fmu_paths[version][name], f"sm-{name}")
    yield instance
    instance.free()


def _refused(instance, call, *args, text):
    with pytest.raises(FMICallException) as failure:
        call(*args)
    assert failure.value.status == 3  # fmi2Error / fmi3Error: not a fatal
    log = instance.log_text()
    assert text in log, log


def _first_parameter(instance):
    name = next((v.name for v in instance.md.modelVariables
                 if v.causality == "parameter" and v.type in ("Real", "Float64")), None)
    if name is None:  # e.g. IdealSensor: no parameter to refuse
        pytest.skip("the model has no Real parameter")
    return name


def test_a_step_after_terminate_is_refused(native):
    native.start()
    native.step(0.0, 0.001)
    native.slave.terminate()
    _refused(native, native.step, 0.001, 0.001, text="not allowed in state terminated")


def test_a_step_that_jumps_back_is_refused(native):
    native.start()
    native.step(0.0, 0.001)
    _refused(native, native.step, 0.0, 0.001,
             text="step at t = 0.0 s, but the instance is at t = 0.001 s")


def test_a_fixed_parameter_set_in_step_mode_is_refused(native):
    native.start()
    parameter = _first_parameter(native)
    _refused(native, native.set_real, {parameter: 1.0},
             text=f"parameter {parameter} is fixed")


def test_an_unknown_reference_is_refused_by_number(native):
    native.start()
    _refused(native, native.get_real, [987654], text="no variable has value reference 987654")


def test_nan_and_out_of_range_values_are_named(native):
    inputs = [v.name for v in native.md.modelVariables if v.causality == "input"
              and v.type in ("Real", "Float64")]
    native.start()
    native.set_real({inputs[0]: math.nan})
    _refused(native, native.step, 0.0, 0.001, text=f"input {inputs[0]} = nan is not finite")


def test_a_parameter_outside_its_range_fails_initialisation_naming_it(native):
    bounded = next((v for v in native.md.modelVariables if v.causality == "parameter"
                    and v.type in ("Real", "Float64") and v.min is not None), None)
    if bounded is None:  # e.g. IdealSensor: no parameter to refuse
        pytest.skip("the model has no bounded Real parameter")
    if native.version == "2.0":
        native.slave.setupExperiment(startTime=0.0)
        native.slave.enterInitializationMode()
    else:
        native.slave.enterInitializationMode(startTime=0.0)
    native.set_real({bounded.name: float(bounded.min) - 1.0})
    _refused(native, native.slave.exitInitializationMode,
             text=f"parameter {bounded.name} = {float(bounded.min) - 1.0!r}")


def test_garbage_and_foreign_states_are_refused_and_a_state_restores(native,
                                                                     native_fmu_paths):
    native.start()
    native.step(0.0, 0.001)
    state = native.slave.getFMUState() if native.version == "3.0" \
        else native.slave.getFMUstate()
    outputs = [v.valueReference for v in native.md.modelVariables
               if v.causality == "output" and v.type in ("Real", "Float64")]
    native.step(0.001, 0.001)
    after = native.get_real(outputs)
    if native.version == "2.0":
        native.slave.setFMUstate(state)
        blob = native.slave.serializeFMUstate(state)
    else:
        native.slave.setFMUState(state)
        blob = native.slave.serializeFMUState(state)
    native.step(0.001, 0.001)
    assert native.get_real(outputs) == after
    deserialize = (native.slave.deSerializeFMUstate if native.version == "2.0"
                   else native.slave.deserializeFMUState)
    assert deserialize(blob) is not None
    other = next(n for n in MODELS if n != native.md.coSimulation.modelIdentifier)
    foreign = Native(native_fmu_paths[native.version][other], "foreign")
    foreign.start()
    if foreign.version == "2.0":
        foreign_blob = foreign.slave.serializeFMUstate(foreign.slave.getFMUstate())
    else:
        foreign_blob = foreign.slave.serializeFMUState(foreign.slave.getFMUState())
    foreign.free()
    _refused(native, deserialize, bytes(foreign_blob),
             text=f"is a state of {other}, not of this model")


def test_a_garbage_blob_is_refused(native):
    native.start()
    deserialize = (native.slave.deSerializeFMUstate if native.version == "2.0"
                   else native.slave.deserializeFMUState)
    _refused(native, deserialize, b"\x00garbage\xff" * 3, text="has the wrong size")


def test_a_wrong_guid_is_refused_without_an_instance(native_fmu_paths):
    for version, name, path in _all(native_fmu_paths):
        md = read_model_description(str(path))
        cls = FMU2Slave if version == "2.0" else FMU3Slave
        slave = cls(guid="{not-this-one}", unzipDirectory=extract(str(path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
        with pytest.raises(Exception, match="Failed to instantiate"):
            if version == "2.0":
                slave.instantiate()
            else:
                slave.instantiate(logMessage=lambda *_: None)


def test_many_instances_in_one_process_are_independent(native_fmu_paths):
    path = native_fmu_paths["2.0"]["IdealActuator"]
    instances = [Native(path, f"i{k}") for k in range(200)]
    for k, instance in enumerate(instances):
        instance.set_real({"command": float(k), "omega": 1.0})
        instance.start()
        instance.step(0.0, 0.01)
    taus = [instance.get_real([instance.vr["tau"]])[0] for instance in instances]
    assert taus == [min(float(k), 100.0) for k in range(200)]
    for instance in instances:
        instance.free()


def test_null_arguments_are_errors_not_crashes(native_fmu_paths):
    path = native_fmu_paths["2.0"]["PassiveArm"]
    instance = Native(path, "nulls")
    instance.start()
    dll, component = instance.slave.dll, instance.slave.component
    dll.fmi2GetReal.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                                ctypes.c_void_p]
    assert dll.fmi2GetReal(component, None, 3, None) == 3
    dll.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                               ctypes.c_int]
    assert dll.fmi2DoStep(None, 0.0, 0.001, 1) == 3
    dll.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    dll.fmi2FreeInstance(None)
    instance.free()
