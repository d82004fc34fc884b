"""The paper's sensing: the controller reads the plant's exact angles and speeds."""

from __future__ import annotations

from .base import Sensor


class IdealSensor(Sensor):
    """A perfect sensor: the measurement is the plant's value at the sample, held.

    With the sensor stepping just before the controller at the controller's rate, the
    controller reads exactly what a direct connection from the plant gives it (the same
    floats), so putting it in a loop changes no result.
    """

    notes = {name: "the plant's value at the sample" for name in
             ("q1_meas", "q2_meas", "q3_meas", "qd1_meas", "qd2_meas", "qd3_meas")}

    def step(self, t, dt, q, qd):
        self.check_inputs(dt, q, qd)
        self.measured = (float(q[0]), float(q[1]), float(q[2]),
                         float(qd[0]), float(qd[1]), float(qd[2]))
