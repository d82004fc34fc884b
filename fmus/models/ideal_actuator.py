"""IdealActuator FMU: the paper's actuator, torque = command within ±tau_max."""

from pythonfmu import DefaultExperiment

from ..framework import ActuatorSlave, actuator_variables
from ...plant.actuators.ideal import IdealActuator as Core


class IdealActuator(ActuatorSlave):
    description = "Ideal joint-1 torque source: tau = command saturated at +-tau_max"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.01, step_size=0.001)
    core_class = Core
    variables = actuator_variables(Core, {"command": 50.0, "omega": 0.5})
