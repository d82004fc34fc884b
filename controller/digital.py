"""The digital sliding controller: one sample every call, output held until the next.

Each call of
:meth:`SlidingController.step` samples the measured joint angles and speeds at ``t``,
chooses the controlled joint and its reference (a fixed joint tracking a sinusoid, or the
point-to-point supervisor), evaluates the nominal reduced model, runs the sliding law and
returns the outputs, which the caller holds over ``[t, t + dt]`` (zero-order hold).

The torque demand of the law (``tau_demand``) is kept apart from the final joint-1 command
(``tau1_cmd``): they are equal (torque output). With an ``output_stage`` (voltage output,
:class:`controller.current_loop.VoltageOutputStage`) the demand also becomes a motor
voltage ``voltage_cmd`` through an inner current loop fed by the measured motor current.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from ..plant.arm import ARM_PARAMETERS, ArmParameters
from ..plant.parameters import Parameter, checked, with_prefix
from ..plant.reduced import CouplingSingularityError
from .current_loop import OUTPUT_STAGE_PARAMETERS, VoltageOutputStage
from .nominal import NominalModel
from .reference import REFERENCE_PARAMETERS, SinusoidReference
from .sliding import LAW, LAW_PARAMETERS, make_law
from .supervisor import TARGETS, PointToPointSupervisor, brake_commands

# Mode numbers: 1, 2, 3 track that joint's sinusoid; 0 runs the point-to-point supervisor.
SUPERVISOR_MODE = 0
MODES = (0, 1, 2, 3)
MODE = Parameter.choice("mode", 3, ("point-to-point supervisor", "joint 1 tracks",
                                    "joint 2 tracks", "joint 3 tracks"),
                        "3/2/1: joint 3/2/1 tracks the sinusoid (the other passive joints "
                        "braked); 0: point-to-point supervisor")
VOLTAGE_OUTPUT = 1
OUTPUT_MODE = Parameter.choice("output_mode", 0, ("torque", "voltage"),
                               "0: torque output (tau1_cmd); 1: voltage output (voltage_cmd "
                               "from a PI current loop on the input current)")
PARAMETERS = (LAW, MODE, *LAW_PARAMETERS,
              *with_prefix(ARM_PARAMETERS, "", "nominal model: "),
              *REFERENCE_PARAMETERS, *TARGETS, OUTPUT_MODE, *OUTPUT_STAGE_PARAMETERS)
"""Every declared parameter of the controller (:meth:`SlidingController.from_parameters`)."""

MEASUREMENT_NAMES = ("q1", "q2", "q3", "qd1", "qd2", "qd3")


class ControllerOutput(NamedTuple):
    """Outputs of one sample, held over the sample."""

    tau1_cmd: float
    """Joint-1 command, N·m (equal to ``tau_demand`` in torque output)."""
    brake2_cmd: float
    """Brake 2 command, 0 released, 1 engaged."""
    brake3_cmd: float
    """Brake 3 command, 0 released, 1 engaged."""
    S: float
    """Sliding variable of the controlled joint, rad/s."""
    e: float
    """Tracking error q - q_ref of the controlled joint, rad."""
    q_ref: float
    """Reference angle of the controlled joint, rad."""
    d_hat: float
    """Fuzzy disturbance estimate, rad/s² (0 for CSMC and boundary-layer)."""
    theta: tuple
    """Fuzzy output centres θ that gave ``d_hat`` (the adaptation then advances them over
    the sample); 5 values, rad/s², zeros for the non-adaptive laws."""
    singular: bool
    """The nominal model's coupling was lost this sample: torque held, no adaptation."""
    tau_demand: float
    """Saturated torque demand of the sliding law, N·m."""
    saturated: bool
    """The torque limit was active this sample."""
    controlled_joint: int
    """Joint controlled this sample (1, 2 or 3)."""
    voltage_cmd: float = 0.0
    """Motor voltage command, V (voltage output; 0 in torque output)."""


class SlidingController:
    """Discrete sliding controller of the passive arm.

    Parameters
    ----------
    law : SlidingLaw
        The sliding law (:mod:`controller.sliding`).
    mode : int
        3, 2 or 1: track ``reference`` with that joint; 0: the point-to-point supervisor.
    nominal_model : callable
        ``nominal_model(controlled_joint, q, qd) -> (f_hat, b_hat)`` with ``q``, ``qd``
        tuples of 3 floats; raises :class:`plant.reduced.CouplingSingularityError` where the
        controlled joint's coupling to joint 1 is lost.
    reference : SinusoidReference, optional
        Reference of the tracked joint (modes 1-3).
    supervisor : PointToPointSupervisor, optional
        Supervisor (mode 0).
    output_stage : controller.current_loop.VoltageOutputStage, optional
        Voltage output: turns the torque demand into ``voltage_cmd``; None: torque output.

    Raises
    ------
    ValueError
        If ``mode`` is unknown or the object the mode needs is missing.
    """

    def __init__(self, law, mode, nominal_model, reference=None, supervisor=None,
                 output_stage=None):
        if mode not in MODES:
            raise ValueError(f"mode = {mode!r} is unknown; known modes: {MODES} "
                             "(0 point-to-point, 1-3 track that joint)")
        if mode == SUPERVISOR_MODE and supervisor is None:
            raise ValueError("mode = 0 (point-to-point) needs a supervisor")
        if mode != SUPERVISOR_MODE and reference is None:
            raise ValueError(f"mode = {mode} (tracking) needs a reference")
        self.law = law
        self.mode = mode
        self.nominal_model = nominal_model
        self.reference = reference
        self.supervisor = supervisor
        self.output_stage = output_stage
        joint = supervisor.controlled_joint if mode == SUPERVISOR_MODE else mode
        self.output = self._initial_output(joint)

    def _theta(self):
        theta = getattr(self.law, "theta", None)
        return (0.0,) * 5 if theta is None else tuple(theta)

    def _initial_output(self, joint):
        brake2, brake3 = brake_commands(joint)
        return ControllerOutput(0.0, brake2, brake3, 0.0, 0.0, 0.0, 0.0, self._theta(),
                                False, 0.0, False, joint)

    @classmethod
    def from_parameters(cls, supervisor_options=None, min_coupling=None, **values):
        """Build the controller from its declared parameters (:data:`PARAMETERS`), by name;
        the missing ones take their defaults.

        Parameters
        ----------
        supervisor_options : dict, optional
            Keyword arguments of :class:`PointToPointSupervisor` besides its targets.
        min_coupling : float, optional
            Singularity threshold of the nominal model (default: its own).
        **values
            ``law`` (a code or a name of :data:`controller.sliding.LAW_NAMES`), ``mode``,
            the law parameters, the nominal arm (``l1`` ...), the reference (``ref_*``),
            the targets (``target_q1..3``), ``output_mode`` (1: voltage output) and its
            stage's ``motor_*`` and ``current_loop_bandwidth``.

        Raises
        ------
        ValueError
            Naming an unknown parameter or the first invalid value.
        """
        values = checked(PARAMETERS, values)
        law = make_law({p.name: values[p.name] for p in (LAW, *LAW_PARAMETERS)})
        arm = ArmParameters(**{p.name: values[p.name] for p in ARM_PARAMETERS})
        reference = SinusoidReference(*(values[p.name] for p in REFERENCE_PARAMETERS))
        supervisor = PointToPointSupervisor([values[p.name] for p in TARGETS],
                                            **(supervisor_options or {}))
        stage = (VoltageOutputStage.from_values(values)
                 if values["output_mode"] == VOLTAGE_OUTPUT else None)
        return cls(law, values["mode"], NominalModel(arm, min_coupling=min_coupling),
                   reference, supervisor, stage)

    def step(self, t, dt, q1, q2, q3, qd1, qd2, qd3, current=0.0):
        """Sample the measurements at ``t`` and compute the outputs held over ``dt``.

        Parameters
        ----------
        t : float
            Sample time, s.
        dt : float
            Sample period (hold time), s (> 0).
        q1, q2, q3 : float
            Measured joint angles, rad.
        qd1, qd2, qd3 : float
            Measured joint speeds, rad/s.
        current : float, optional
            Measured motor current, A (used by the voltage output stage only).

        Returns
        -------
        ControllerOutput

        Raises
        ------
        ValueError
            If a measurement, ``t`` or ``dt`` is not finite, or ``dt`` <= 0.
        """
        q = (q1, q2, q3)
        qd = (qd1, qd2, qd3)
        # One test for the common case; the sum is not finite if any term is not.
        if not math.isfinite(q1 + q2 + q3 + qd1 + qd2 + qd3):
            for name, value in zip(MEASUREMENT_NAMES, q + qd):
                if not math.isfinite(value):
                    raise ValueError(f"measurement {name} = {value!r} is not finite")
        if not (math.isfinite(t) and dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"sample time t = {t!r} and period dt = {dt!r} must be "
                             "finite, dt > 0")
        if self.mode == SUPERVISOR_MODE:
            joint, q_ref, qd_ref, qdd_ref, switched = self.supervisor.update(t, dt, q, qd)
            if switched:
                # θ models the lumped uncertainty of one reduced model; another joint
                # has another one.
                self.law.reset()
        else:
            joint = self.mode
            q_ref, qd_ref, qdd_ref = self.reference.evaluate(t)
        brake2, brake3 = brake_commands(joint)
        e = q[joint - 1] - q_ref
        ed = qd[joint - 1] - qd_ref
        theta = self._theta()
        try:
            f_hat, b_hat = self.nominal_model(joint, q, qd)
        except CouplingSingularityError:
            s, d_hat = self.law.hold(e, ed)
            tau_demand = self.output.tau_demand
            singular = True
            saturated = self.output.saturated
        else:
            s, d_hat, tau_demand, saturated = self.law.control(e, ed, qdd_ref, f_hat,
                                                               b_hat, dt)
            singular = False
        tau1_cmd = tau_demand
        voltage_cmd = (0.0 if self.output_stage is None
                       else self.output_stage.step(dt, tau_demand, current, qd1))
        self.output = ControllerOutput(tau1_cmd, brake2, brake3, s, e, q_ref, d_hat, theta,
                                       singular, tau_demand, saturated, joint, voltage_cmd)
        return self.output

    def preview(self, t, q1, q2, q3, qd1, qd2, qd3):
        """Outputs for a sample at ``t`` without advancing any state (for initialisation).

        Returns
        -------
        ControllerOutput
            Also stored as :attr:`output`, as the held output before the first step.
            A voltage output stage gives its feed-forward voltage (its gains depend on
            the sample period, unknown before the first step).
        """
        state = self.get_state()
        stage, self.output_stage = self.output_stage, None
        # The period only advances state (adaptation, dwell), which is restored below.
        output = self.step(t, 1.0, q1, q2, q3, qd1, qd2, qd3)
        self.output_stage = stage
        if stage is not None:
            output = output._replace(voltage_cmd=stage.feed_forward(qd1))
        self.set_state(state)
        self.output = output
        return output

    def get_state(self):
        """All hidden state (adaptive θ, supervisor, held output), JSON-serialisable."""
        out = self.output._asdict()
        out["theta"] = list(out["theta"])
        return {"law": self.law.get_state(),
                "supervisor": self.supervisor.get_state() if self.supervisor else None,
                "output": out,
                "output_stage": (self.output_stage.get_state() if self.output_stage
                                 else None)}

    def set_state(self, state):
        """Restore the state saved by :meth:`get_state`."""
        self.law.set_state(state["law"])
        if self.supervisor is not None and state["supervisor"] is not None:
            self.supervisor.set_state(state["supervisor"])
        if self.output_stage is not None and state.get("output_stage") is not None:
            self.output_stage.set_state(state["output_stage"])
        out = dict(state["output"])
        out["theta"] = tuple(out["theta"])
        self.output = ControllerOutput(**out)
