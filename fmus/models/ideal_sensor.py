"""IdealSensor FMU: the paper's sensing, the controller reads the plant's exact values."""

from pythonfmu import DefaultExperiment

from ..framework import SensorSlave, sensor_variables
from ...plant.sensors.ideal import IdealSensor as Core


class IdealSensor(SensorSlave):
    description = ("Ideal joint sensor: the measured angles and speeds are the plant's "
                   "values at the sample, held until the next one")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.01, step_size=0.001)
    core_class = Core
    variables = sensor_variables(Core, {"q1": 0.3, "q2": -0.2, "q3": 1.0, "qd1": 0.5,
                                        "qd2": -0.25, "qd3": 0.1})
