"""DCMotor FMU: voltage-driven DC motor, current-limiting drive and compliant gear."""

from dataclasses import fields

from pythonfmu import DefaultExperiment

from ..framework import ActuatorSlave, input, output, parameter
from ...plant.actuators import RE40_HD160, DCMotor as Core, MotorParameters
from ...plant.actuators.motor import MOTOR_PARAMETER_INFO

MOTOR_NAMES = tuple(f.name for f in fields(MotorParameters))


class DCMotor(ActuatorSlave):
    description = ("Voltage-driven permanent-magnet DC motor (48 V, 150 W class) with a "
                   "current-limiting drive and a compliant ratio-160 gear on joint 1")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.1, step_size=0.0005)
    variables = (
        *(parameter(name, getattr(RE40_HD160, name), *MOTOR_PARAMETER_INFO[name])
          for name in MOTOR_NAMES),
        parameter("max_substep", 5e-4, "s", "longest internal substep"),
        input("command", 12.0, "V", "terminal voltage command"),
        input("omega", 0.0, "rad/s", "joint-1 speed"),
        input("q", 0.0, "rad", "joint-1 angle"),
        output("tau", "N.m", "gear torque applied to joint 1"),
        output("current", "A", "armature current"),
        output("voltage", "V", "mean terminal voltage over the last step"),
        output("power", "W", "mean electrical power over the last step"),
    )

    def make_actuator(self):
        motor = MotorParameters(**{name: getattr(self, name) for name in MOTOR_NAMES})
        return Core(motor, max_substep=self.max_substep)
