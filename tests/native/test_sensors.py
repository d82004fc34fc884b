"""The native sensor FMUs equal the Python ones bit for bit: the encoder in each regime
(filtered and plain speed, noise, delays up to the longest, coarse and fine counts, a host
varying its step), its refusal of an angle beyond the counter, and the paper scenario's
closed loop with the realistic encoder (every recorded signal)."""

import math

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from passive_arm.engine.fmi import FmuLogger
from passive_arm.engine.master import run
from passive_arm.studies.paper import load

INPUTS = ("q1", "q2", "q3", "qd1", "qd2", "qd3")
OUTPUTS = ("q1_meas", "q2_meas", "q3_meas", "qd1_meas", "qd2_meas", "qd3_meas")
STEPS = 400

REGIMES = {
    "filtered": ({"speed_cutoff": 10.0}, {}),
    "plain": ({}, {"speed_estimate": 1}),
    "noise-delay": ({"noise_std": 2e-4, "speed_cutoff": 30.0},
                    {"noise_seed": 11, "delay_samples": 3}),
    "longest-delay-coarse": ({"noise_std": 1e-3},
                             {"delay_samples": 100, "counts_per_rev_1": 1,
                              "counts_per_rev_2": 7, "counts_per_rev_3": 360}),
    "fine-plain-noise": ({"noise_std": 1e-6},
                         {"speed_estimate": 1, "counts_per_rev_1": 2**31 - 1,
                          "counts_per_rev_2": 2**20, "counts_per_rev_3": 2**31 - 1}),
}


class Slave:
    def __init__(self, path, reals=None, integers=None, name="s"):
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.logger = FmuLogger()
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=name)
        self.slave.instantiate(loggingOn=True, callbacks=self.logger.callbacks)
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        if reals:
            self.slave.setReal([self.vr[k] for k in reals], list(reals.values()))
        if integers:
            self.slave.setInteger([self.vr[k] for k in integers], list(integers.values()))
        self.slave.exitInitializationMode()
        self.t = 0.0

    def outputs(self):
        return tuple(self.slave.getReal([self.vr[n] for n in OUTPUTS]))

    def step(self, inputs, dt):
        self.slave.setReal([self.vr[n] for n in INPUTS], list(inputs))
        self.slave.doStep(self.t, dt)
        self.t += dt
        return self.outputs()


def _inputs(k):
    t = k * 1e-3
    return (0.4 * math.sin(3 * t) - 0.0, -0.3 * t, 1.0 + 0.2 * math.cos(5 * t),
            1.2 * math.cos(3 * t), -0.3, -math.sin(5 * t))


def _steps(k):
    """Mostly 1 ms, a few 2 and 0.5 ms: the difference's period follows the host."""
    return (2e-3, 1e-3, 5e-4, 1e-3, 1e-3)[k % 5] if k % 7 == 3 else 1e-3


def _trajectory(path, reals, integers):
    slave = Slave(path, reals, integers)
    rows = [slave.outputs()] + [slave.step(_inputs(k), _steps(k)) for k in range(STEPS)]
    slave.slave.terminate()
    slave.slave.freeInstance()
    return np.array(rows)


@pytest.mark.parametrize("regime", sorted(REGIMES))
def test_the_encoder_equals_the_python_fmu_bit_for_bit(native_fmu_paths, fmu_paths, regime):
    reals, integers = REGIMES[regime]
    python = _trajectory(fmu_paths["EncoderSensor"], reals, integers)
    native = _trajectory(native_fmu_paths["2.0"]["EncoderSensor"], reals, integers)
    worst = np.max(np.abs(native - python), axis=0)
    assert np.array_equal(native, python), dict(zip(OUTPUTS, worst))
    assert len({tuple(r) for r in python}) > 50, "the outputs hardly move"


def test_the_ideal_sensor_equals_the_python_fmu(native_fmu_paths, fmu_paths):
    python = _trajectory(fmu_paths["IdealSensor"], {}, {})
    native = _trajectory(native_fmu_paths["2.0"]["IdealSensor"], {}, {})
    assert np.array_equal(native, python)
    assert np.array_equal(native[1:], [_inputs(k) for k in range(STEPS)])


def test_an_angle_beyond_the_counter_is_refused_with_the_python_text(native_fmu_paths,
                                                                     fmu_paths):
    texts = []
    for path in (fmu_paths["EncoderSensor"], native_fmu_paths["2.0"]["EncoderSensor"]):
        slave = Slave(path, {}, {"counts_per_rev_2": 2**31 - 1})
        with pytest.raises(FMICallException):
            slave.step((0.0, 5e7, 0.0, 0.0, 0.0, 0.0), 1e-3)
        texts.append(slave.logger.text())
        slave.slave.freeInstance()
    wanted = ("EncoderSensor: input q2 = 50000000 rad is 17089131881453042 counts of joint "
              "2's encoder, beyond the 9007199254740992 a reading can hold")
    assert all(wanted in text for text in texts), texts


@pytest.mark.parametrize("overrides", [
    ["sensor=encoder_realistic"],
    ["sensor=encoder", "sensor.speed_estimate=1", "sensor.noise_std=3e-4",
     "sensor.delay_samples=2", "components.sensor.step_multiple=2"],
], ids=["realistic", "plain-noise-delay2-500Hz"])
def test_the_closed_loop_with_an_encoder_equals_the_python_fmus(fmu_dir, native_fmu_paths,
                                                                 overrides):
    python = run(load("paper_csmc", overrides, stop_time=3.0), fmu_dir)
    native = run(load("paper_csmc", [*overrides, "implementation=native"], stop_time=3.0),
                 fmu_dir)
    assert python.status == native.status == "ok", (python.error, native.error)
    worst = {name: float(np.max(np.abs(np.asarray(native.signals[name]) - values)))
             for name, values in python.signals.items()}
    assert max(worst.values()) == 0.0, sorted(worst.items(), key=lambda kv: -kv[1])[:3]
    assert np.any(np.asarray(python.signals["sensor.q3_meas"])
                  != np.asarray(python.signals["plant.q3"]))


@pytest.mark.parametrize("reals, integers, text", [
    ({}, {"counts_per_rev_1": 0}, "parameter counts_per_rev_1 = 0 is not allowed"),
    ({}, {"delay_samples": -1}, "parameter delay_samples = -1 is not allowed"),
    ({"speed_cutoff": math.nan}, {}, "parameter speed_cutoff = nan is not finite"),
    ({"noise_std": math.nan}, {}, "parameter noise_std = nan is not finite"),
], ids=["0-counts", "negative-delay", "nan-cutoff", "nan-noise"])
def test_bad_parameters_fail_the_native_initialisation_naming_them(native_fmu_paths, reals,
                                                                    integers, text):
    md = read_model_description(str(native_fmu_paths["2.0"]["EncoderSensor"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    logger = FmuLogger()
    slave = FMU2Slave(guid=md.guid,
                      unzipDirectory=extract(str(native_fmu_paths["2.0"]["EncoderSensor"])),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    slave.instantiate(loggingOn=True, callbacks=logger.callbacks)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    if reals:
        slave.setReal([vr[k] for k in reals], list(reals.values()))
    if integers:
        slave.setInteger([vr[k] for k in integers], list(integers.values()))
    with pytest.raises(FMICallException):
        slave.exitInitializationMode()
    assert text in logger.text(), logger.text()
    slave.freeInstance()
