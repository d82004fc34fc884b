"""The interface every joint-1 actuator model implements."""

from __future__ import annotations

import math
from typing import Any

OUTPUT_NAMES = ("tau", "current", "voltage", "power")


class Actuator:
    """Base class: the step interface, input checks and the output attributes.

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

    def __init__(self):
        self.tau = 0.0
        self.current = 0.0
        self.voltage = 0.0
        self.power = 0.0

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
        if not math.isfinite(command):
            raise ValueError(f"{name}: input command = {command!r} is not finite")
        if not math.isfinite(omega):
            raise ValueError(f"{name}: input omega = {omega!r} is not finite")
        if not math.isfinite(q):
            raise ValueError(f"{name}: input q = {q!r} is not finite")

    def outputs(self) -> dict[str, float]:
        """The outputs by name."""
        return {name: getattr(self, name) for name in OUTPUT_NAMES}

    def get_state(self) -> dict[str, Any]:
        """All state (hidden state and outputs), JSON-serialisable."""
        return self.outputs()

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state returned by :meth:`get_state`."""
        for name in OUTPUT_NAMES:
            setattr(self, name, float(state[name]))
