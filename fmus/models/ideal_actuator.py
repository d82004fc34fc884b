"""IdealActuator FMU: the paper's actuator, torque = command within ±tau_max."""

from pythonfmu import DefaultExperiment

from ..framework import ActuatorSlave, input, output, parameter
from ...plant.actuators import IdealActuator as IdealActuatorCore

ACTUATOR_INPUTS = (
    input("command", 50.0, "N.m", "joint-1 torque command"),
    input("omega", 0.5, "rad/s", "joint-1 speed"),
    input("q", 0.0, "rad", "joint-1 angle"),
)
ACTUATOR_OUTPUTS = (
    output("tau", "N.m", "torque applied to joint 1"),
    output("current", "A", "motor current (0: no motor)"),
    output("voltage", "V", "motor terminal voltage (0: no motor)"),
    output("power", "W", "power drawn: the mechanical power tau*omega (lossless)"),
)


class IdealActuator(ActuatorSlave):
    description = "Ideal joint-1 torque source: tau = command saturated at +-tau_max"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.01, step_size=0.001)
    variables = (
        parameter("tau_max", 100.0, "N.m", "torque limit"),
        *ACTUATOR_INPUTS,
        *ACTUATOR_OUTPUTS,
    )

    def make_actuator(self):
        return IdealActuatorCore(tau_max=self.tau_max)
