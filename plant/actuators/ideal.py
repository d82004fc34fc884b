"""The paper's actuator: joint-1 torque equals the command, within the torque limit."""

from __future__ import annotations

from .base import Actuator
from ..checks import positive


class IdealActuator(Actuator):
    """An ideal, lossless torque source: τ = sat(command, ±tau_max).

    There is no motor, so ``current`` and ``voltage`` are 0 and ``power`` is the
    mechanical power τ ω delivered to the joint (what a lossless drive would draw). Like
    every actuator it starts at rest (no torque before the first step); a step applies
    the command held over it.

    Parameters
    ----------
    tau_max : float
        Torque limit (N·m), > 0.
    """

    def __init__(self, tau_max: float = 100.0):
        super().__init__()
        self.tau_max = positive("tau_max", tau_max, "IdealActuator")

    def step(self, t, dt, command, omega, q):
        self.check_inputs(dt, command, omega, q)
        self.tau = max(-self.tau_max, min(self.tau_max, command))
        self.power = self.tau * omega
