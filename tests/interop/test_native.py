"""A native host runs the FMUs: tests/native_fmi_host.c (dlopen + the FMI 2.0 C calls, no
Python of its own), built with gcc, given libpython by LD_PRELOAD and the packages by
PYTHONPATH, reproduces fmpy's run of every FMU's default experiment."""

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu


HOST_SOURCE = Path(__file__).parents[1] / "support" / "native_fmi_host.c"
LIBPYTHON = Path(sysconfig.get_config_var("LIBDIR") or "") / (
    sysconfig.get_config_var("INSTSONAME") or "")

pytestmark = [pytest.mark.native_host, pytest.mark.skipif(
    not sys.platform.startswith("linux") or shutil.which("gcc") is None
    or not LIBPYTHON.is_file(), reason="needs Linux, gcc and a shared libpython")]


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    binary = tmp_path_factory.mktemp("native") / "native_fmi_host"
    subprocess.run(["gcc", "-O2", "-o", str(binary), str(HOST_SOURCE), "-ldl"], check=True)
    return binary


def _native_run(host, fmu, environment):
    md = read_model_description(str(fmu))
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    experiment = md.defaultExperiment
    step, stop = float(experiment.stepSize), float(experiment.stopTime)
    run = subprocess.run([str(host), extract(str(fmu)), md.coSimulation.modelIdentifier,
                          md.guid, repr(step), str(round(stop / step)),
                          ",".join(str(v.valueReference) for v in outputs)],
                         capture_output=True, text=True, env=environment)
    return run, [v.name for v in outputs], step, stop


def test_without_libpython_the_native_host_cannot_load_a_python_fmu(host, fmu_paths):
    fmu = next(iter(fmu_paths.values()))
    environment = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    run, _, _, _ = _native_run(host, fmu, environment)
    assert run.returncode != 0
    assert "undefined symbol" in run.stderr


def test_native_host_matches_fmpy(host, fmu_paths):
    # Results only: the exit is the next test's.
    environment = {**os.environ, "LD_PRELOAD": str(LIBPYTHON),
                   "PYTHONPATH": sysconfig.get_paths()["purelib"], "QUICK_EXIT": "1"}
    for name, fmu in fmu_paths.items():
        run, outputs, step, stop = _native_run(host, fmu, environment)
        assert run.returncode == 0, f"{name}: {run.stderr[-1000:]}"
        native = np.loadtxt(run.stdout.splitlines(), delimiter=",", ndmin=2)
        reference = simulate_fmu(str(fmu), output=outputs, output_interval=step,
                                 stop_time=stop, validate=False)
        assert native.shape == (len(reference), len(outputs) + 1), name
        np.testing.assert_array_equal(native[:, 0], reference["time"])
        for column, output in enumerate(outputs, start=1):
            np.testing.assert_array_equal(native[:, column], reference[output],
                                          err_msg=f"{name}.{output}")


RUNS = 20


def _without_exit_hook(unzipped: Path) -> None:
    """Switch the FMU's exit-time workaround off in its unzipped copy (the stock wrapper's
    behaviour), to reproduce the abort it prevents."""
    (framework,) = unzipped.glob("resources/*/fmus/framework.py")
    head, hook, body = framework.read_text().partition("def _finalize_at_exit(")
    marker = "    if not resources:\n        return\n"
    assert hook and marker in body
    framework.write_text(head + hook + body.replace(marker, "    return\n", 1))


def _exit_run(host, unzipped, md, environment):
    output = next(v for v in md.modelVariables if v.causality == "output" and v.type == "Real")
    return subprocess.run([str(host), str(unzipped), md.coSimulation.modelIdentifier,
                           md.guid, "0.001", "3", str(output.valueReference)],
                          capture_output=True, text=True, env=environment, timeout=120)


def _freed_memory_used_at_exit(host, unzipped, md, environment) -> bool:
    """Whether valgrind sees the wrapper's exit handler touch freed memory (deterministic,
    where the abort it causes depends on the heap's layout)."""
    output = next(v for v in md.modelVariables if v.causality == "output" and v.type == "Real")
    run = subprocess.run(["valgrind", str(host), str(unzipped), md.coSimulation.modelIdentifier,
                          md.guid, "0.001", "3", str(output.valueReference)],
                         capture_output=True, text=True, env=environment, timeout=600)
    blocks = run.stderr.split("\n==")
    return any("Invalid" in block and "finalizePythonInterpreter" in "".join(
        blocks[i:i + 4]) for i, block in enumerate(blocks))


def test_a_native_host_exits_normally_after_our_fmus(host, fmu_paths, tmp_path):
    """pythonfmu 0.7.0's wrapper writes into freed heap memory at exit; a native host's
    exit() then aborts. Our FMUs release its interpreter helper first: 0 aborts in RUNS
    runs of each, and valgrind sees no use of freed memory; the same FMU with that switched
    off does use it. (The actuators that import scipy and python-control are left out:
    Python's own finalisation in the wrapper's thread can crash with those loaded, with or
    without this; native hosts should use the native FMUs.)"""
    environment = {**os.environ, "LD_PRELOAD": str(LIBPYTHON),
                   "PYTHONPATH": sysconfig.get_paths()["purelib"]}
    for name in ("PassiveArm", "SlidingController", "IdealActuator"):
        md = read_model_description(str(fmu_paths[name]))
        unzipped = Path(extract(str(fmu_paths[name]), unzipdir=tmp_path / name))
        codes = [_exit_run(host, unzipped, md, environment).returncode for _ in range(RUNS)]
        assert codes == [0] * RUNS, (name, codes)
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is needed to show the bug without the workaround")
    md = read_model_description(str(fmu_paths["PassiveArm"]))
    ours = tmp_path / "PassiveArm"
    stock = Path(extract(str(fmu_paths["PassiveArm"]), unzipdir=tmp_path / "stock"))
    _without_exit_hook(stock)
    assert _freed_memory_used_at_exit(host, stock, md, environment)
    assert not _freed_memory_used_at_exit(host, ours, md, environment)
