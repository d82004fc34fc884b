"""The paper's actuator: joint-1 torque equals the command, within the torque limit."""

from __future__ import annotations

from ..parameters import Parameter
from .base import Actuator

TAU_MAX = Parameter.positive("tau_max", 100.0, "N.m", "torque limit")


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

    parameters = (TAU_MAX,)
    notes = {"current": "0 (no motor)", "voltage": "0 (no motor)",
             "power": "the mechanical power tau * omega (lossless)"}

    def __init__(self, tau_max: float = TAU_MAX.default):
        super().__init__()
        self.tau_max = TAU_MAX.check(tau_max, "IdealActuator")

    def step(self, t, dt, command, omega, q):
        self.check_inputs(dt, command, omega, q)
        self.tau = max(-self.tau_max, min(self.tau_max, command))
        self.power = self.tau * omega
