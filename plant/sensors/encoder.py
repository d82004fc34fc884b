"""Joint encoders: quantised angles, estimated speeds, white noise and a transport delay.

The encoder samples once per step of its own, at the step's start ``t_k`` (its rate is its
component's ``step_multiple`` times the base step); ``T`` is the time since the previous
sample (the previous step's length). For each joint ``i`` with ``N_i`` counts per
revolution (after quadrature decoding, at the joint), ``δ_i = 2π / N_i``:

    angle      m_i = δ_i floor((q_i + n_i) / δ_i)          the counter's reading
    noise      n_i = σ z,  z a normal draw                   (none when σ = 0)
    speed      plain difference      v_i = (m_i - m_i') / T
               filtered difference   w_i = a w_i' + b (m_i - m_i') / T,
                                     a = exp(-2π f_c T),  b = -expm1(-2π f_c T) = 1 - a
    delay      the outputs at sample k are the angles and speeds of sample k - d

(primes: the previous sample's values). The counter reads the last count edge passed
(``floor``): its error is in (-δ, 0], -δ/2 on average, which the drive does not correct.
The noise stands for what makes a reading flicker (shaft vibration, interpolation error,
edge jitter); it is added to the angle before the counter, so a reading is always a whole
number of counts. The draws come from the project's own random stream
(:mod:`passive_arm.plant.disturbance`: SplitMix64 and Box-Muller), three per sample in joint
order, so the C twin draws the same numbers.

The filtered difference is the first-order low pass ``2π f_c / (s + 2π f_c)`` of the
difference quotient, discretised exactly for the quotient held over the interval it
measures, ``[t_(k-1), t_k]`` (zero-order hold: python-control's ``sample_system(...,
method='zoh')`` filter ``G(z) = b / (z - a)``, advanced by that sample); from the angle,
its transfer function is ``H(z) = b (1 - z^-1) / (T (1 - a z^-1)) = G(z) (z - 1) / T``: a
derivative at low frequency (gain ω, phase +90°), lagged by the filter (``atan(f / f_c)``;
the half samples of the difference and of the hold cancel the advance). ``f_c`` trades the lag (a phase of atan(f /
f_c) at frequency ``f``) against the speed ripple that quantisation causes: a plain
difference toggles by δ/T (1.5 rad/s at 4096 counts and 1 kHz), the filter divides that by
about 1/b, to about 2π f_c δ. The default 10 Hz keeps that ripple (0.096 rad/s at 4096
counts) below the sliding controllers' boundary layer φ = 0.1 rad/s, for 9° of lag at the
boundary-layer loop's 1.6 Hz (K / φ = 10 rad/s).

At the first sample there is no difference: the estimate starts at the plant's speed at
that sample (as if settled), the previous angle is the first reading, and the delay line is
filled with the first measurement. At initialisation the outputs are the start values'
readings (no noise) and speeds; the first step then takes the first sample of the inputs
the host connected.
"""

from __future__ import annotations

import math

from ..disturbance import TWO_PI, RandomTorque
from ..parameters import Parameter
from .base import JOINTS, Sensor

MAX_DELAY_SAMPLES = 100
"""Longest transport delay (samples): the delay line is a fixed array in the C twin."""
MAX_COUNT = 2.0 ** 53
"""Largest |count|: a reading must be a whole number a double holds exactly."""
FILTERED, PLAIN = 0, 1

COUNTS = tuple(Parameter.whole_number(
    f"counts_per_rev_{i}", 4096, f"encoder resolution of joint {i}: counts per revolution "
    "at the joint (after quadrature decoding)", 1, 2**31 - 1) for i in (1, 2, 3))
SPEED_ESTIMATE = Parameter.choice(
    "speed_estimate", FILTERED, ("filtered difference", "plain difference"),
    "speed from the angle readings: 0 difference quotient through a first-order low pass "
    "of cut-off speed_cutoff, 1 plain difference quotient")
SPEED_CUTOFF = Parameter.positive(
    "speed_cutoff", 10.0, "Hz", "cut-off frequency of the speed estimate's low pass "
    "(speed_estimate = 0)")
NOISE_STD = Parameter.non_negative(
    "noise_std", 0.0, "rad", "standard deviation of the white noise added to each angle "
    "before the counter, one draw per joint and sample")
NOISE_SEED = Parameter.whole_number("noise_seed", 0, "seed of the noise stream", 0,
                                    2**31 - 1)
DELAY = Parameter.whole_number(
    "delay_samples", 0, "transport delay of the measurements (angles and speeds), in "
    "samples", 0, MAX_DELAY_SAMPLES)


class EncoderSensor(Sensor):
    """Encoders on the three joints with speed estimation (module docstring).

    Parameters
    ----------
    counts_per_rev_1, counts_per_rev_2, counts_per_rev_3 : int
        Resolution of each joint's encoder, counts per revolution, >= 1.
    speed_estimate : int
        :data:`FILTERED` (0) first-order filtered difference, :data:`PLAIN` (1) plain
        difference.
    speed_cutoff : float
        Cut-off frequency of the filtered difference (Hz), > 0.
    noise_std : float
        Standard deviation of the angle noise (rad), >= 0.
    noise_seed : int
        Seed of the noise stream, in [0, 2^31 - 1].
    delay_samples : int
        Transport delay (samples), in [0, :data:`MAX_DELAY_SAMPLES`].
    """

    parameters = (*COUNTS, SPEED_ESTIMATE, SPEED_CUTOFF, NOISE_STD, NOISE_SEED, DELAY)
    notes = {**{f"q{i}_meas": f"the counter's reading delta_{i} floor((q{i} + noise) / "
                              f"delta_{i}), delta_{i} = 2 pi / counts_per_rev_{i}, delayed"
                for i in (1, 2, 3)},
             **{f"qd{i}_meas": "difference quotient of the readings, filtered or plain, "
                               "delayed" for i in (1, 2, 3)}}

    def __init__(self, counts_per_rev_1=COUNTS[0].default, counts_per_rev_2=COUNTS[1].default,
                 counts_per_rev_3=COUNTS[2].default, speed_estimate=SPEED_ESTIMATE.default,
                 speed_cutoff=SPEED_CUTOFF.default, noise_std=NOISE_STD.default,
                 noise_seed=NOISE_SEED.default, delay_samples=DELAY.default):
        super().__init__()
        name = "EncoderSensor"
        self.counts = tuple(p.check(v, name) for p, v in
                            zip(COUNTS, (counts_per_rev_1, counts_per_rev_2,
                                         counts_per_rev_3)))
        self.speed_estimate = SPEED_ESTIMATE.check(speed_estimate, name)
        self.speed_cutoff = SPEED_CUTOFF.check(speed_cutoff, name)
        self.noise_std = NOISE_STD.check(noise_std, name)
        self.noise_seed = NOISE_SEED.check(noise_seed, name)
        self.delay_samples = DELAY.check(delay_samples, name)
        self.resolution = tuple(TWO_PI / n for n in self.counts)
        """δ_i = 2π / N_i (rad per count)."""
        self._noise = RandomTorque(self.noise_std, self.noise_seed)
        self._started = False
        self._period = 0.0
        self._previous = [0.0] * JOINTS
        self._speed = [0.0] * JOINTS
        self._line: list[tuple[float, ...]] = []

    def filter_coefficients(self, period: float) -> tuple[float, float]:
        """``(a, b)`` of the filtered difference for samples ``period`` s apart."""
        x = TWO_PI * self.speed_cutoff * period
        return math.exp(-x), -math.expm1(-x)

    def _readings(self, q, noisy: bool) -> list[float]:
        readings = []
        draw = self._noise.draw if noisy and self.noise_std != 0.0 else None
        for i in range(JOINTS):
            x = q[i] + draw() if draw is not None else q[i]
            delta = self.resolution[i]
            count = x / delta
            if not abs(count) < MAX_COUNT:
                raise ValueError(f"EncoderSensor: input q{i + 1} = {q[i]:.17g} rad is "
                                 f"{count:.17g} counts of joint {i + 1}'s encoder, beyond "
                                 f"the {MAX_COUNT:.17g} a reading can hold")
            readings.append(math.floor(count) * delta)
        return readings

    def initialize(self, q, qd):
        """The start values' readings (no noise) and the start speeds; no sample yet."""
        self.check_inputs(1.0, q, qd)
        self.measured = (*self._readings(q, False), *map(float, qd))
        self._noise.reset()
        self._started = False
        self._period = 0.0
        self._previous = [0.0] * JOINTS
        self._speed = [0.0] * JOINTS
        self._line = []

    def step(self, t, dt, q, qd):
        self.check_inputs(dt, q, qd)
        angles = self._readings(q, True)
        if not self._started:
            speeds = [float(v) for v in qd]
            self._line = [(*angles, *speeds)] * self.delay_samples
            self._started = True
        else:
            period, previous = self._period, self._previous
            if self.speed_estimate == PLAIN:
                speeds = [(angles[i] - previous[i]) / period for i in range(JOINTS)]
            else:
                a, b = self.filter_coefficients(period)
                speed = self._speed
                speeds = [a * speed[i] + b * ((angles[i] - previous[i]) / period)
                          for i in range(JOINTS)]
        self._previous = angles
        self._speed = speeds
        self._period = dt
        sample = (*angles, *speeds)
        if self.delay_samples:
            self._line.append(sample)
            sample = self._line.pop(0)
        self.measured = sample

    def get_state(self):
        return {**super().get_state(), "started": self._started, "period": self._period,
                "previous": list(self._previous), "speed": list(self._speed),
                "line": [list(s) for s in self._line], "noise": self._noise.get_state()}

    def set_state(self, state):
        super().set_state(state)
        self._started = bool(state["started"])
        self._period = float(state["period"])
        self._previous = [float(v) for v in state["previous"]]
        self._speed = [float(v) for v in state["speed"]]
        line = [tuple(float(v) for v in s) for s in state["line"]]
        if len(line) != (self.delay_samples if self._started else 0) \
                or any(len(s) != 2 * JOINTS for s in line):
            raise ValueError(f"EncoderSensor: the state's delay line holds {len(line)} "
                             f"samples; this encoder's holds {self.delay_samples}")
        self._line = line
        self._noise.set_state(state["noise"])
