"""The native FMUs in other hosts: rebuilt from their own sources/ with fmpy's standard
CMake route (so the sources are complete for other platforms), run by the repository's C
host with an empty environment (no Python anywhere), by libcosim from the exported SSP and
by fmpy's container FMU, each equal to our master or to fmpy."""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu

from passive_arm.devtools.references import output_names
from passive_arm.engine.master import run
from passive_arm.engine.scenario import Scenario, load_scenario
from passive_arm.interop.container import event_input, export_closed_loop_fmu
from passive_arm.interop.ssp import export_ssp, run_libcosim

HOST_SOURCE = Path(__file__).parents[1] / "support" / "native_fmi_host.c"
STOP_TIME, EVENT_TIME = 2.5, 1.25
# As tests/interop/test_engines.py: libcosim's integer-nanosecond times differ from k*h by
# an ulp; the container is bit-identical.
LIBCOSIM_TOLERANCE = 1e-10
INPUT_DEPENDENT_AT_START = {"plant.qdd1", "plant.qdd2", "plant.qdd3",
                            "plant.brake2_torque", "plant.brake3_torque"}

def _sanitizer_runtime() -> list[str]:
    """``NAME=value`` of the sanitizer runtime when the FMUs were built with sanitizers
    (tests/native/test_sanitizers.py): their binaries need it preloaded, nothing else."""
    if "-fsanitize" not in os.environ.get("PASSIVE_ARM_NATIVE_CFLAGS", ""):
        return []
    return [f"{name}={os.environ[name]}" for name in ("LD_PRELOAD", "ASAN_OPTIONS",
                                                       "UBSAN_OPTIONS") if name in os.environ]


linux_gcc = pytest.mark.skipif(not sys.platform.startswith("linux")
                               or shutil.which("gcc") is None, reason="needs Linux and gcc")


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("cmake") is None, reason="needs cmake")
@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_a_binary_rebuilt_from_sources_gives_the_same_results(native_fmu_paths, tmp_path,
                                                               version):
    from fmpy.build import build_platform_binary

    for name, path in native_fmu_paths[version].items():
        folder = tmp_path / name
        with zipfile.ZipFile(path) as archive:
            archive.extractall(folder)
        shutil.rmtree(folder / "binaries")
        build_dir = tmp_path / f"build-{name}"
        build_dir.mkdir()
        build_platform_binary(folder, build_dir=build_dir)
        outputs = output_names(path)
        rebuilt = simulate_fmu(str(folder), output=outputs, validate=False)
        shipped = simulate_fmu(str(path), output=outputs, validate=False)
        for signal in outputs:
            np.testing.assert_array_equal(rebuilt[signal], shipped[signal],
                                          err_msg=f"{name} {version}: {signal}")


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    binary = tmp_path_factory.mktemp("host") / "native_fmi_host"
    subprocess.run(["gcc", "-O2", "-o", str(binary), str(HOST_SOURCE), "-ldl"], check=True)
    return binary


@linux_gcc
def test_the_c_host_runs_them_with_an_empty_environment(c_host, native_fmu_paths):
    for name, fmu in native_fmu_paths["2.0"].items():
        md = read_model_description(str(fmu))
        outputs = [v for v in md.modelVariables if v.causality == "output"
                   and v.type == "Real"]
        experiment = md.defaultExperiment
        step, stop = float(experiment.stepSize), float(experiment.stopTime)
        run_ = subprocess.run(["env", "-i", *_sanitizer_runtime(), str(c_host),
                               extract(str(fmu)), md.coSimulation.modelIdentifier, md.guid, repr(step),
                               str(round(stop / step)),
                               ",".join(str(v.valueReference) for v in outputs)],
                              capture_output=True, text=True, timeout=60)
        assert run_.returncode == 0, f"{name}: {run_.stderr[-1000:]}"
        native = np.loadtxt(run_.stdout.splitlines(), delimiter=",", ndmin=2)
        reference = simulate_fmu(str(fmu), output=[v.name for v in outputs],
                                 output_interval=step, stop_time=stop, validate=False)
        for column, output in enumerate(outputs, start=1):
            np.testing.assert_array_equal(native[:, column], reference[output.name],
                                          err_msg=f"{name}.{output.name}")


def _short_paper(actuator=None) -> Scenario:
    overrides = ["experiment.scheme=jacobi", "implementation=native"]
    if actuator:
        overrides.append(f"actuator={actuator}")
    data = load_scenario("paper_afsc", overrides=overrides).to_dict()
    data["experiment"]["stop_time"] = STOP_TIME
    data["events"] = [{**e, "time": EVENT_TIME} for e in data["events"]]
    return Scenario.from_dict(data)


def _worst(master, other, names):
    worst = {}
    for name in names:
        first = 1 if name in INPUT_DEPENDENT_AT_START else 0
        mine = np.asarray(master.signals[name], float)[first:]
        worst[name] = float(np.max(np.abs(mine - np.asarray(other[name], float)[first:])))
    return worst


@pytest.mark.libcosim
@pytest.mark.parametrize("actuator", [None, "dc_motor"])
def test_libcosim_runs_the_native_ssp_like_the_master(fmu_dir, native_fmu_paths, tmp_path,
                                                       actuator):
    scenario = _short_paper(actuator)
    master = run(scenario, fmu_dir)
    assert master.status == "ok", master.error
    assert {f["generation_tool"] for f in master.fmus.values()} == {"passive-arm native build"}
    ssp = export_ssp(scenario, native_fmu_paths["2.0"], tmp_path / "native.ssp")
    names = [n for n, v in master.signals.items() if np.asarray(v).dtype.kind == "f"]
    result = run_libcosim(ssp, STOP_TIME, scenario.step, names)
    worst = _worst(master, result, names)
    assert max(worst.values()) <= LIBCOSIM_TOLERANCE, sorted(worst.items(),
                                                             key=lambda kv: -kv[1])[:5]


def test_the_container_fmu_of_native_components_needs_no_tool(fmu_dir, native_fmu_paths,
                                                              tmp_path):
    scenario = _short_paper()
    master = run(scenario, fmu_dir)
    fmu = export_closed_loop_fmu(scenario, native_fmu_paths["2.0"], tmp_path / "Loop.fmu")
    assert not read_model_description(str(fmu)).coSimulation.needsExecutionTool
    names = ["plant.q3", "controller.tau1_cmd"]
    result = simulate_fmu(str(fmu), input=event_input(scenario, fmu), output=names,
                          output_interval=scenario.step, validate=False)
    for name in names:
        np.testing.assert_array_equal(result[name], master.signals[name], err_msg=name)


def test_fmi3_runs_in_the_master_equal_to_fmi2(fmu_dir):
    scenario = _short_paper()
    fmi2 = run(scenario, fmu_dir)
    fmi3 = run(Scenario.from_dict({**scenario.to_dict(), "fmi_version": "3.0"}), fmu_dir)
    assert {f["fmi_version"] for f in fmi3.fmus.values()} == {"3.0"}
    for name, values in fmi2.signals.items():
        np.testing.assert_array_equal(fmi3.signals[name], values, err_msg=name)
