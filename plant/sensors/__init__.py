"""Joint sensor models: what stands between the plant's joint angles and speeds and the
controller's measured ones.

Every model implements one interface (:mod:`.base`): per sample it takes the plant's angles
``q1..q3`` (rad) and speeds ``qd1..qd3`` (rad/s) and exposes the measured ones
``q1_meas..q3_meas``, ``qd1_meas..qd3_meas``, which a scenario connects to the
controller's inputs ``q1..q3``, ``qd1..qd3``.

============================  ==========================================  ===============
model                         measurement                                 module
============================  ==========================================  ===============
``IdealSensor``               the plant's values (the paper)              :mod:`.ideal`
``EncoderSensor``             quantised angles, estimated speeds, noise,  :mod:`.encoder`
                              transport delay
============================  ==========================================  ===============

A sensor samples once per step of its own (a component's ``step_multiple`` sets its rate):
the values at the start of the step, its outputs held until the next sample. Numpy only.
"""
