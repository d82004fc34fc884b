"""TorqueLoopActuator FMU: current-controlled drive, 2nd-order torque loop with saturation."""

from pythonfmu import DefaultExperiment

from ..framework import ActuatorSlave, actuator_variables
from ...plant.actuators.torque_loop import TorqueLoopActuator as Core


class TorqueLoopActuator(ActuatorSlave):
    description = ("Current-controlled joint-1 drive: torque follows the command through "
                   "wn^2/(s^2 + 2 zeta wn s + wn^2), exact ZOH discretisation, saturation")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.1, step_size=0.001)
    core_class = Core
    variables = actuator_variables(Core, {"command": 50.0, "omega": 0.5})
