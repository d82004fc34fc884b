"""A host process that drives FMUs through fmpy's raw FMI calls in ways that crashed hosts
with pythonfmu 0.7.0's wrapper; run as a script, its exit status is the verdict.

usage: python host_driver.py failing-calls FMU [N_INSTANCES]
       python host_driver.py nan-measurement FMU
       python host_driver.py fuzz FMU SEED [N_CALLS]

- ``failing-calls``: N instances (default 8) one after another, each making one call that
  fails (an unknown value reference for every getter and setter, a step before
  initialisation, a garbage state blob restored, a bad parameter at initialisation, ...),
  then freed; then one more instance runs a step, and the process exits.
- ``nan-measurement``: a SlidingController stepped with a NaN measurement, three times.
- ``fuzz``: N_CALLS (default 300) FMI calls drawn at random (seeded) on up to three live
  instances: every call of the co-simulation interface, in any order, with values that
  include NaN, infinities, huge numbers and unknown value references, and FMU states
  that are valid, of another instance, or garbage. Only what FMI makes the host's own
  fault is left out: a call on a freed instance or with a freed state.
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


ODD_REALS = (math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 5e-324, 1.0, -1.0)
ODD_INTEGERS = (0, 1, -1, 2**31 - 1, -2**31, 7)


def fuzz(path, seed, n_calls=300):
    import random

    md = read_model_description(path)
    unzipped = extract(path)
    rng = random.Random(seed)
    reals = [v.valueReference for v in md.modelVariables if v.type == "Real"]
    integers = [v.valueReference for v in md.modelVariables if v.type == "Integer"]
    instances, states, blobs = [], [], [b"", b"\x00garbage", b"{}", b'{"fmu": 1}']
    made = failed = steps = 0

    def refs(pool):
        k = rng.randint(0, 3)
        return [rng.choice(pool) if pool and rng.random() < 0.8 else rng.randint(-5, 10**6)
                for _ in range(k)]

    def real():
        return rng.choice(ODD_REALS) if rng.random() < 0.3 else rng.uniform(-2, 2)

    def time_of(slave):
        return slave.t if rng.random() < 0.8 else rng.choice((0.0, -1.0, slave.t + 1.0,
                                                              math.nan))

    def step_size():
        return rng.choice((1e-3, 1e-2, 0.1)) if rng.random() < 0.8 else rng.choice(
            (0.0, -1e-3, math.nan, math.inf, 1e300))

    def do_step(s):
        t, h = time_of(s), step_size()
        s.doStep(t, h)
        s.t = t + h

    def start(s):
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.t = 0.0

    calls = {
        "start": start,
        "setupExperiment": lambda s: s.setupExperiment(startTime=rng.choice((0.0, 1.0,
                                                                             math.nan))),
        "enterInitializationMode": lambda s: s.enterInitializationMode(),
        "exitInitializationMode": lambda s: s.exitInitializationMode(),
        "setReal": lambda s: (lambda r: s.setReal(r, [real() for _ in r]))(refs(reals)),
        "getReal": lambda s: s.getReal(refs(reals)),
        "setInteger": lambda s: (lambda r: s.setInteger(
            r, [rng.choice(ODD_INTEGERS) for _ in r]))(refs(integers)),
        "getInteger": lambda s: s.getInteger(refs(integers)),
        "getBoolean": lambda s: s.getBoolean(refs([])),
        "doStep": do_step,
        "getFMUstate": lambda s: states.append((s, s.getFMUstate())),
        "setFMUstate": lambda s: states and s.setFMUstate(rng.choice(states)[1]),
        "serializeFMUstate": lambda s: states and blobs.append(
            s.serializeFMUstate(rng.choice(states)[1])),
        "deSerializeFMUstate": lambda s: states.append(
            (s, s.deSerializeFMUstate(rng.choice(blobs)))),
        "terminate": lambda s: s.terminate(),
        "reset": lambda s: s.reset(),
    }
    # Stepping is what a host mostly does; an instance that refused a call is often freed
    # (as a host would), so fresh instances keep reaching step mode.
    weights = {"doStep": 8, "start": 3, "setReal": 3, "getReal": 3}
    names = sorted(calls)
    name_weights = [weights.get(n, 1) for n in names]
    for _ in range(n_calls):
        if not instances or (len(instances) < 3 and rng.random() < 0.05):
            slave = _instance(path, md, unzipped, f"fuzz{made}")
            slave.t, slave.refused = 0.0, False
            instances.append(slave)
            made += 1
            if rng.random() < 0.7:
                start(slave)
            continue
        slave = rng.choice(instances)
        if rng.random() < (0.3 if slave.refused else 0.02):
            # A freed instance's states go with it (FMI: using them is the host's fault).
            for owner, state in [x for x in states if x[0] is slave]:
                states.remove((owner, state))
            instances.remove(slave)
            slave.fmi2FreeInstance(slave.component)
            gc.collect()
            continue
        name = rng.choices(names, name_weights)[0]
        try:
            calls[name](slave)
            steps += name == "doStep"
        except Exception:  # noqa: BLE001 - most random calls are meant to fail
            failed += 1
            slave.refused = True
    for slave in instances:
        slave.fmi2FreeInstance(slave.component)
    gc.collect()
    print(f"{n_calls} calls on {made} instances, {failed} refused, {steps} steps taken")


def main(argv):
    case = argv[0]
    if case == "failing-calls":
        failing_calls(argv[1], int(argv[2]) if len(argv) > 2 else 8)
    elif case == "nan-measurement":
        nan_measurement(argv[1])
    elif case == "fuzz":
        fuzz(argv[1], int(argv[2]), int(argv[3]) if len(argv) > 3 else 300)
    else:
        raise SystemExit(f"unknown case {case!r}")
    sys.exit(0)


if __name__ == "__main__":
    main(sys.argv[1:])
