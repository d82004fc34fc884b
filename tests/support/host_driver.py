"""A host process that drives FMUs through fmpy's raw FMI calls in ways that crashed hosts
with pythonfmu 0.7.0's wrapper; run as a script, its exit status is the verdict.

usage: python host_driver.py failing-calls FMU [N_INSTANCES]
       python host_driver.py nan-measurement FMU

- ``failing-calls``: N instances (default 8) one after another, each making one call that
  fails (an unknown value reference for every getter and setter, a step before
  initialisation, a garbage state blob restored, a bad parameter at initialisation, ...),
  then freed; then one more instance runs a step, and the process exits.
- ``nan-measurement``: a SlidingController stepped with a NaN measurement, three times.
"""

import gc
import math
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def _instance(path, md, unzipped, name):
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate(loggingOn=False)
    return slave


def _failing_calls(md):
    """One failing call per entry: ``call(slave)``."""
    unknown = [10**6]
    parameter = next((v for v in md.modelVariables if v.causality == "parameter"
                      and v.type == "Real"), None)

    def initialised(slave):
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()

    def bad_parameter(slave):
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setReal([parameter.valueReference], [math.nan])
        slave.exitInitializationMode()

    def garbage_state(slave):
        initialised(slave)
        state = slave.deSerializeFMUstate(b"\x00garbage\xff" * 4)
        slave.setFMUstate(state)

    def step_backwards(slave):
        initialised(slave)
        slave.doStep(0.0, 0.001)
        slave.doStep(0.0, 0.001)

    return [
        lambda s: s.getReal(unknown),
        lambda s: s.setReal(unknown, [1.0]),
        lambda s: s.getInteger(unknown),
        lambda s: s.setInteger(unknown, [1]),
        lambda s: s.doStep(0.0, 0.001),
        bad_parameter,
        garbage_state,
        step_backwards,
        lambda s: (initialised(s), s.getBoolean(unknown)),
    ]


def failing_calls(path, n=8):
    md = read_model_description(path)
    unzipped = extract(path)
    calls = _failing_calls(md)
    failed = 0
    for i in range(n):
        slave = _instance(path, md, unzipped, f"failing{i}")
        try:
            calls[i % len(calls)](slave)
        except Exception:  # noqa: BLE001 - the call is meant to fail
            failed += 1
        gc.collect()
        slave.fmi2FreeInstance(slave.component)
        gc.collect()
    slave = _instance(path, md, unzipped, "after")
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(0.0, 0.001)
    slave.fmi2FreeInstance(slave.component)
    gc.collect()
    print(f"{failed} of {n} calls failed as they should")


def nan_measurement(path):
    md = read_model_description(path)
    unzipped = extract(path)
    q3 = next(v.valueReference for v in md.modelVariables if v.name == "q3")
    for i in range(3):
        slave = _instance(path, md, unzipped, f"nan{i}")
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.setReal([q3], [math.nan])
        try:
            slave.doStep(0.0, 0.001)
        except Exception:  # noqa: BLE001 - the NaN is meant to fail the step
            pass
        slave.fmi2FreeInstance(slave.component)
        gc.collect()


def main(argv):
    case = argv[0]
    if case == "failing-calls":
        failing_calls(argv[1], int(argv[2]) if len(argv) > 2 else 8)
    elif case == "nan-measurement":
        nan_measurement(argv[1])
    else:
        raise SystemExit(f"unknown case {case!r}")
    sys.exit(0)


if __name__ == "__main__":
    main(sys.argv[1:])
