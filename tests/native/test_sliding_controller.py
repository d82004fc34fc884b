"""The native (C) SlidingController FMU against the Python one: the same outputs, bit for
bit, for every law (CSMC, boundary layer, AFSC with and without its switching gain), every
mode (joint 3, 2, 1 tracking and the point-to-point supervisor through its three phases and
brake changes), torque and voltage output, measurements passing through the singular
coupling of joint 3 (torque held, adaptation frozen), saturated torque and voltage, a
sliding variable far outside every fuzzy set, varying step sizes (the current loop
redesigned), start times other than 0; FMI 2.0 and 3.0; FMU states (get/set/serialize,
into another instance); the refusals' texts.

The C core is controller/native/digital.c (twin of controller/digital.py) over fuzzy.c,
sliding.c, supervisor.c, reference.c, nominal.c and current_loop.c; the glue is
fmus/native/models/sliding_controller.c (twin of fmus/models/sliding_controller.py)."""

import math
import os
import random

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from passive_arm.controller.digital import SlidingController as Core
from passive_arm.fmus.build import MODELS_DIR, ModelSource
from passive_arm.fmus.native_build import build_native_fmu
from passive_arm.plant.arm import ArmParameters
from passive_arm.plant.simulator import PassiveArmSimulator

REAL_OUTPUTS = ["tau1_cmd", "brake2_cmd", "brake3_cmd", "S", "e", "q_ref", "d_hat",
                "theta_1", "theta_2", "theta_3", "theta_4", "theta_5", "voltage_cmd"]
OUT_NAMES = [*REAL_OUTPUTS, "singular"]
COLUMN = {name: i for i, name in enumerate(OUT_NAMES)}
INPUTS = ["q1", "q2", "q3", "qd1", "qd2", "qd3", "current"]
INTEGER_PARAMETERS = {"law", "mode", "output_mode"}
DT = 1e-3
ARM = ArmParameters()
# m31 = 0 at q2 = 0 (the paper arm's singular q3 = 115.28 deg).
Q3_SINGULAR = math.acos(-ARM.l3 / (ARM.l1 + ARM.l2))
CSMC, BOUNDARY_LAYER, AFSC = 0, 1, 2
SUPERVISOR = 0
TORQUE, VOLTAGE = 0, 1


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    """FMI version -> (native FMU, its unzipped folder), built with the session's extra
    flags (the sanitizers in tests/native/test_sanitizers.py's run)."""
    model = ModelSource(MODELS_DIR / "sliding_controller.py")
    flags = tuple(os.environ.get("PASSIVE_ARM_NATIVE_CFLAGS", "").split())
    fmus = {}
    for version in ("2.0", "3.0"):
        folder = tmp_path_factory.mktemp(f"native{version[0]}")
        fmu = build_native_fmu(model, folder, version, extra_cflags=flags)
        fmus[version] = (fmu, extract(str(fmu)))
    return fmus


@pytest.fixture(scope="module")
def python_fmu(fmu_paths):
    fmu = fmu_paths["SlidingController"]
    return fmu, extract(str(fmu))


class Slave:
    """One FMU instance (FMI 2.0 or 3.0) through fmpy's raw calls, values by name, the
    log kept."""

    def __init__(self, fmu, unzipped, version="2.0", name="ctrl"):
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.version = version
        self.messages = []
        self.real_vrs = [self.vr[n] for n in REAL_OUTPUTS]
        self.singular_vr = [self.vr["singular"]]
        self.input_vrs = [self.vr[n] for n in INPUTS]
        cls = FMU3Slave if version == "3.0" else FMU2Slave
        self.slave = cls(guid=md.guid, unzipDirectory=unzipped,
                         modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        if version == "3.0":
            self.slave.instantiate(loggingOn=True, logMessage=self._log3)
        else:
            from passive_arm.engine.fmi import FmuLogger

            self.logger = FmuLogger()
            self.slave.instantiate(loggingOn=True, callbacks=self.logger.callbacks)

    def _log3(self, env, status, category, message):
        self.messages.append(message.decode("utf-8", "replace") if message else "")

    def log(self):
        return "\n".join(self.messages) if self.version == "3.0" else self.logger.text()

    def start(self, parameters, inputs, start_time=0.0):
        reals = {k: v for k, v in {**parameters, **inputs}.items()
                 if k not in INTEGER_PARAMETERS}
        integers = {k: v for k, v in parameters.items() if k in INTEGER_PARAMETERS}
        s = self.slave
        if self.version == "3.0":
            s.enterInitializationMode(startTime=start_time)
            s.setFloat64([self.vr[n] for n in reals], list(reals.values()))
            if integers:
                s.setInt32([self.vr[n] for n in integers], list(integers.values()))
        else:
            s.setupExperiment(startTime=start_time)
            s.enterInitializationMode()
            s.setReal([self.vr[n] for n in reals], list(reals.values()))
            if integers:
                s.setInteger([self.vr[n] for n in integers], list(integers.values()))
        s.exitInitializationMode()

    def set_inputs(self, values):
        if self.version == "3.0":
            self.slave.setFloat64(self.input_vrs, values)
        else:
            self.slave.setReal(self.input_vrs, values)

    def step(self, t, dt):
        self.slave.doStep(t, dt)

    def outputs(self):
        if self.version == "3.0":
            return (self.slave.getFloat64(self.real_vrs)
                    + [float(v) for v in self.slave.getInt32(self.singular_vr)])
        return self.slave.getReal(self.real_vrs) + [float(v) for v in
                                                    self.slave.getInteger(self.singular_vr)]

    def get_state(self):
        if self.version == "3.0":
            return self.slave.getFMUState()
        return self.slave.getFMUstate()

    def set_state(self, state):
        if self.version == "3.0":
            self.slave.setFMUState(state)
        else:
            self.slave.setFMUstate(state)

    def serialize(self, state):
        return (self.slave.serializeFMUState(state) if self.version == "3.0"
                else self.slave.serializeFMUstate(state))

    def deserialize(self, data):
        return (self.slave.deserializeFMUState(data) if self.version == "3.0"
                else self.slave.deSerializeFMUstate(data))

    def free(self):
        self.slave.terminate()
        self.slave.freeInstance()


def measurement_sequence(seed, n, dts, q3_center=1.0, q3_swing=None, scale=1.0,
                         start_time=0.0):
    """Times, steps and inputs of n steps: smooth pseudo-random angles (sums of three
    sinusoids of random amplitude, frequency and phase per joint) with their exact
    derivatives as speeds, and a motor current of the same kind. ``q3_swing`` (amplitude,
    angular frequency) replaces joint 3's sum by one slow sinusoid around ``q3_center``;
    ``scale`` multiplies every amplitude."""
    rng = random.Random(seed)
    terms = [[(scale * rng.uniform(0.05, 0.5), rng.uniform(0.3, 4.0), rng.uniform(0.0, 6.3))
              for _ in range(3)] for _ in range(4)]
    if q3_swing is not None:
        terms[2] = [(q3_swing[0], q3_swing[1], rng.uniform(0.0, 6.3))]
    centers = (0.0, 0.0, q3_center)
    times, steps, rows = [], [], []
    t = start_time
    for k in range(n + 1):
        h = dts[k % len(dts)]
        row = [centers[j] + sum(a * math.sin(w * t + p) for a, w, p in terms[j])
               for j in range(3)]
        row += [sum(a * w * math.cos(w * t + p) for a, w, p in terms[j]) for j in range(3)]
        row.append(10.0 * sum(a * math.sin(w * t + p) for a, w, p in terms[3]))
        times.append(t)
        steps.append(h)
        rows.append(row)
        t += h
    return times, steps, rows


def drive(slave, parameters, times, steps, rows):
    """Outputs after initialisation on rows[0] and after each step k on rows[k] (open
    loop: the controller alone, inputs set each step)."""
    slave.start(parameters, dict(zip(INPUTS, rows[0])), times[0])
    out = [slave.outputs()]
    for k in range(len(rows) - 1):
        slave.set_inputs(rows[k])
        slave.step(times[k], steps[k])
        out.append(slave.outputs())
    return np.array(out)


def run_both(native_fmu, python_fmu, parameters, sequence, version="2.0"):
    results = []
    for (fmu, unzipped), v in ((python_fmu, "2.0"), (native_fmu, version)):
        slave = Slave(fmu, unzipped, v)
        results.append(drive(slave, parameters, *sequence))
        slave.free()
    return results


def differences(python, native):
    """Largest absolute and relative difference per output that differs at all."""
    difference = np.abs(python - native)
    scale = np.maximum(np.abs(python), 1e-300)
    return {name: (float(difference[:, i].max()),
                   float((difference[:, i] / scale[:, i]).max()))
            for i, name in enumerate(OUT_NAMES) if difference[:, i].max() > 0.0}


def assert_same(python, native, what):
    """Bit-identical outputs; the message gives the largest difference per output."""
    assert python.shape == native.shape
    if np.array_equal(python, native):
        return
    row = int(np.argwhere(np.abs(python - native) > 0.0)[0][0])
    pytest.fail(f"{what}: native differs from Python from sample {row} on; largest "
                f"(absolute, relative) differences: {differences(python, native)}")


def count(rows, name, predicate=bool):
    return int(sum(1 for value in rows[:, COLUMN[name]] if predicate(value)))


# -- open loop: every law x mode x output --------------------------------------------------

LAWS = [(CSMC, {}), (BOUNDARY_LAYER, {}), (AFSC, {"gamma": 3.0}),
        (AFSC, {"gamma": 3.0, "k_robust": 0.4})]


@pytest.mark.parametrize("output_mode", [TORQUE, VOLTAGE])
@pytest.mark.parametrize("mode", [3, 2, 1, SUPERVISOR])
@pytest.mark.parametrize("law, extra", LAWS, ids=["csmc", "boundary_layer", "afsc",
                                                  "afsc_k_robust"])
def test_every_law_mode_and_output_equals_python(native, python_fmu, law, extra, mode,
                                                 output_mode):
    # tau_max low enough that the torque saturates part of the time.
    tau_max = 4.0 if mode == 2 else 8.0
    parameters = {"law": law, "mode": mode, "output_mode": output_mode, "tau_max": tau_max,
                  **extra}
    sequence = measurement_sequence(seed=17 * law + mode, n=1500, dts=[DT])
    python, native_rows = run_both(native["2.0"], python_fmu, parameters, sequence)
    assert_same(python, native_rows, f"law {law} {extra} mode {mode} output {output_mode}")
    saturated = count(python, "tau1_cmd", lambda v: abs(v) == tau_max)
    assert 0 < saturated < len(python) - 1, "the run must mix saturated and free samples"
    if output_mode == VOLTAGE:
        assert count(python, "voltage_cmd") > 0
    else:
        assert count(python, "voltage_cmd") == 0
    if law == AFSC:
        assert np.ptp(python[:, COLUMN["theta_3"]]) > 0.0  # θ adapted


@pytest.mark.parametrize("law", [CSMC, BOUNDARY_LAYER, AFSC])
@pytest.mark.parametrize("output_mode", [TORQUE, VOLTAGE])
def test_singular_coupling_holds_the_torque_and_freezes_theta(native, python_fmu, law,
                                                              output_mode):
    # q2 near 0 and q3 swinging slowly through the singular angle: samples land inside
    # |m31| < min_coupling on every crossing.
    sequence = measurement_sequence(seed=5, n=3000, dts=[DT], q3_center=Q3_SINGULAR,
                                    q3_swing=(0.04, 3.0), scale=0.2)
    parameters = {"law": law, "mode": 3, "output_mode": output_mode, "gamma": 5.0,
                  "k_robust": 0.2, "tau_max": 20.0}
    python, native_rows = run_both(native["2.0"], python_fmu, parameters, sequence)
    assert_same(python, native_rows, f"singular crossing, law {law}")
    singular = python[:, COLUMN["singular"]] == 1.0
    assert 10 <= singular.sum() < len(python) // 2
    entered = [k for k in range(1, len(python)) if singular[k] and not singular[k - 1]]
    assert len(entered) >= 2
    for k in entered:  # the torque of the last regular sample is held
        assert python[k, COLUMN["tau1_cmd"]] == python[k - 1, COLUMN["tau1_cmd"]]


@pytest.mark.parametrize("sets", [{}, {"mf_center_4": 1.4}],
                         ids=["default_sets", "close_outer_sets"])
def test_fuzzy_regressor_far_outside_every_set(native, python_fmu, sets):
    # Speeds of tens of rad/s: S far beyond the outer sets. Beyond |S| ~ 12.9 the
    # memberships sum below 1e-200 and the regressor is taken relative to the strongest
    # set; beyond ~16.3 they all underflow to 0. With the two outer sets close, both keep
    # weights of order 1 there, so d_hat and θ show how phi was computed.
    sequence = measurement_sequence(seed=9, n=1000, dts=[DT], scale=12.0)
    parameters = {"law": AFSC, "mode": 3, "gamma": 1.0, "tau_max": 1e6, **sets}
    python, native_rows = run_both(native["2.0"], python_fmu, parameters, sequence)
    assert_same(python, native_rows, f"far outside the fuzzy sets {sets}")
    s = np.abs(python[:, COLUMN["S"]])
    assert ((s > 13.0) & (s < 15.0)).sum() > 20 and (s > 17.0).sum() > 100
    assert (s < 10.0).sum() > 100


def test_varying_steps_redesign_the_current_loop(native, python_fmu):
    # Periods that change (redesign) and periods within rel_tol 1e-9 of the last design
    # (no redesign), in voltage output, from a start time other than 0.
    # (Blocks of steps: every redesign costs the Python a python-control design.)
    # 1e-3 (1 - 5e-10) keeps the design for 1e-3, 1e-3 (1 + 2e-9) does not.
    periods = [1e-3, 1e-3 * (1 + 1e-12), 1e-3 * (1 - 5e-10), 1e-3 * (1 + 2e-9), 2e-3, 5e-4,
               5e-4 + 1e-15, 3e-3]
    dts = [h for h in periods for _ in range(40)]
    sequence = measurement_sequence(seed=3, n=2 * len(dts), dts=dts, start_time=0.37)
    for law in (BOUNDARY_LAYER, AFSC):
        parameters = {"law": law, "mode": 3, "output_mode": VOLTAGE, "tau_max": 8.0}
        python, native_rows = run_both(native["2.0"], python_fmu, parameters, sequence)
        assert_same(python, native_rows, f"varying steps, law {law}")


def test_fmi3_equals_python(native, python_fmu):
    dts = [h for h in (1e-3, 2e-3, 5e-4) for _ in range(100)]
    for parameters, sequence in [
            ({"law": AFSC, "mode": 3, "output_mode": VOLTAGE, "gamma": 3.0},
             measurement_sequence(seed=1, n=1500, dts=dts, start_time=1.5)),
            ({"law": CSMC, "mode": SUPERVISOR, "tau_max": 8.0},
             measurement_sequence(seed=2, n=1500, dts=[DT])),
            ({"law": BOUNDARY_LAYER, "mode": 3},
             measurement_sequence(seed=5, n=1500, dts=[DT], q3_center=Q3_SINGULAR,
                                  q3_swing=(0.04, 3.0), scale=0.2))]:
        python, native_rows = run_both(native["3.0"], python_fmu, parameters, sequence,
                                       version="3.0")
        assert_same(python, native_rows, f"FMI 3.0 {parameters}")


# -- the outputs at initialisation (preview) ----------------------------------------------

@pytest.mark.parametrize("parameters, inputs, start_time", [
    ({"law": AFSC, "mode": 3}, {}, 0.0),
    ({"law": AFSC, "mode": SUPERVISOR, "target_q3": 0.4}, {"q3": 1.2}, 0.0),
    ({"law": AFSC, "mode": 3, "output_mode": VOLTAGE}, {"qd1": 0.3, "current": 2.0}, 0.25),
    ({"law": BOUNDARY_LAYER, "mode": 3}, {"q3": Q3_SINGULAR}, 0.0),  # singular at start
    ({"law": CSMC, "mode": 1, "output_mode": VOLTAGE}, {"qd1": 100.0}, 2.0),  # V saturated
])
def test_outputs_at_initialisation_equal_python(native, python_fmu, parameters, inputs,
                                                start_time):
    rows = []
    for (fmu, unzipped), version in ((python_fmu, "2.0"), (native["2.0"], "2.0"),
                                     (native["3.0"], "3.0")):
        slave = Slave(fmu, unzipped, version)
        slave.start(parameters, inputs, start_time)
        rows.append(slave.outputs())
        slave.free()
    assert rows[1] == rows[0] and rows[2] == rows[0], rows


# -- closed loops --------------------------------------------------------------------------

class Follower:
    """An ideal follower plant for the controller: the controlled joint goes to the
    reference the last sample gave (plus a decaying wobble), joint 1 drifts while a
    passive link is controlled, the braked joints stay (the supervisor's three phases
    complete in ~10 s)."""

    def __init__(self):
        self.q, self.qd, self.t = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.0

    def copy(self):
        other = Follower()
        other.q, other.qd, other.t = list(self.q), list(self.qd), self.t
        return other

    def inputs(self):
        return self.q + self.qd + [0.5 * math.sin(7.0 * self.t)]

    def start(self, slave, parameters):
        slave.start(parameters, dict(zip(INPUTS, self.inputs())))

    def run(self, slave, n, dts=(DT,)):
        """The outputs of n samples, step k of dts[k % len(dts)]."""
        rows = []
        for k in range(n):
            dt = dts[k % len(dts)]
            slave.set_inputs(self.inputs())
            slave.step(self.t, dt)
            out = slave.outputs()
            rows.append(out)
            brake2, brake3 = out[COLUMN["brake2_cmd"]], out[COLUMN["brake3_cmd"]]
            joint = 3 if brake3 == 0.0 else 2 if brake2 == 0.0 else 1
            new = list(self.q)
            new[joint - 1] = (out[COLUMN["q_ref"]]
                              + 0.003 * math.sin(9.0 * self.t) * math.exp(-0.5 * self.t))
            if joint != 1:
                new[0] = self.q[0] + dt * 0.05 * math.sin(self.t)
            self.qd = [(a - b) / dt for a, b in zip(new, self.q)]
            self.q = new
            self.t += dt
        return np.array(rows)


@pytest.mark.parametrize("law, output_mode, dt", [
    (AFSC, VOLTAGE, DT), (BOUNDARY_LAYER, TORQUE, DT), (CSMC, TORQUE, DT),
    (AFSC, TORQUE, 0.1),  # 0.1 + 0.1 == 0.2: the dwell ends exactly at dwell_time
])
def test_supervisor_sequences_joints_and_brakes_like_python(native, python_fmu, law,
                                                            output_mode, dt):
    parameters = {"law": law, "mode": SUPERVISOR, "output_mode": output_mode,
                  "target_q1": 0.5, "target_q2": -0.5, "target_q3": 2.2, "gamma": 2.0}
    rows = []
    for fmu, unzipped in (python_fmu, native["2.0"]):
        slave = Slave(fmu, unzipped)
        follower = Follower()
        follower.start(slave, parameters)
        rows.append(follower.run(slave, round(10.5 / dt), [dt]))
        slave.free()
    python, native_rows = rows
    assert_same(python, native_rows, f"supervisor closed loop, law {law}")
    brakes = [tuple(r) for r in python[:, [COLUMN["brake2_cmd"], COLUMN["brake3_cmd"]]]]
    sequence = [b for i, b in enumerate(brakes) if i == 0 or b != brakes[i - 1]]
    assert sequence == [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]  # links 3, 2, 1
    if dt == DT:
        assert count(python, "singular") > 0  # the move of q3 to 2.2 rad crosses 115.3 deg
    assert python[-1, COLUMN["q_ref"]] == 0.5  # holding joint 1 at its target


def test_closed_loop_on_the_plant_equals_python(native, python_fmu):
    # The AFSC of the paper on the Python plant core, with its uncertainty: each FMU in
    # its own loop, same trajectories to the last bit.
    parameters = {"law": AFSC, "mode": 3}
    trajectories = []
    for fmu, unzipped in (python_fmu, native["2.0"]):
        slave = Slave(fmu, unzipped)
        plant = PassiveArmSimulator(ARM, internal_step=DT, f_uncertainty=0.9,
                                    b_uncertainty=0.2)
        plant.reset((0.0, 0.0, 1.0))
        slave.start(parameters, dict(zip(INPUTS, [*plant.q, *plant.qd, 0.0])))
        rows = []
        for k in range(3000):
            t = k * DT
            slave.set_inputs([*plant.q, *plant.qd, 0.0])
            slave.step(t, DT)
            out = slave.outputs()
            plant.step(t, DT, out[COLUMN["tau1_cmd"]], out[COLUMN["brake2_cmd"]],
                       out[COLUMN["brake3_cmd"]])
            rows.append(out + [*plant.q, *plant.qd])
        slave.free()
        trajectories.append(np.array(rows))
    python, native_rows = trajectories
    assert np.array_equal(python, native_rows), (
        f"closed loop: largest difference {np.abs(python - native_rows).max()}")
    assert abs(python[-1, COLUMN["e"]]) < 0.1  # it tracks: the loop is the real one


# -- FMU states ----------------------------------------------------------------------------

@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_fmu_state_round_trips_everything_the_python_state_holds(native, python_fmu,
                                                                 version):
    """Saved inside a singular stretch of the supervisor's first phase (AFSC, voltage
    output, the follower plant): the continuation holds the torque of before the save,
    adapts θ, ends the dwell, starts phase 2 (θ reset, brakes switched) and redesigns the
    current loop (other periods). Restored directly, after serialization and into a fresh
    instance (whose own θ, phase, move, dwell, held output and integrator are the initial
    ones), it equals the Python FMU's continuation."""
    parameters = {"law": AFSC, "mode": SUPERVISOR, "output_mode": VOLTAGE, "gamma": 5.0,
                  "target_q1": 0.5, "target_q2": -0.5, "target_q3": 2.2}
    probe = Slave(*python_fmu)
    follower = Follower()
    follower.start(probe, parameters)
    singular = follower.run(probe, 3000)[:, COLUMN["singular"]] == 1.0
    probe.free()
    first_singular = int(np.argmax(singular))
    assert singular[first_singular + 1]
    saved_at = first_singular + 1  # the last sample before the save was singular
    n = 1800
    dts = [h for h in (DT, 2 * DT, DT, 0.5 * DT) for _ in range(300)]

    def run(fmu, unzipped, v):
        slave = Slave(fmu, unzipped, v)
        follower = Follower()
        follower.start(slave, parameters)
        before = follower.run(slave, saved_at)
        return slave, follower, before

    reference, follower, before = run(*python_fmu, "2.0")
    expected = follower.run(reference, n, dts)
    reference.free()
    assert expected[0, COLUMN["singular"]] == 1.0
    assert expected[0, COLUMN["tau1_cmd"]] == before[first_singular - 1, COLUMN["tau1_cmd"]]
    assert count(expected, "singular", lambda v: v == 0.0) > 0
    assert np.ptp(expected[:, COLUMN["theta_5"]]) > 0.0
    brakes = expected[:, COLUMN["brake3_cmd"]]
    assert brakes[0] == 0.0 and brakes[-1] == 1.0  # phase 2 started

    slave, follower, _ = run(*native[version], version)
    state = slave.get_state()
    data = slave.serialize(state)
    assert_same(expected, follower.copy().run(slave, n, dts), "native continuation")
    slave.set_state(state)
    assert_same(expected, follower.copy().run(slave, n, dts), "after set state")
    slave.set_state(slave.deserialize(data))
    assert_same(expected, follower.copy().run(slave, n, dts), "after deserialize")
    slave.free()
    other = Slave(*native[version], version, name="other")
    other.start(parameters, {})
    other.set_state(other.deserialize(data))
    assert_same(expected, follower.copy().run(other, n, dts), "into a fresh instance")
    other.free()


# -- refusals ------------------------------------------------------------------------------

def python_error(parameters, step=None):
    """The text of the ValueError the Python core raises building or stepping."""
    try:
        core = Core.from_parameters(**parameters)
        core.preview(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
        if step is not None:
            core.step(0.0, step, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    except ValueError as error:
        return str(error)
    raise AssertionError("the Python core accepted it")


@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("parameters, dt", [
    ({"law": AFSC, "mf_center_3": -0.75}, None),
    ({"law": AFSC, "mf_center_5": -2.0}, None),
    ({"output_mode": VOLTAGE, "motor_back_emf_constant": 1e300, "motor_gear_ratio": 1e10},
     None),
    ({"output_mode": VOLTAGE}, 0.005),  # bandwidth 2 pi 100 rad/s at the Nyquist frequency
    ({"output_mode": VOLTAGE, "current_loop_bandwidth": 1000.0}, 0.004),
])
def test_refusals_say_what_the_python_says(native, parameters, dt, version):
    expected = python_error(parameters, dt)
    slave = Slave(*native[version], version, name="bad")
    with pytest.raises(Exception):
        slave.start(parameters, {})
        slave.step(0.0, dt)
    assert expected in slave.log(), (expected, slave.log())
    slave.slave.freeInstance()


def test_unordered_centres_are_refused_by_afsc_only(native):
    # Only AFSC builds its fuzzy system (as make_law): the other laws accept them.
    slave = Slave(*native["2.0"])
    slave.start({"law": CSMC, "mf_center_3": -0.75}, {})
    slave.step(0.0, DT)
    slave.free()
