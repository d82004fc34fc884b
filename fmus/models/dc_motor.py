"""DCMotor FMU: voltage-driven DC motor, current-limiting drive and compliant gear."""

from pythonfmu import DefaultExperiment

from ..framework import ActuatorSlave, actuator_variables
from ...plant.actuators.dc_motor import DCMotor as Core


class DCMotor(ActuatorSlave):
    description = ("Voltage-driven permanent-magnet DC motor (48 V, 150 W class) with a "
                   "current-limiting drive and a compliant ratio-160 gear on joint 1")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.1, step_size=0.0005)
    core_class = Core
    variables = actuator_variables(Core, {"command": 12.0})
