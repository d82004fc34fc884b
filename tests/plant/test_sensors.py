"""Sensor cores: the encoder's readings, delay and speed estimates exact on known ramps, the
filtered difference's gain and phase against python-control and the closed form, the noise
stream, first sample, state, and bad parameters and inputs named."""

import math

import control
import numpy as np
import pytest

from passive_arm.plant.disturbance import RandomTorque
from passive_arm.plant.sensors.encoder import FILTERED, PLAIN, EncoderSensor
from passive_arm.plant.sensors.ideal import IdealSensor

T = 1e-3


def _run(sensor, q, qd=None, dt=T):
    """Feed samples q[k] (k, 3) and return the measured (k, 6)."""
    qd = np.zeros_like(q) if qd is None else qd
    sensor.initialize(q[0], qd[0])
    out = []
    for k in range(len(q)):
        sensor.step(k * dt, dt, tuple(q[k]), tuple(qd[k]))
        out.append(sensor.measured)
    return np.array(out)


def _ramp(counts, per_sample, n, start=0.0):
    """Angles of joints 1..3 at the middle of count n_k = start + per_sample k (so the
    reading is exactly n_k counts), joint 2 going down, joint 3 twice as fast."""
    delta = 2.0 * math.pi / counts
    k = np.arange(n)
    whole = np.stack([start + per_sample * k, -start - per_sample * k - 1,
                      2 * per_sample * k], axis=1)
    return (whole + 0.5) * delta, whole, delta


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_readings_and_plain_speed_are_exact_on_a_ramp_and_delayed_by_whole_samples(delay):
    counts = 4096
    q, whole, delta = _ramp(counts, 3, 50, start=7)
    sensor = EncoderSensor(counts, counts, counts, speed_estimate=PLAIN,
                           delay_samples=delay)
    qd = np.full_like(q, 0.25)
    out = _run(sensor, q, qd)
    readings = whole * delta
    speeds = np.vstack([qd[:1], np.diff(readings, axis=0) / T])
    sample = np.hstack([readings, speeds])
    expected = np.vstack([np.repeat(sample[:1], delay, axis=0), sample[:len(q) - delay]])
    np.testing.assert_array_equal(out, expected)
    # The readings are whole counts: 7, 10, 13, ... on joint 1 (the delay shifts them).
    np.testing.assert_array_equal(np.round(out[delay:, 0] / delta), whole[:len(q) - delay, 0])


def test_readings_floor_a_slow_ramp_to_the_last_edge_passed():
    counts = 1024
    delta = 2.0 * math.pi / counts
    # 0.3 counts a sample, from 0.15 counts (never within 0.05 counts of an edge): the
    # reading moves every third or fourth sample.
    x = 0.15 + 0.3 * np.arange(40)
    q = np.stack([x * delta, -x * delta, x * delta], axis=1)
    out = _run(EncoderSensor(counts, counts, counts), q)
    np.testing.assert_array_equal(out[:, 0], np.floor(x) * delta)
    np.testing.assert_array_equal(out[:, 1], np.floor(-x) * delta)
    error = out[:, 0] - q[:, 0]
    assert np.all((error <= 0.0) & (error > -delta))  # the counter's (-delta, 0]


def test_filtered_speed_is_the_recursion_with_the_stated_coefficients():
    counts = 16384
    q, whole, delta = _ramp(counts, 2, 200)
    sensor = EncoderSensor(counts, counts, counts, speed_estimate=FILTERED,
                           speed_cutoff=25.0)
    out = _run(sensor, q)
    a, b = sensor.filter_coefficients(T)
    assert a == math.exp(-2.0 * math.pi * 25.0 * T) and b == -math.expm1(-2.0 * math.pi * 25e-3)
    readings = whole * delta
    w = np.zeros(3)
    for k in range(1, len(q)):
        w = a * w + b * ((readings[k] - readings[k - 1]) / T)
        np.testing.assert_array_equal(out[k, 3:], w)
    # A ramp of 2 counts a sample: the estimate settles on its slope.
    np.testing.assert_allclose(out[-1, 3], 2 * delta / T, rtol=1e-9)


def test_filter_gain_and_phase_equal_python_controls_discretisation_and_the_closed_form():
    cutoff, f = 10.0, 3.0
    sensor = EncoderSensor(2**31 - 1, 2**31 - 1, 2**31 - 1, speed_cutoff=cutoff)
    a, b = sensor.filter_coefficients(T)
    wc, w = 2 * math.pi * cutoff, 2 * math.pi * f
    # The low pass 2 pi f_c / (s + 2 pi f_c), discretised by python-control (ZOH).
    low_pass = control.c2d(control.tf([wc], [1.0, wc]), T, method="zoh")
    num, den = (np.ravel(v) for v in control.tfdata(low_pass))
    assert den[0] == 1.0 and den[1] == pytest.approx(-a, abs=1e-15)
    assert num[-1] == pytest.approx(b, rel=1e-12)
    # The quotient (m_k - m_(k-1)) / T is held over the interval it measures, so the
    # estimate is that filter advanced by a sample: H(z) = G(z) (z - 1) / T.
    estimate = low_pass * control.tf([1.0, -1.0], [T], T)
    frequency = control.frequency_response(estimate, [w])
    response = complex(np.squeeze(frequency.magnitude * np.exp(1j * frequency.phase)))
    theta = w * T
    gain = 2 * math.sin(theta / 2) / T * b / math.sqrt(1 - 2 * a * math.cos(theta) + a * a)
    phase = math.pi / 2 + theta / 2 - math.atan2(math.sin(theta), math.cos(theta) - a)
    assert abs(response) == pytest.approx(gain, rel=1e-12)
    assert np.angle(response) == pytest.approx(phase, abs=1e-12)
    # The continuous filtered derivative it approximates: w wc / sqrt(w^2 + wc^2),
    # 90 deg - atan(w / wc) (the half samples of the difference and the hold cancel the
    # advance).
    assert gain == pytest.approx(w * wc / math.hypot(w, wc), rel=1e-3)
    assert phase == pytest.approx(math.pi / 2 - math.atan(w / wc), abs=1e-4)
    # The core driven by a sine (2^31 counts: quantisation 3e-9 rad) gives that response.
    n = int(round(40 / f / T))
    t = np.arange(n) * T
    q = np.stack([np.sin(w * t)] * 3, axis=1)
    qd = np.stack([w * np.cos(w * t)] * 3, axis=1)
    speed = _run(sensor, q, qd)[:, 3]
    steady = t >= 10 / f  # ten periods, the filter's transient (16 ms) long gone
    basis = np.stack([np.sin(w * t[steady]), np.cos(w * t[steady])], axis=1)
    (s, c), *_ = np.linalg.lstsq(basis, speed[steady], rcond=None)
    assert math.hypot(s, c) == pytest.approx(gain, rel=1e-5)
    assert math.atan2(c, s) == pytest.approx(phase, abs=1e-5)


def test_noise_is_the_projects_stream_added_before_the_counter_in_joint_order():
    counts, std, seed = 2**20, 1e-4, 7
    delta = 2.0 * math.pi / counts
    q = np.tile([0.3, -0.2, 1.0], (300, 1))
    out = _run(EncoderSensor(counts, counts, counts, noise_std=std, noise_seed=seed), q)
    stream = RandomTorque(std, seed)
    noise = np.array([[stream.draw() for _ in range(3)] for _ in range(len(q))])
    expected = np.floor((q + noise) / delta) * delta
    np.testing.assert_array_equal(out[:, :3], expected)
    assert np.std(out[:, 0] - q[0, 0]) == pytest.approx(std, rel=0.15)
    # No noise: no draw, and the reading does not move.
    quiet = _run(EncoderSensor(counts, counts, counts, noise_seed=seed), q)
    assert np.all(quiet[:, :3] == quiet[0, :3])


def test_first_sample_starts_settled_and_initialisation_reads_the_start_values():
    sensor = EncoderSensor(4096, 4096, 4096, delay_samples=2)
    delta = 2.0 * math.pi / 4096
    sensor.initialize((0.3, -0.2, 1.0), (0.5, 0.0, -0.1))
    assert sensor.measured == (math.floor(0.3 / delta) * delta,
                               math.floor(-0.2 / delta) * delta,
                               math.floor(1.0 / delta) * delta, 0.5, 0.0, -0.1)
    # The host connects other values before the first step: that is the first sample.
    sensor.step(0.0, T, (0.0, 0.0, 0.0), (1.5, 0.0, 0.0))
    assert sensor.measured == (0.0, 0.0, 0.0, 1.5, 0.0, 0.0)
    sensor.step(T, T, (0.1, 0.0, 0.0), (1.5, 0.0, 0.0))
    assert sensor.measured == (0.0, 0.0, 0.0, 1.5, 0.0, 0.0)  # the delay line starts full


def test_the_period_is_the_time_since_the_previous_sample():
    """A host varying its step: the difference divides by the previous step's length."""
    sensor = EncoderSensor(4096, 4096, 4096, speed_estimate=PLAIN)
    delta = 2.0 * math.pi / 4096
    sensor.initialize((0.5 * delta,) * 3, (0.0,) * 3)
    sensor.step(0.0, 2e-3, (0.5 * delta,) * 3, (0.0,) * 3)
    sensor.step(2e-3, 5e-3, (4.5 * delta,) * 3, (0.0,) * 3)
    assert sensor.measured[3] == (4 * delta - 0.0) / 2e-3


def test_state_round_trip_continues_bit_for_bit():
    sensor = EncoderSensor(1024, 4096, 16384, noise_std=2e-3, noise_seed=3, delay_samples=4,
                           speed_cutoff=15.0)
    t = np.arange(120) * T
    q = np.stack([np.sin(3 * t), np.cos(2 * t), 0.5 * t], axis=1)
    sensor.initialize(q[0], (0.0,) * 3)
    for k in range(60):
        sensor.step(k * T, T, tuple(q[k]), (0.0,) * 3)
    state = sensor.get_state()
    first = []
    for k in range(60, 120):
        sensor.step(k * T, T, tuple(q[k]), (0.0,) * 3)
        first.append(sensor.measured)
    other = EncoderSensor(1024, 4096, 16384, noise_std=2e-3, noise_seed=3, delay_samples=4,
                          speed_cutoff=15.0)
    other.set_state(state)
    again = []
    for k in range(60, 120):
        other.step(k * T, T, tuple(q[k]), (0.0,) * 3)
        again.append(other.measured)
    assert again == first and len(set(first)) > 10
    with pytest.raises(ValueError, match="delay line holds 4 samples"):
        EncoderSensor(delay_samples=1).set_state(state)


@pytest.mark.parametrize("kwargs, name", [
    ({"counts_per_rev_1": 0}, "counts_per_rev_1 = 0"),
    ({"counts_per_rev_2": -4096}, "counts_per_rev_2 = -4096"),
    ({"counts_per_rev_3": math.nan}, "counts_per_rev_3 = nan"),
    ({"counts_per_rev_1": 4096.5}, "counts_per_rev_1 = 4096.5"),
    ({"delay_samples": -1}, "delay_samples = -1"),
    ({"delay_samples": 101}, "delay_samples = 101"),
    ({"speed_cutoff": math.nan}, "speed_cutoff = nan"),
    ({"speed_cutoff": 0.0}, "speed_cutoff = 0.0"),
    ({"noise_std": math.nan}, "noise_std = nan"),
    ({"noise_std": -1e-4}, "noise_std = -0.0001"),
    ({"noise_seed": -1}, "noise_seed = -1"),
    ({"speed_estimate": 2}, "speed_estimate = 2 is unknown"),
])
def test_bad_parameters_are_named(kwargs, name):
    with pytest.raises(ValueError, match=f"EncoderSensor: {name}"):
        EncoderSensor(**kwargs)


@pytest.mark.parametrize("sensor", [IdealSensor(), EncoderSensor()], ids=lambda s: type(s).__name__)
def test_bad_inputs_are_named(sensor):
    sensor.initialize((0.0,) * 3, (0.0,) * 3)
    with pytest.raises(ValueError, match="input qd2 = nan is not finite"):
        sensor.step(0.0, T, (0.0, 0.0, 0.0), (0.0, math.nan, 0.0))
    with pytest.raises(ValueError, match="input q3 = inf is not finite"):
        sensor.step(0.0, T, (0.0, 0.0, math.inf), (0.0, 0.0, 0.0))


def test_an_angle_beyond_the_counter_is_named():
    sensor = EncoderSensor(2**31 - 1)
    with pytest.raises(ValueError, match=r"input q1 = 10000000000 rad is 3\.4178.*e\+18 "
                                         "counts of joint 1's encoder, beyond the "
                                         "9007199254740992 a reading can hold"):
        sensor.initialize((1e10, 0.0, 0.0), (0.0,) * 3)


def test_the_ideal_sensor_passes_the_sample_through():
    sensor = IdealSensor()
    sensor.initialize((0.1, 0.2, 0.3), (0.4, 0.5, 0.6))
    assert sensor.measured == (0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    sensor.step(0.0, T, (-0.0, 1e-300, 7.0), (1.0, -2.0, 3.0))
    assert sensor.measured == (-0.0, 1e-300, 7.0, 1.0, -2.0, 3.0)
    assert math.copysign(1.0, sensor.measured[0]) == -1.0  # the very float
