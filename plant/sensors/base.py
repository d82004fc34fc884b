"""The interface every joint sensor model implements, declared once.

Per sample a sensor takes :data:`INPUTS` (the plant's angles ``q1..q3`` and speeds
``qd1..qd3``, sampled at the start of the sensor's step) and exposes :data:`OUTPUTS` (the
measured angles ``q1_meas..q3_meas`` and speeds ``qd1_meas..qd3_meas``, held until the next
sample). A model declares its ``parameters``
(:class:`~passive_arm.plant.parameters.Parameter`) and notes on what its outputs are.
"""

from __future__ import annotations

import math
from typing import Any

from ..actuators.base import Signal

JOINTS = 3
INPUTS = (Signal("q1", "rad", "angle of joint 1 (absolute), from the plant"),
          Signal("q2", "rad", "angle of joint 2 (relative), from the plant"),
          Signal("q3", "rad", "angle of joint 3 (relative), from the plant"),
          Signal("qd1", "rad/s", "speed of joint 1, from the plant"),
          Signal("qd2", "rad/s", "speed of joint 2, from the plant"),
          Signal("qd3", "rad/s", "speed of joint 3, from the plant"))
OUTPUTS = (Signal("q1_meas", "rad", "measured angle of joint 1"),
           Signal("q2_meas", "rad", "measured angle of joint 2"),
           Signal("q3_meas", "rad", "measured angle of joint 3"),
           Signal("qd1_meas", "rad/s", "measured speed of joint 1"),
           Signal("qd2_meas", "rad/s", "measured speed of joint 2"),
           Signal("qd3_meas", "rad/s", "measured speed of joint 3"))
OUTPUT_NAMES = tuple(s.name for s in OUTPUTS)


class Sensor:
    """Base class: the sample interface, input checks and the measured values.

    Class attributes a model sets: ``parameters`` (its declared parameters, the keyword
    arguments of :meth:`from_values`) and ``notes`` (output name -> what the model's value
    is).

    Attributes
    ----------
    measured : tuple of float
        The measured ``q1, q2, q3`` (rad) and ``qd1, qd2, qd3`` (rad/s), in the order of
        :data:`OUTPUTS`.
    """

    parameters: tuple = ()
    notes: dict[str, str] = {}

    def __init__(self):
        self.measured = (0.0,) * (2 * JOINTS)

    @classmethod
    def from_values(cls, values: dict) -> "Sensor":
        """The model built from its declared parameters' values, by name."""
        return cls(**{p.name: values[p.name] for p in cls.parameters})

    @classmethod
    def inputs(cls) -> tuple[Signal, ...]:
        return INPUTS

    @classmethod
    def outputs(cls) -> tuple[Signal, ...]:
        """The interface's outputs, described for this model."""
        return tuple(s._replace(description=f"{s.description}: {cls.notes[s.name]}")
                     if s.name in cls.notes else s for s in OUTPUTS)

    def initialize(self, q, qd) -> None:
        """Set the state and outputs at the start time, for the start inputs.

        The default measures the start values exactly.
        """
        self.check_inputs(1.0, q, qd)
        self.measured = (*map(float, q), *map(float, qd))

    def step(self, t: float, dt: float, q, qd) -> None:
        """Take the sample at ``t`` and hold the measurement over ``[t, t + dt]``.

        Parameters
        ----------
        t : float
            Time of the sample, the start of the step (s).
        dt : float
            Step length (s), > 0: the time to the next sample.
        q : sequence of 3 float
            The plant's angles ``q1, q2, q3`` at ``t`` (rad).
        qd : sequence of 3 float
            The plant's speeds ``qd1, qd2, qd3`` at ``t`` (rad/s).
        """
        raise NotImplementedError

    def check_inputs(self, dt: float, q, qd) -> None:
        """Raise ``ValueError`` naming the first bad step input."""
        name = type(self).__name__
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"{name}: step dt = {dt!r} must be finite and > 0")
        for signal, value in zip(INPUTS, (*q, *qd)):
            if not math.isfinite(value):
                raise ValueError(f"{name}: input {signal.name} = {value!r} is not finite")

    def output_values(self) -> dict[str, float]:
        """The outputs by name."""
        return dict(zip(OUTPUT_NAMES, self.measured))

    def get_state(self) -> dict[str, Any]:
        """All state (hidden state and outputs), JSON-serialisable."""
        return {"measured": list(self.measured)}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state returned by :meth:`get_state`."""
        self.measured = tuple(float(v) for v in state["measured"])
