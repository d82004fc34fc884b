"""TorqueLoopActuator FMU: current-controlled drive, 2nd-order torque loop with saturation."""

import math

from pythonfmu import DefaultExperiment

from ..framework import ActuatorSlave, input, output, parameter
from ...plant.actuators import RE40_HD160, MotorParameters, TorqueLoopActuator as Core
from ...plant.actuators.motor import MOTOR_PARAMETER_INFO

MOTOR_NAMES = ("resistance", "inductance", "torque_constant", "back_emf_constant",
               "gear_ratio", "gear_efficiency")


class TorqueLoopActuator(ActuatorSlave):
    description = ("Current-controlled joint-1 drive: torque follows the command through "
                   "wn^2/(s^2 + 2 zeta wn s + wn^2), exact ZOH discretisation, saturation")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.1, step_size=0.001)
    variables = (
        parameter("natural_frequency", 2 * math.pi * 20.0, "rad/s",
                  "natural frequency wn of the torque loop"),
        parameter("damping_ratio", 0.7, "1", "damping ratio zeta of the torque loop"),
        parameter("tau_max", 100.0, "N.m", "torque limit (command and delivered torque)"),
        *(parameter(name, getattr(RE40_HD160, name), *MOTOR_PARAMETER_INFO[name])
          for name in MOTOR_NAMES),
        input("command", 50.0, "N.m", "joint-1 torque command"),
        input("omega", 0.5, "rad/s", "joint-1 speed"),
        input("q", 0.0, "rad", "joint-1 angle (unused)"),
        output("tau", "N.m", "torque applied to joint 1"),
        output("current", "A", "motor current tau / (eta N k_t)"),
        output("voltage", "V", "terminal voltage R i + L di/dt + k_e N omega"),
        output("power", "W", "electrical power voltage * current"),
    )

    def make_actuator(self):
        motor = MotorParameters(**{name: getattr(self, name) for name in MOTOR_NAMES})
        return Core(self.natural_frequency, self.damping_ratio, self.tau_max, motor)
