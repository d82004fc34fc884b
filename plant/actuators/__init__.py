"""Joint-1 actuator models: what stands between the controller's command and the arm.

Every model shares one interface (:class:`~plant.actuators.base.Actuator`): per step it
takes the command (N·m for torque-driven models, V for the voltage-driven motor), the
joint-1 speed ``omega`` (rad/s) and angle ``q`` (rad), and exposes the torque ``tau``
(N·m) it applies to joint 1, the motor ``current`` (A), terminal ``voltage`` (V) and
electrical ``power`` (W).

============================  ===============================  =====================
model                         command -> torque                module
============================  ===============================  =====================
:class:`IdealActuator`        saturation only (the paper)      :mod:`.ideal`
:class:`TorqueLoopActuator`   2nd-order current-loop drive     :mod:`.torque_loop`
:class:`DCMotor`              voltage, R-L armature, gearbox   :mod:`.dc_motor`
============================  ===============================  =====================

:mod:`.motor` holds the motor and gear constants (default: a 48 V RE 40-class DC servo
behind a ratio-160 harmonic-drive-like gear).
"""

from plant.actuators.base import Actuator
from plant.actuators.dc_motor import DCMotor
from plant.actuators.ideal import IdealActuator
from plant.actuators.motor import RE40_HD160, MotorParameters
from plant.actuators.torque_loop import TorqueLoopActuator

__all__ = ["Actuator", "DCMotor", "IdealActuator", "MotorParameters", "RE40_HD160",
           "TorqueLoopActuator"]
