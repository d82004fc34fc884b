"""Current-controlled drive: joint torque follows the command through a 2nd-order loop.

The drive closes its own current loop, so seen from the command the joint torque is

    tau(s) / tau_cmd(s) = ωn² / (s² + 2 ζ ωn s + ωn²)

with the command first limited to ±tau_max, and the delivered torque limited to ±tau_max
(the drive's current limit). The transfer function is built with python-control at
construction and discretised exactly for the step length (zero-order-hold command,
``control.sample_system(..., method='zoh')``, cached per step length); a step is then a
plain-float 2-state recursion x⁺ = A x + B u, tau = C x⁺.

The motor behind the loop (:class:`~plant.actuators.motor.MotorParameters`) gives the
electrical outputs: i = tau / (η N k_t); V = R i + L di/dt + k_e N ω (the loop's exact
di/dt at the end of the step); P = V i.
"""

from __future__ import annotations

import control
import numpy as np

from ..parameters import Parameter
from .base import Actuator
from .motor import MOTOR_PARAMETERS, RE40_HD160, MotorParameters

NATURAL_FREQUENCY = Parameter.positive("natural_frequency", 2 * np.pi * 20.0, "rad/s",
                                       "natural frequency wn of the torque loop")
DAMPING_RATIO = Parameter.positive("damping_ratio", 0.7, "1",
                                   "damping ratio zeta of the torque loop")
TAU_MAX = Parameter.positive("tau_max", 100.0, "N.m",
                             "torque limit (command and delivered torque)")
MAX_CACHED_STEPS = 64
"""Distinct step lengths whose discretisation is kept (a host varying every step)."""
# The motor constants behind the loop that its electrical outputs need.
MOTOR_NAMES = ("resistance", "inductance", "torque_constant", "back_emf_constant",
               "gear_ratio", "gear_efficiency")


class TorqueLoopActuator(Actuator):
    """Second-order torque loop with saturation (module docstring).

    Parameters
    ----------
    natural_frequency : float
        ωn (rad/s), > 0.
    damping_ratio : float
        ζ, > 0.
    tau_max : float
        Torque limit (N·m), > 0.
    motor : MotorParameters, optional
        The motor and gear behind the loop (default :data:`RE40_HD160`).
    """

    parameters = (NATURAL_FREQUENCY, DAMPING_RATIO, TAU_MAX,
                  *(p for p in MOTOR_PARAMETERS if p.name in MOTOR_NAMES))
    notes = {"current": "tau / (eta N k_t)", "voltage": "R i + L di/dt + k_e N omega",
             "power": "voltage * current"}

    def __init__(self, natural_frequency: float = NATURAL_FREQUENCY.default,
                 damping_ratio: float = DAMPING_RATIO.default,
                 tau_max: float = TAU_MAX.default, motor: MotorParameters = RE40_HD160):
        super().__init__()
        name = "TorqueLoopActuator"
        self.natural_frequency = NATURAL_FREQUENCY.check(natural_frequency, name)
        self.damping_ratio = DAMPING_RATIO.check(damping_ratio, name)
        self.tau_max = TAU_MAX.check(tau_max, name)
        self.motor = motor
        wn, zeta = self.natural_frequency, self.damping_ratio
        self.loop = control.tf([wn ** 2], [1.0, 2.0 * zeta * wn, wn ** 2])
        self.loop_ss = control.ss(self.loop)
        a, b, c = (np.asarray(m, float) for m in (self.loop_ss.A, self.loop_ss.B,
                                                  self.loop_ss.C))
        # d tau/dt = C A x + C B u, for the inductive voltage.
        self._rate_x = tuple(float(v) for v in (c @ a).ravel())
        self._rate_u = float((c @ b).item())
        self._discrete: dict[float, tuple[float, ...]] = {}
        self.x = [0.0, 0.0]

    def discretize(self, dt: float) -> control.StateSpace:
        """The loop discretised exactly (zero-order hold) for a step of ``dt`` s."""
        return control.sample_system(self.loop_ss, dt, method="zoh")

    def _matrices(self, dt):
        # Callers that pass t_{k+1} - t_k vary dt in its last bits: one entry per step length.
        key = round(dt, 12)
        cached = self._discrete.get(key)
        if cached is None:
            d = self.discretize(dt)
            A, B, C = np.asarray(d.A), np.asarray(d.B).ravel(), np.asarray(d.C).ravel()
            cached = (float(A[0, 0]), float(A[0, 1]), float(A[1, 0]), float(A[1, 1]),
                      float(B[0]), float(B[1]), float(C[0]), float(C[1]))
            if len(self._discrete) >= MAX_CACHED_STEPS:
                self._discrete.clear()
            self._discrete[key] = cached
        return cached

    def step(self, t, dt, command, omega, q):
        self.check_inputs(dt, command, omega, q)
        a00, a01, a10, a11, b0, b1, c0, c1 = self._matrices(dt)
        u = max(-self.tau_max, min(self.tau_max, command))
        x0, x1 = self.x
        x0, x1 = a00 * x0 + a01 * x1 + b0 * u, a10 * x0 + a11 * x1 + b1 * u
        self.x = [x0, x1]
        self.tau = max(-self.tau_max, min(self.tau_max, c0 * x0 + c1 * x1))
        m = self.motor
        torque_rate = self._rate_x[0] * x0 + self._rate_x[1] * x1 + self._rate_u * u
        self.current = self.tau / m.torque_per_ampere
        self.voltage = (m.resistance * self.current
                        + m.inductance * torque_rate / m.torque_per_ampere
                        + m.back_emf_per_joint_speed * omega)
        self.power = self.voltage * self.current

    @classmethod
    def from_values(cls, values):
        motor = MotorParameters(**{name: values[name] for name in MOTOR_NAMES})
        return cls(values["natural_frequency"], values["damping_ratio"], values["tau_max"],
                   motor)

    def get_state(self):
        return {**self.output_values(), "x": list(self.x)}

    def set_state(self, state):
        super().set_state(state)
        self.x = [float(v) for v in state["x"]]
