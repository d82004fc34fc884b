"""The native (C) actuator FMUs against the Python ones, over every regime of each model,
in FMI 2.0 and 3.0; FMU states; the refusals; the C matrix exponential against scipy's.

C cores: plant/native/ideal_actuator.c, torque_loop.c and dc_motor.c (twins of
plant/actuators/ideal.py, torque_loop.py, dc_motor.py) over motor.c (motor.py) and expm.c
(scipy.linalg.expm); glue: fmus/native/models/<module>.c.

IdealActuator is bit for bit the Python. TorqueLoopActuator and DCMotor discretise through
a matrix exponential: expm.c picks scipy's Pade degree and scaling and evaluates the same
formulas, but in plain loops where scipy calls OpenBLAS (fused multiply-adds, its own
summation order), so the discretisations differ in the last bits. The outputs then differ
by at most 2e-13 of their peak on the default experiments (asserted: 1e-12), 7e-13 in the
other regimes (a steady state near a slow mode amplifies Ad's last bits; asserted: 5e-12)
and 1.2e-10 absolute over 3 s runs (asserted: 1e-9). Per sample the relative difference
is larger only where a value is small next to its run's scale: DCMotor's first steps, whose
torque comes from Ad's gear-deflection row, entries ~1e-6 in a matrix of norm ~150 that
scipy itself gets only to ~5e-12 of the exact value (mpmath), and sign changes."""

import ctypes
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from scipy.linalg._matfuncs_expm import pick_pade_structure

from passive_arm import plant
from passive_arm.engine.fmi import FmuLogger
from passive_arm.plant.actuators.dc_motor import DCMotor
from passive_arm.plant.actuators.motor import RE40_HD160, MotorParameters
from passive_arm.plant.actuators.torque_loop import TorqueLoopActuator

MODULES = {"IdealActuator": "ideal_actuator", "TorqueLoopActuator": "torque_loop_actuator",
           "DCMotor": "dc_motor"}
VERSIONS = ("2.0", "3.0")
OUT = ["tau", "current", "voltage", "power"]
NATIVE = Path(plant.__file__).parent / "native"


@pytest.fixture(scope="module")
def native(native_fmu_paths):
    """(identifier, FMI version) -> (native FMU, its unzipped folder)."""
    return {(identifier, version): (native_fmu_paths[version][identifier],
                                    extract(str(native_fmu_paths[version][identifier])))
            for identifier in MODULES for version in VERSIONS}


@pytest.fixture(scope="module")
def python(fmu_paths):
    return {identifier: (fmu_paths[identifier], extract(str(fmu_paths[identifier])))
            for identifier in MODULES}


class Slave:
    """One FMI 2.0 or 3.0 co-simulation instance by variable names, logging kept."""

    def __init__(self, fmu, unzipped, version="2.0", name="actuator"):
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.version = version
        self.messages = []
        kind = FMU2Slave if version == "2.0" else FMU3Slave
        self.fmu = kind(guid=md.guid, unzipDirectory=unzipped, instanceName=name,
                        modelIdentifier=md.coSimulation.modelIdentifier)
        if version == "2.0":
            self.logger = FmuLogger()
            self.fmu.instantiate(loggingOn=True, callbacks=self.logger.callbacks)
        else:
            self.fmu.instantiate(loggingOn=True, logMessage=self._log)

    def _log(self, env, status, category, message):
        self.messages.append(message.decode("utf-8", "replace") if message else "")

    def log(self):
        return self.logger.text() if self.version == "2.0" else "\n".join(self.messages)

    def set(self, values):
        refs, numbers = [self.vr[k] for k in values], [float(v) for v in values.values()]
        if self.version == "2.0":
            self.fmu.setReal(refs, numbers)
        else:
            self.fmu.setFloat64(refs, numbers)

    def start(self, values):
        if self.version == "2.0":
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=0.0)
        self.set(values)
        self.fmu.exitInitializationMode()

    def outputs(self):
        refs = [self.vr[n] for n in OUT]
        return self.fmu.getReal(refs) if self.version == "2.0" else self.fmu.getFloat64(refs)

    def steps(self, inputs, dts, t=0.0):
        """Outputs after each step of dts[k] with inputs[k] held; the end time."""
        rows = []
        for values, dt in zip(inputs, dts):
            self.set(values)
            self.fmu.doStep(t, dt)
            t += dt
            rows.append(self.outputs())
        return rows, t

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def run(fmu, unzipped, version, params, inputs, dts):
    """Outputs at the start and after each step (rows), from params and inputs[0]."""
    slave = Slave(fmu, unzipped, version)
    slave.start({**params, **inputs[0]})
    rows = [slave.outputs()] + slave.steps(inputs, dts)[0]
    slave.free()
    return rows


def trajectories(native, python, identifier, params, inputs, dts):
    """Python FMU, native FMI 2.0 and native FMI 3.0 outputs (arrays, one row a step)."""
    a = np.array(run(*python[identifier], "2.0", params, inputs, dts))
    b = np.array(run(*native[identifier, "2.0"], "2.0", params, inputs, dts))
    c = np.array(run(*native[identifier, "3.0"], "3.0", params, inputs, dts))
    return a, b, c


def differences(a, b):
    """output -> (max abs difference, max of it relative to the output's peak, max per
    sample relative difference)."""
    d = np.abs(a - b)
    peak = np.abs(a).max(axis=0)
    scale = np.maximum(np.abs(a), np.abs(b))
    per_sample = np.divide(d, scale, out=np.zeros_like(d), where=scale > 0)
    return {name: (d[:, k].max(), d[:, k].max() / peak[k] if peak[k] > 0 else d[:, k].max(),
                   per_sample[:, k].max()) for k, name in enumerate(OUT)}


def text(diff):
    return "; ".join(f"{n}: abs {v[0]:.2e}, of peak {v[1]:.2e}, per sample {v[2]:.2e}"
                     for n, v in diff.items())


def check(a, b, c, peak_rel=5e-12, absolute=1e-9, per_sample=None):
    """Native against Python within the tolerances; FMI 3.0 is FMI 2.0 bit for bit."""
    assert np.array_equal(b, c), "native FMI 3.0 differs from native FMI 2.0"
    diff = differences(a, b)
    for name, (d_abs, d_peak, d_sample) in diff.items():
        assert d_abs <= absolute and d_peak <= peak_rel, f"{name}: {text(diff)}"
        if per_sample is not None:
            limit = per_sample.get(name, per_sample["*"]) if isinstance(per_sample, dict) \
                else per_sample
            assert d_sample <= limit, f"{name}: {text(diff)}"
    return diff


def held(command, n, dt, omega=0.0, q0=0.0):
    """Inputs of n steps: command(k) (or a constant), the joint moving at omega."""
    return ([{"command": command(k) if callable(command) else command, "omega": omega,
              "q": q0 + omega * k * dt} for k in range(n)], [dt] * n)


def closed_loop(seconds=3.0, dt=1e-3, seed=1, voltage=True):
    """Inputs of a closed-loop-like run: a PD-like command on a joint that tracks a
    reference with lag (its motion imposed on the actuator), with noise."""
    rng = np.random.default_rng(seed)
    q = w = 0.0
    inputs = []
    for k in range(int(round(seconds / dt))):
        t = k * dt
        ref = 0.5 * math.sin(2 * math.pi * 0.5 * t) + (0.3 if t > 1.5 else 0.0)
        gain = (40.0, 6.0) if voltage else (400.0, 30.0)
        inputs.append({"command": gain[0] * (ref - q) - gain[1] * w
                       + 2.0 * rng.standard_normal(), "omega": w, "q": q})
        w += (60.0 * (ref - q) - 8.0 * w) * dt
        q += w * dt
    return inputs, [dt] * len(inputs)


# -- IdealActuator -------------------------------------------------------------------------

def test_ideal_actuator_is_the_python_bit_for_bit(native, python):
    inputs, dts = held(lambda k: 150.0 * math.sin(0.05 * k), 300, 1e-3)
    for k, row in enumerate(inputs):
        row["omega"] = math.cos(0.03 * k)
    a, b, c = trajectories(native, python, "IdealActuator", {"tau_max": 80.0}, inputs, dts)
    assert np.abs(a[:, 0]).max() == 80.0 and (a[:, 3] < 0).any()  # saturated, both signs
    assert np.array_equal(a, b) and np.array_equal(b, c), text(differences(a, b))


# -- TorqueLoopActuator --------------------------------------------------------------------

def torque_loop_regimes(params, inputs, dts):
    """Which saturations the Python core goes through on these inputs."""
    core = TorqueLoopActuator.from_values({**{p.name: p.default
                                              for p in TorqueLoopActuator.parameters},
                                           **params})
    seen = set()
    for values, dt in zip(inputs, dts):
        core.step(0.0, dt, values["command"], values["omega"], values["q"])
        if abs(values["command"]) > core.tau_max:
            seen.add("command")
        a00, a01, a10, a11, b0, b1, c0, c1 = core._matrices(dt)
        if abs(c0 * core.x[0] + c1 * core.x[1]) > core.tau_max:
            seen.add("delivered")
    return seen


def test_torque_loop_default_experiment(native, python):
    """The FMU's default experiment (50 N.m at 0.5 rad/s, 1 ms steps, 0.1 s)."""
    inputs, dts = held(50.0, 100, 1e-3, omega=0.5)
    check(*trajectories(native, python, "TorqueLoopActuator", {}, inputs, dts),
          peak_rel=1e-12, per_sample=1e-12)


@pytest.mark.parametrize("case", ["command saturation", "delivered saturation",
                                  "varying steps", "closed loop 3 s"])
def test_torque_loop_regimes(native, python, case):
    rng = np.random.default_rng(0)
    if case == "command saturation":
        params, expected = {}, {"command"}
        inputs, dts = held(lambda k: 300.0 * (-1) ** (k // 40), 200, 1e-3, omega=0.5)
    elif case == "delivered saturation":
        # Underdamped: the delivered torque overshoots the limit the command stays below.
        params, expected = {"damping_ratio": 0.2, "tau_max": 60.0}, {"delivered"}
        inputs, dts = held(lambda k: 59.0 * (-1) ** (k // 60), 300, 1e-3, omega=-1.0)
    elif case == "varying steps":
        # Step lengths a host varies every step, incl. one round(dt, 12) merges with 1 ms.
        params, expected = {}, {"command", "delivered"}
        dts = list(rng.choice([1e-3, 5e-4, 2e-3, 1e-4, 1e-3 * (1 + 1e-15), 3.3e-3, 1e-2],
                              size=400))
        inputs = [{"command": 120.0 * math.sin(0.05 * k), "omega": math.cos(0.01 * k),
                   "q": 0.0} for k in range(400)]
    else:
        params, expected = {"tau_max": 50.0}, {"command"}
        inputs, dts = closed_loop(voltage=False)
    assert expected <= torque_loop_regimes(params, inputs, dts)
    check(*trajectories(native, python, "TorqueLoopActuator", params, inputs, dts))


# -- DCMotor -------------------------------------------------------------------------------

def dc_motor_regimes(params, inputs, dts):
    """Which laws and branches the Python core goes through on these inputs."""
    values = {**{p.name: p.default for p in DCMotor.parameters}, **params}
    core = DCMotor.from_values(values)
    m = core.motor
    core.initialize(inputs[0]["command"], inputs[0]["omega"], inputs[0]["q"])
    seen = set()
    for k, (row, dt) in enumerate(zip(inputs, dts)):
        before = core.omega_r
        core.step(0.0, dt, row["command"], row["omega"], row["q"])
        if abs(abs(core.i) - m.current_max) <= 1e-9:
            seen.add("current limit")
        if abs(row["command"]) > m.voltage_max:
            seen.add("voltage saturation")
        if before == 0.0 and core.omega_r == 0.0:
            seen.add("stuck")
        if before == 0.0 and core.omega_r != 0.0:
            seen.add("breakaway")
        if before != 0.0 and core.omega_r == 0.0:
            seen.add("stop at zero")
        deflection = core.theta - (row["q"] + row["omega"] * dt)
        if m.backlash > 0.0:
            seen.add("gap" if abs(deflection) <= 0.5 * m.backlash
                     else "contact +" if deflection > 0 else "contact -")
        if core.power < 0.0:
            seen.add("regenerating")
    return seen


DC_CASES = {
    "current limit": ({"friction_coulomb": 0.0}, held(48.0, 400, 5e-4),
                      {"current limit"}),
    "voltage saturation": ({}, held(200.0, 400, 5e-4, omega=1.0),
                           {"voltage saturation", "current limit"}),
    "stuck and breakaway": ({}, held(lambda k: (0.1, 0.5, -0.05, -48.0)[k // 100], 400,
                                     5e-4), {"stuck", "breakaway", "current limit"}),
    "backlash both ways": ({"backlash": 2e-3},
                           held(lambda k: 6.0 * math.sin(0.02 * k), 1000, 5e-4, omega=0.05),
                           {"gap", "contact +", "contact -", "stop at zero"}),
    "stop at zero": ({"friction_coulomb": 2.0},
                     held(lambda k: 8.0 * (-1) ** (k // 100), 600, 5e-4),
                     {"stop at zero", "stuck", "breakaway"}),
    "regenerating": ({}, held(10.0, 400, 5e-4, omega=1.2), {"regenerating"}),
    "regenerating at the limit": ({}, held(10.0, 400, 5e-4, omega=5.0),
                                  {"regenerating", "current limit"}),
}


def test_dc_motor_default_experiment(native, python):
    """The FMU's default experiment (12 V, joint held, 0.5 ms steps, 0.1 s): the rotor
    sticks, breaks away, stops and sticks again. Per sample, tau differs by up to 1.4e-12
    relative on its first steps (the deflection rows of Ad, module docstring)."""
    inputs, dts = held(12.0, 200, 5e-4)
    assert {"stuck", "breakaway", "stop at zero"} <= dc_motor_regimes({}, inputs, dts)
    check(*trajectories(native, python, "DCMotor", {}, inputs, dts),
          peak_rel=1e-12, per_sample={"tau": 3e-12, "*": 1e-12})


@pytest.mark.parametrize("case", list(DC_CASES))
def test_dc_motor_regimes(native, python, case):
    params, (inputs, dts), expected = DC_CASES[case]
    assert expected <= dc_motor_regimes(params, inputs, dts)
    check(*trajectories(native, python, "DCMotor", params, inputs, dts))


@pytest.mark.parametrize("backlash", [0.0, 1e-3])
def test_dc_motor_closed_loop_3_s(native, python, backlash):
    inputs, dts = closed_loop()
    params = {"backlash": backlash}
    expected = {"current limit", "stop at zero", "breakaway"} | (
        {"gap", "contact +", "contact -"} if backlash else set())
    assert expected <= dc_motor_regimes(params, inputs, dts)
    check(*trajectories(native, python, "DCMotor", params, inputs, dts))


def test_dc_motor_varying_steps(native, python):
    """Step lengths varying every step: 1, 2 or 6 substeps of changing length, and a
    length round(dt, 12) merges with 1 ms (both keep the first one's discretisation)."""
    inputs, _ = closed_loop(seconds=1.0)
    rng = np.random.default_rng(2)
    dts = list(rng.choice([1e-3, 7e-4, 2.5e-4, 1e-3 * (1 + 1e-15), 3e-3, 1e-4],
                          size=len(inputs)))
    check(*trajectories(native, python, "DCMotor", {"backlash": 5e-4}, inputs, dts))


# -- FMU states ----------------------------------------------------------------------------

@pytest.mark.parametrize("identifier", list(MODULES))
@pytest.mark.parametrize("version", VERSIONS)
def test_fmu_state_round_trips(native, identifier, version):
    """Get, set and serialize: a restored state (in the same or a fresh instance)
    continues bit for bit, also when the continuation's step length differs from the one
    before the save (a new discretisation) and comes back to it."""
    fmu, unzipped = native[identifier, version]
    params = {"backlash": 1e-3} if identifier == "DCMotor" else {}
    inputs, dts = closed_loop(seconds=0.2, voltage=identifier == "DCMotor")
    slave = Slave(fmu, unzipped, version)
    slave.start({**params, **inputs[0]})
    _, t = slave.steps(inputs[:100], dts[:100])
    get = slave.fmu.getFMUState if version == "3.0" else slave.fmu.getFMUstate
    put = slave.fmu.setFMUState if version == "3.0" else slave.fmu.setFMUstate
    serialize = slave.fmu.serializeFMUState if version == "3.0" \
        else slave.fmu.serializeFMUstate
    state = get()
    serialized = serialize(state)
    later_dts = [7e-4] * 30 + [1e-3] * 30
    first, _ = slave.steps(inputs[100:160], later_dts, t)
    put(state)
    again, _ = slave.steps(inputs[100:160], later_dts, t)
    assert again == first
    deserialize = slave.fmu.deserializeFMUState if version == "3.0" \
        else slave.fmu.deSerializeFMUstate
    put(deserialize(serialized))
    assert slave.steps(inputs[100:160], later_dts, t)[0] == first
    slave.free()
    fresh = Slave(fmu, unzipped, version, name="fresh")
    fresh.start({**params, **inputs[0]})
    restore = fresh.fmu.setFMUState if version == "3.0" else fresh.fmu.setFMUstate
    restore((fresh.fmu.deserializeFMUState if version == "3.0"
             else fresh.fmu.deSerializeFMUstate)(serialized))
    assert fresh.steps(inputs[100:160], later_dts, t)[0] == first
    fresh.free()


# -- Refusals ------------------------------------------------------------------------------

@pytest.mark.parametrize("version", VERSIONS)
def test_too_many_substeps_is_the_python_refusal(native, version):
    core = DCMotor(max_substep=1e-9)
    core.initialize(1.0, 0.0, 0.0)
    with pytest.raises(ValueError) as error:
        core.step(0.0, 1e-2, 1.0, 0.0, 0.0)
    slave = Slave(*native["DCMotor", version], version, name="bad")
    slave.start({"max_substep": 1e-9, "command": 1.0})
    with pytest.raises(Exception):
        slave.fmu.doStep(0.0, 1e-2)
    assert str(error.value) in slave.log(), slave.log()
    slave.fmu.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_an_overflowing_loop_is_refused(native, version):
    """Python's wn ** 2 raises OverflowError building the core; the native FMU refuses at
    initialisation too, naming the parameter."""
    with pytest.raises(OverflowError):
        TorqueLoopActuator(natural_frequency=1e200)
    slave = Slave(*native["TorqueLoopActuator", version], version, name="bad")
    with pytest.raises(Exception):
        slave.start({"natural_frequency": 1e200})
    assert "natural_frequency = 1e+200 rad/s" in slave.log(), slave.log()
    slave.fmu.freeInstance()


# -- The C cores directly ------------------------------------------------------------------

def shared_library(tmp_path, *sources):
    """plant/native sources compiled as the session's native FMUs are (with the sanitizer
    run's PASSIVE_ARM_NATIVE_CFLAGS)."""
    library = tmp_path / f"lib{sources[0]}.so"
    flags = os.environ.get("PASSIVE_ARM_NATIVE_CFLAGS", "").split()
    subprocess.run(["gcc", "-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared", *flags,
                    "-o", str(library), *(str(NATIVE / f"{s}.c") for s in sources), "-lm"],
                   check=True)
    return ctypes.CDLL(str(library))


def van_loan(motor, in_contact, h):
    """The DC motor's 9 x 9 matrix times h (dc_motor.py's discretize)."""
    a, b = DCMotor(motor).linear_model(in_contact)
    z = np.zeros((9, 9))
    z[0:3, 0:3], z[0:3, 3:6], z[6:9, 0:3] = a, b, np.eye(3)
    return z * h


def zoh_block(loop, dt):
    """The torque loop's [[A, B], [0, 0]] times dt (cont2discrete's zoh)."""
    em = np.zeros((3, 3))
    em[:2, :2], em[:2, 2:] = loop.loop_ss.A, loop.loop_ss.B
    return dt * em


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_c_expm_is_scipys(tmp_path):
    """expm.c picks scipy's degree and scaling everywhere and agrees with scipy.linalg.expm
    to rounding: on the actuators' matrices over their substep and step lengths, and on
    random matrices of orders 1-9 (dense, sparse, triangular) over every degree and
    scalings up to 5 and more."""
    c = shared_library(tmp_path, "expm")
    c.expm_dense.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p]
    c.expm_pade_structure.argtypes = [ctypes.c_int, ctypes.c_void_p,
                                      ctypes.POINTER(ctypes.c_int),
                                      ctypes.POINTER(ctypes.c_int)]

    def expm(a):
        a = np.ascontiguousarray(a, float)
        e = np.zeros_like(a)
        assert c.expm_dense(a.shape[0], a.ctypes.data, e.ctypes.data) == 0
        return e

    def structure(a):
        a = np.ascontiguousarray(a, float)
        m, s = ctypes.c_int(), ctypes.c_int()
        assert c.expm_pade_structure(a.shape[0], a.ctypes.data, ctypes.byref(m),
                                     ctypes.byref(s)) == 0
        return m.value, s.value

    def scipy_structure(a):
        am = np.zeros((5, *a.shape))
        am[0] = a
        return tuple(pick_pade_structure(am))

    def normwise(e, r):
        return np.abs(e - r).max() / np.abs(r).max()

    # The actuators: both contact states, the substep lengths of 0.1 to 3 ms steps; the
    # loop's block over 0.01 to 50 ms. Entries the models use, elementwise: the worst is
    # Bd's V -> deflection entry at 0.1 ms, 9e-9 in a matrix of norm ~30, which scipy
    # itself gets only to 4e-10 of the exact value (mpmath), and expm.c to 6e-10.
    used = [(r, k) for r in (0, 1, 2, 6) for k in range(6)]
    worst = [0.0, 0.0]
    for motor in (RE40_HD160, MotorParameters(backlash=1e-3, gear_damping=0.0)):
        for in_contact in (True, False):
            for h in (5e-4, 4.9e-4, 3.5e-4, 2.5e-4, 1e-3 / 3, 1e-4, 1e-5, 1e-3, 2e-3):
                z = van_loan(motor, in_contact, h)
                e, r = expm(z), scipy.linalg.expm(z)
                assert structure(z) == scipy_structure(z)
                worst[0] = max(worst[0], normwise(e, r))
                worst[1] = max(worst[1], max(abs(e[i] - r[i]) / abs(r[i])
                                             for i in used if r[i] != 0.0))
    assert worst[0] <= 5e-15 and worst[1] <= 2e-9, worst
    loop = TorqueLoopActuator()
    for dt in (1e-5, 1e-4, 5e-4, 1e-3, 2e-3, 3.3e-3, 1e-2, 5e-2):
        z = zoh_block(loop, dt)
        e, r = expm(z), scipy.linalg.expm(z)
        assert structure(z) == scipy_structure(z)
        assert normwise(e, r) <= 5e-15 and np.abs(e[:2] - r[:2]).max() <= 5e-15 * np.abs(
            r[:2]).max(), (dt, e, r)

    rng = np.random.default_rng(3)
    seen = set()
    for _ in range(1500):
        n = int(rng.integers(1, 10))
        a = rng.standard_normal((n, n)) * 10 ** rng.uniform(-4, 1.5) \
            * (rng.random((n, n)) < rng.uniform(0.3, 1.0))
        if n > 1 and rng.random() < 0.3:
            a[rng.integers(n)] *= 5.0
        if not (a - np.diag(np.diag(a))).any():
            continue
        seen.add(structure(a))
        assert structure(a) == scipy_structure(a), a
        bound = 5e-15 * max(1.0, np.abs(a).sum(axis=0).max())
        assert normwise(expm(a), scipy.linalg.expm(a)) <= bound, a
    assert {3, 5, 7, 9, 13} <= {m for m, _ in seen} and max(s for _, s in seen) >= 5

    # Degree 13 without scaling: scipy's U carries an extra A^6 (expm.c reproduces it), so
    # here scipy's e^c is 5e-14 off exp(c), and so is expm.c's.
    a = np.array([[0.0, 1.15739423], [0.0, 2.99081367]])
    r = scipy.linalg.expm(a)
    assert structure(a) == scipy_structure(a) == (13, 0)
    assert abs(r[1, 1] / math.exp(a[1, 1]) - 1.0) > 2e-14
    assert abs(expm(a)[1, 1] / r[1, 1] - 1.0) <= 1e-15 and normwise(expm(a), r) <= 1e-15


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_c_motor_constants_are_the_pythons(tmp_path):
    c = shared_library(tmp_path, "motor")
    names = [f.name for f in MotorParameters.__dataclass_fields__.values()]

    class Motor(ctypes.Structure):  # MotorParameters of motor.h
        _fields_ = [(name, ctypes.c_double) for name in names]

    functions = {"torque_per_ampere": (), "back_emf_per_joint_speed": (),
                 "reflected_inertia": (), "electrical_time_constant": (),
                 "gear_natural_frequency": (), "stall_torque": (ctypes.c_double,),
                 "no_load_speed": (ctypes.c_double,)}
    for name, extra in functions.items():
        f = getattr(c, f"motor_{name}")
        f.argtypes, f.restype = [ctypes.POINTER(Motor), *extra], ctypes.c_double
    defaults = Motor()
    c.motor_defaults(ctypes.byref(defaults))
    assert {n: getattr(defaults, n) for n in names} == RE40_HD160.as_dict()
    rng = np.random.default_rng(4)
    for _ in range(200):
        values = {n: float(v) * float(rng.uniform(0.2, 5.0))
                  for n, v in RE40_HD160.as_dict().items()}
        values["gear_efficiency"] = float(rng.uniform(0.1, 1.0))
        python = MotorParameters(**values)
        motor = Motor(**values)
        for name, extra in functions.items():
            args = [float(rng.uniform(-60.0, 60.0))] if extra else []
            expected = getattr(python, name)
            expected = expected(*args) if callable(expected) else expected
            assert getattr(c, f"motor_{name}")(ctypes.byref(motor), *args) == expected, name
