"""The interface every joint-1 actuator model implements, declared once.

Per step an actuator takes :data:`INPUTS` (the ``command``, whose unit the model gives: N·m
for a torque-driven model, V for a voltage-driven one; the joint-1 speed ``omega`` and angle
``q``) and exposes :data:`OUTPUTS` (the torque ``tau`` it applies to joint 1, the motor
``current``, terminal ``voltage`` and electrical ``power``). A model declares its
``parameters`` (:class:`~passive_arm.plant.parameters.Parameter`), its command's unit and
meaning, and notes on what its outputs are.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple


class Signal(NamedTuple):
    """One input or output of the actuator interface."""

    name: str
    unit: str
    description: str


INPUTS = (Signal("command", "N.m", "joint-1 torque command"),
          Signal("omega", "rad/s", "joint-1 speed"),
          Signal("q", "rad", "joint-1 angle"))
OUTPUTS = (Signal("tau", "N.m", "torque applied to joint 1"),
           Signal("current", "A", "motor current"),
           Signal("voltage", "V", "motor terminal voltage"),
           Signal("power", "W", "power drawn from the supply"))
OUTPUT_NAMES = tuple(s.name for s in OUTPUTS)


class Actuator:
    """Base class: the step interface, input checks and the output attributes.

    Class attributes a model sets: ``parameters`` (its declared parameters, the keyword
    arguments of :meth:`from_values`), ``command`` (the command's :class:`Signal` when it
    is not a torque) and ``notes`` (output name -> what the model's value is).

    Attributes
    ----------
    tau : float
        Torque applied to joint 1 (N·m).
    current : float
        Motor current (A).
    voltage : float
        Motor terminal voltage (V).
    power : float
        Electrical power drawn from the supply (W); negative while regenerating.
    """

    parameters: tuple = ()
    command: Signal = INPUTS[0]
    notes: dict[str, str] = {}

    def __init__(self):
        self.tau = 0.0
        self.current = 0.0
        self.voltage = 0.0
        self.power = 0.0

    @classmethod
    def from_values(cls, values: dict) -> "Actuator":
        """The model built from its declared parameters' values, by name."""
        return cls(**{p.name: values[p.name] for p in cls.parameters})

    @classmethod
    def inputs(cls) -> tuple[Signal, ...]:
        """The interface's inputs, with this model's command."""
        return (cls.command, *INPUTS[1:])

    @classmethod
    def outputs(cls) -> tuple[Signal, ...]:
        """The interface's outputs, described for this model."""
        return tuple(s._replace(description=f"{s.description}: {cls.notes[s.name]}")
                     if s.name in cls.notes else s for s in OUTPUTS)

    def initialize(self, command: float, omega: float, q: float) -> None:
        """Set the state and outputs at the start time, for the start inputs.

        The default is at rest: no torque, current, voltage or power.
        """
        self.check_inputs(1.0, command, omega, q)

    def step(self, t: float, dt: float, command: float, omega: float, q: float) -> None:
        """Advance over ``[t, t + dt]`` with the inputs held; update the outputs.

        Parameters
        ----------
        t : float
            Start of the step (s).
        dt : float
            Step length (s), > 0.
        command : float
            Torque (N·m) or voltage (V) command, depending on the model.
        omega : float
            Joint-1 speed (rad/s).
        q : float
            Joint-1 angle (rad).
        """
        raise NotImplementedError

    def check_inputs(self, dt: float, command: float, omega: float, q: float) -> None:
        """Raise ``ValueError`` naming the first bad step input."""
        name = type(self).__name__
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"{name}: step dt = {dt!r} must be finite and > 0")
        for signal, value in zip(INPUTS, (command, omega, q)):
            if not math.isfinite(value):
                raise ValueError(f"{name}: input {signal.name} = {value!r} is not finite")

    def output_values(self) -> dict[str, float]:
        """The outputs by name."""
        return {name: getattr(self, name) for name in OUTPUT_NAMES}

    def get_state(self) -> dict[str, Any]:
        """All state (hidden state and outputs), JSON-serialisable."""
        return self.output_values()

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state returned by :meth:`get_state`."""
        for name in OUTPUT_NAMES:
            setattr(self, name, float(state[name]))
