"""Desired trajectories of the controlled joint, with analytic derivatives.

Each reference has ``evaluate(t) -> (q_ref, qd_ref, qdd_ref)`` in rad, rad/s, rad/s^2; the
sliding laws need all three (q̈_ref enters the equivalent control, eq. 3.7).
"""

from __future__ import annotations

import math

from ..plant.parameters import Parameter

REFERENCE_PARAMETERS = (
    Parameter.finite("ref_amplitude", 0.5, "rad", "sinusoid reference amplitude"),
    Parameter.finite("ref_frequency", 1.0, "rad/s", "sinusoid reference angular frequency"),
    Parameter.finite("ref_offset", 0.0, "rad", "sinusoid reference offset"),
)
"""The declared parameters of :class:`SinusoidReference` (its arguments, in order)."""


def _finite(name, value):
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} is not finite")
    return value


class SinusoidReference:
    """q_ref(t) = offset + amplitude sin(frequency t).

    Parameters
    ----------
    amplitude : float
        Amplitude, rad.
    frequency : float
        Angular frequency, rad/s.
    offset : float, optional
        Mean value, rad.
    """

    def __init__(self, amplitude, frequency, offset=0.0):
        self.amplitude = _finite("ref_amplitude", amplitude)
        self.frequency = _finite("ref_frequency", frequency)
        self.offset = _finite("ref_offset", offset)

    def evaluate(self, t):
        """Reference position, velocity and acceleration at time ``t`` (s)."""
        w = self.frequency
        a_sin = self.amplitude * math.sin(w * t)
        return (self.offset + a_sin, self.amplitude * w * math.cos(w * t), -w * w * a_sin)


class QuinticReference:
    """Rest-to-rest quintic move from ``start`` to ``target`` over ``duration``.

    q(t) = start + (target - start) s(τ), τ = (t - start_time) / duration, with
    s(τ) = 10τ³ - 15τ⁴ + 6τ⁵: zero velocity and acceleration at both ends. Before
    ``start_time`` the reference is ``start``, after the move ``target``.

    Parameters
    ----------
    start, target : float
        Initial and final position, rad.
    start_time : float
        Time the move begins, s.
    duration : float
        Length of the move, s (> 0).
    """

    def __init__(self, start, target, start_time, duration):
        self.start = _finite("start", start)
        self.target = _finite("target", target)
        self.start_time = _finite("start_time", start_time)
        duration = float(duration)
        if not (math.isfinite(duration) and duration > 0.0):
            raise ValueError(f"move_duration = {duration!r} must be finite and > 0")
        self.duration = duration

    @property
    def end_time(self):
        """Time the move ends, s."""
        return self.start_time + self.duration

    def evaluate(self, t):
        """Reference position, velocity and acceleration at time ``t`` (s)."""
        tau = (t - self.start_time) / self.duration
        if tau <= 0.0:
            return (self.start, 0.0, 0.0)
        if tau >= 1.0:
            return (self.target, 0.0, 0.0)
        dist = self.target - self.start
        tau2 = tau * tau
        position = tau2 * tau * (10.0 - 15.0 * tau + 6.0 * tau2)
        velocity = 30.0 * tau2 * (1.0 - 2.0 * tau + tau2)
        acceleration = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau2)
        return (self.start + dist * position,
                dist * velocity / self.duration,
                dist * acceleration / (self.duration * self.duration))
