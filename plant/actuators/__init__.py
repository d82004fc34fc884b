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

import importlib

# Each name is imported from its module on first use (PEP 562): the torque loop needs
# python-control and the DC motor scipy, ~1.5-2 s of imports that a process using only the
# motor constants or the ideal actuator (the paper's) would otherwise pay.
_MODULE_OF = {"Actuator": "base", "DCMotor": "dc_motor", "IdealActuator": "ideal",
              "MotorParameters": "motor", "RE40_HD160": "motor",
              "TorqueLoopActuator": "torque_loop"}

__all__ = sorted(_MODULE_OF)


def __getattr__(name):
    if name not in _MODULE_OF:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_MODULE_OF[name]}"), name)
