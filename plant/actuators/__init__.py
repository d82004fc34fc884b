"""Joint-1 actuator models: what stands between the controller's command and the arm.

Every model implements one interface (:mod:`.base`): per step it takes the command (N·m for
torque-driven models, V for the voltage-driven motor), the joint-1 speed ``omega`` (rad/s)
and angle ``q`` (rad), and exposes the torque ``tau`` (N·m) it applies to joint 1, the motor
``current`` (A), terminal ``voltage`` (V) and electrical ``power`` (W).

============================  ===============================  =====================
model                         command -> torque                module
============================  ===============================  =====================
``IdealActuator``             saturation only (the paper)      :mod:`.ideal`
``TorqueLoopActuator``        2nd-order current-loop drive     :mod:`.torque_loop`
``DCMotor``                   voltage, R-L armature, gearbox   :mod:`.dc_motor`
============================  ===============================  =====================

:mod:`.motor` holds the motor and gear constants (default: a 48 V RE 40-class DC servo
behind a ratio-160 harmonic-drive-like gear). Each model is imported from its module (the
torque loop needs python-control, the DC motor scipy).
"""
