"""EncoderSensor FMU: joint encoders with speed estimation, noise and a transport delay."""

from pythonfmu import DefaultExperiment

from ..framework import SensorSlave, sensor_variables
from ...plant.sensors.encoder import EncoderSensor as Core


class EncoderSensor(SensorSlave):
    description = ("Joint encoders: angles quantised to counts per revolution (optional "
                   "white noise before the counter), speeds by a filtered or plain "
                   "difference of the readings, a transport delay of whole samples")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.1, step_size=0.001)
    core_class = Core
    variables = sensor_variables(Core, {"q1": 0.3, "q2": -0.2, "q3": 1.0, "qd1": 0.5,
                                        "qd2": -0.25, "qd3": 0.1})
