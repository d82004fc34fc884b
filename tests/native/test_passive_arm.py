"""The native (C) PassiveArm FMU against the Python one: the same outputs, bit for bit,
over every regime of the model (brakes ideal and finite, holding, slipping, relocking and
released; impulses of ideal brakes on moving joints; gravity, payload changes, friction,
uncertainty, sinusoidal and random disturbances; a communication step that is not a
multiple of the internal step), in FMI 2.0 and 3.0; FMU states; the refusals' texts.

The C core is plant/native/simulator.c (twin of plant/simulator.py), the glue
fmus/native/models/passive_arm.c (twin of fmus/models/passive_arm.py)."""

import ctypes
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave

from support.fmu_instance import Instance as Fmi2Instance
from passive_arm.fmus.build import MODELS_DIR, ModelSource
from passive_arm.fmus.native_build import build_native_fmu
from passive_arm import plant
from passive_arm.plant.arm import ArmParameters
from passive_arm.plant.disturbance import RandomTorque
from passive_arm.plant.simulator import PassiveArmSimulator

OUT_NAMES = ["q1", "q2", "q3", "qd1", "qd2", "qd3", "qdd1", "qdd2", "qdd3", "brake2_torque",
             "brake3_torque", "x_tip", "y_tip", "energy"]
COLUMN = {name: i for i, name in enumerate(OUT_NAMES)}
DT = 1e-3
# Every feature on, in a vertical plane; finite brakes weak enough to slip under gravity
# and strong enough to hold at rest.
ALL_FEATURES = {"inclination": math.pi / 2, "brake2_capacity": 30.0, "brake3_capacity": 8.0,
                "f_uncertainty": 0.9, "b_uncertainty": 0.2, "friction_viscous": 0.02,
                "friction_coulomb": 0.05, "disturbance_std": 0.3,
                "hf_disturbance_amplitude": 0.2, "q2_0": 0.2, "q3_0": -0.3, "qd2_0": 0.5,
                "qd3_0": -0.5}
SEED = {"disturbance_seed": 7}
BRAKE2 = (1.0, 0.3, 1.0, 1.0, 0.0, 0.6)
BRAKE3 = (1.0, 1.0, 0.0, 0.7, 1.0, 0.4)
PAYLOAD = (0.0, 0.0, 1.85, 1.85, 0.5, 0.0)


def schedule(k):
    """Inputs of step k: brake commands switching every 0.25 s (partial, full, released),
    the payload every 0.4 s, a sinusoidal torque."""
    return {"tau1": 20.0 * math.sin(2.0 * k * DT), "brake2": BRAKE2[(k // 250) % 6],
            "brake3": BRAKE3[(k // 250) % 6], "payload_mass": PAYLOAD[(k // 400) % 6]}


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    """FMI version -> (native FMU, its unzipped folder)."""
    model = ModelSource(MODELS_DIR / "passive_arm.py")
    fmus = {}
    for version in ("2.0", "3.0"):
        folder = tmp_path_factory.mktemp(f"native{version[0]}")
        fmu = build_native_fmu(model, folder, version)
        fmus[version] = (fmu, extract(str(fmu)))
    return fmus


@pytest.fixture(scope="module")
def python_fmu(fmu_paths):
    fmu = fmu_paths["PassiveArm"]
    return fmu, extract(str(fmu))


class Fmi3Instance:
    """The FMI 3.0 counterpart of support.fmu_instance.Instance (what these tests use)."""

    def __init__(self, fmu, unzipped, real_outputs, name="instance"):
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.real_outputs = [self.vr[n] for n in real_outputs]
        self.messages = []
        self.slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipped,
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=name)
        self.slave.instantiate(loggingOn=True, logMessage=self._log)

    def _log(self, env, status, category, message):
        self.messages.append(message.decode("utf-8", "replace") if message else "")

    def start(self, reals=None, integers=None):
        self.slave.enterInitializationMode(startTime=0.0)
        self.set(reals or {}, integers)
        self.slave.exitInitializationMode()

    def set(self, reals, integers=None):
        if reals:
            self.slave.setFloat64([self.vr[n] for n in reals], list(reals.values()))
        if integers:
            self.slave.setInt32([self.vr[n] for n in integers], list(integers.values()))

    def step(self, t, dt):
        self.slave.doStep(t, dt)

    def outputs(self):
        return self.slave.getFloat64(self.real_outputs)

    def free(self):
        self.slave.terminate()
        self.slave.freeInstance()


def instance(fmu, unzipped, version="2.0", name="arm"):
    if version == "3.0":
        return Fmi3Instance(fmu, unzipped, OUT_NAMES, name=name)
    inst = Fmi2Instance(fmu, unzipped, OUT_NAMES, name=name)
    inst.step = inst.slave.doStep
    return inst


def drive(inst, reals, integers, inputs, n, dt=DT, first=0):
    """Outputs after initialisation (when first == 0) and after each of n steps."""
    if first == 0:
        inst.start({**reals, **inputs(0)}, integers)
    rows = [inst.outputs()] if first == 0 else []
    for k in range(first, first + n):
        inst.set(inputs(k))
        inst.step(k * dt, dt)
        rows.append(inst.outputs())
    return np.array(rows)


def run_both(native_fmu, python_fmu, reals, integers, inputs, n, dt=DT, version="2.0"):
    results = []
    for (fmu, unzipped), v in ((python_fmu, "2.0"), (native_fmu, version)):
        inst = instance(fmu, unzipped, v)
        results.append(drive(inst, reals, integers, inputs, n, dt))
        inst.free()
    return results


def assert_same(python, native, what):
    """Bit-identical outputs; the message gives the largest difference per output."""
    assert python.shape == native.shape
    if np.array_equal(python, native):
        return
    difference = np.abs(python - native)
    scale = np.maximum(np.abs(python), 1e-300)
    relative = difference / scale
    worst = {name: (float(difference[:, i].max()), float(relative[:, i].max()))
             for i, name in enumerate(OUT_NAMES) if difference[:, i].max() > 0.0}
    row = int(np.argwhere(difference > 0.0)[0][0])
    raise AssertionError(f"{what}: native differs from Python (first at row {row}); "
                         f"max abs, rel difference per output: {worst}")


def regimes(rows, commands, joint, capacity):
    """Row counts of the brake regimes of a joint: locked (at rest, braked, within
    capacity), slipping (moving, |torque| = capacity x command), released (command 0)."""
    speed = rows[1:, COLUMN[f"qd{joint}"]]
    torque = rows[1:, COLUMN[f"brake{joint}_torque"]]
    command = np.asarray(commands)
    braked = command > 0.0
    locked = braked & (speed == 0.0) & (np.abs(torque) <= capacity * command)
    slipping = braked & (speed != 0.0) & (np.abs(torque) == capacity * command)
    released = ~braked & (torque == 0.0) & (speed != 0.0)
    # Transitions at a constant command: a lock that gives way, a slip that stops.
    same = command[1:] == command[:-1]
    gives_way = int(np.sum(same & locked[:-1] & slipping[1:]))
    stops = int(np.sum(same & slipping[:-1] & locked[1:]))
    return {"locked": int(locked.sum()), "slipping": int(slipping.sum()),
            "released": int(released.sum()), "gives way": gives_way, "stops": stops}


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_every_feature_with_stick_slip_payload_and_switching_brakes(native, python_fmu,
                                                                   version):
    n = 3000
    python, native_rows = run_both(native[version], python_fmu, ALL_FEATURES, SEED,
                                   schedule, n, version=version)
    assert_same(python, native_rows, f"FMI {version}, every feature")
    for joint, commands in ((2, BRAKE2), (3, BRAKE3)):
        capacity = ALL_FEATURES[f"brake{joint}_capacity"]
        counts = regimes(python, [commands[(k // 250) % 6] for k in range(n)], joint,
                         capacity)
        assert all(counts.values()), f"joint {joint}: a regime is missing: {counts}"


def test_ideal_brakes_stop_moving_joints_with_an_impulse(native, python_fmu):
    """Capacity 0 is an ideal brake (the Python FMU's rule): engaged on a moving joint it
    stops it at once; a step of 2.5 internal steps; gravity and the random torque on."""
    reals = {"inclination": math.pi / 2, "disturbance_std": 0.1, "q1_0": 0.3, "q2_0": 0.5,
             "q3_0": -0.4, "qd1_0": 1.0, "qd2_0": -1.5, "qd3_0": 2.0, "internal_step": 1e-3}
    dt = 2.5e-3
    n = 1500
    python, native_rows = run_both(native["2.0"], python_fmu, reals,
                                   {"disturbance_seed": 3}, schedule, n, dt=dt)
    assert_same(python, native_rows, "ideal brakes")
    # Both brakes engaged at the start on joints turning at -1.5 and 2 rad/s: stopped at
    # once, joint 1 keeping its momentum.
    assert python[0, COLUMN["qd2"]] == python[0, COLUMN["qd3"]] == 0.0
    assert python[0, COLUMN["qd1"]] not in (0.0, 1.0)
    for joint, commands in ((2, BRAKE2), (3, BRAKE3)):
        command = np.array([commands[(k // 250) % 6] for k in range(n)])
        speed = python[1:, COLUMN[f"qd{joint}"]]
        engaged = np.flatnonzero((command[1:] > 0.0) & (command[:-1] == 0.0)) + 1
        # Moving just before the command, stopped at the end of the step that engages it.
        assert np.any(speed[engaged - 1] != 0.0) and np.all(speed[engaged] == 0.0)
        assert np.all(python[1:, COLUMN[f"brake{joint}_torque"]][command == 0.0] == 0.0)


def test_default_experiment_is_the_python_fmus(native, python_fmu):
    results = [simulate_fmu(str(fmu), output=OUT_NAMES, validate=False)
               for fmu in (python_fmu[0], native["2.0"][0], native["3.0"][0])]
    for result, version in zip(results[1:], ("2.0", "3.0")):
        assert np.array_equal(result["time"], results[0]["time"])
        assert_same(np.array([list(r)[1:] for r in results[0]]),
                    np.array([list(r)[1:] for r in result]),
                    f"default experiment {version}")


def test_fmu_state_round_trip_and_transfer(native, python_fmu):
    """getFMUstate / setFMUstate / serialize: the native continuation is repeated exactly,
    also in another instance given the serialized state, and is the Python FMU's."""
    fmu, unzipped = native["2.0"]
    inst = instance(fmu, unzipped)
    drive(inst, ALL_FEATURES, SEED, schedule, 600)

    def continuation():
        return drive(inst, {}, None, schedule, 500, first=600).tolist()

    state = inst.slave.getFMUstate()
    serialized = inst.slave.serializeFMUstate(state)
    first = inst.check_state_round_trip(continuation)

    other = instance(fmu, unzipped, name="other")
    other.start()
    other.slave.setFMUstate(other.slave.deSerializeFMUstate(serialized))
    assert drive(other, {}, None, schedule, 500, first=600).tolist() == first
    other.free()

    python = instance(*python_fmu, name="python")
    drive(python, ALL_FEATURES, SEED, schedule, 600)
    assert_same(drive(python, {}, None, schedule, 500, first=600), np.array(first),
                "continuation")
    python.free()
    inst.slave.freeFMUstate(state)
    inst.free()
    rows = np.array(first)
    assert np.any(rows[:, COLUMN["qd3"]] == 0.0) and np.any(rows[:, COLUMN["qd3"]] != 0.0)


def python_error(step_args, **parameters):
    """The ValueError text of the Python core for a step."""
    sim = PassiveArmSimulator(ArmParameters(), brake2_capacity=math.inf,
                              brake3_capacity=math.inf, **parameters)
    sim.initialize(0.0, 2.0, 1.0, 0.0)
    with pytest.raises(ValueError) as error:
        for k in range(100):
            sim.step(k * step_args["dt"], step_args["dt"], step_args["tau1"], 1.0, 0.0)
    return str(error.value)


@pytest.mark.parametrize("reals, step, expected", [
    ({"internal_step": 2e-3}, {"dt": 1e-3, "tau1": 2.0}, "larger than the communication"),
    ({"internal_step": 1e-12}, {"dt": 1e-3, "tau1": 2.0}, "RK4 steps"),
    ({}, {"dt": 1e-3, "tau1": 1e300}, "diverged"),
])
def test_refusals_say_what_the_python_core_says(native, reals, step, expected):
    text = python_error(step, **reals)
    assert expected in text
    for version in ("2.0", "3.0"):
        inst = instance(*native[version], version=version, name="bad")
        inst.start(reals)
        inst.set({"tau1": step["tau1"]})
        with pytest.raises(Exception):
            for k in range(100):
                inst.step(k * step["dt"], step["dt"])
        log = inst.logger.text() if version == "2.0" else "\n".join(inst.messages)
        assert text in log, f"FMI {version}: {log!r} does not contain {text!r}"
        inst.slave.freeInstance()



@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_c_random_stream_is_the_pythons(tmp_path):
    """plant/native/disturbance.c draws what plant/disturbance.py draws, bit for bit, for
    any seed and position (the FMU runs above reach only a few thousand draws of two)."""
    library = tmp_path / "libdisturbance.so"
    source = Path(plant.__file__).parent / "native" / "disturbance.c"
    subprocess.run(["gcc", "-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared", "-o",
                    str(library), str(source), "-lm"], check=True)
    c = ctypes.CDLL(str(library))

    class Random(ctypes.Structure):  # DisturbanceRandom of disturbance.h
        _fields_ = [("std", ctypes.c_double), ("base_seed", ctypes.c_uint64),
                    ("seed", ctypes.c_uint64), ("state0", ctypes.c_uint64),
                    ("index", ctypes.c_uint64)]

    c.disturbance_random_init.argtypes = [ctypes.POINTER(Random), ctypes.c_double,
                                          ctypes.c_uint64]
    c.disturbance_random_seek.argtypes = [ctypes.POINTER(Random), ctypes.c_uint64,
                                          ctypes.c_uint64]
    c.disturbance_random_draw.argtypes = [ctypes.POINTER(Random)]
    c.disturbance_random_draw.restype = ctypes.c_double
    for seed in (0, 3, 2**31 - 1, 2**64 - 1):
        for start in (0, 2**40 + 17, 2**64 - 300):
            python = RandomTorque(0.3, seed)
            python.set_state({"seed": seed, "index": start})
            r = Random()
            c.disturbance_random_init(ctypes.byref(r), 0.3, seed)
            c.disturbance_random_seek(ctypes.byref(r), seed, start)
            n = 2000 if start == 0 else 300
            native = [c.disturbance_random_draw(ctypes.byref(r)) for _ in range(n)]
            assert native == [python.draw() for _ in range(n)], (seed, start)
