"""Time integration of the full arm with brakes, friction, uncertainty and disturbances.

:class:`PassiveArmSimulator` advances the rigid-body model of :mod:`plant.arm` with
fixed-step RK4 (the paper's method). Between events the locking mode of the brakes is
fixed, so the right-hand side is smooth; a brake event inside an internal step (a slipping
joint's speed crossing zero, a locked joint's needed torque reaching the brake's capacity)
is located by root finding on the RK4 step length, and the step is split there.

Brakes (joints 2 and 3)
    A command in [0, 1] gives the holding capacity ``brakeN_capacity * command`` (N·m;
    ``inf`` is an ideal brake). Command 0 releases the joint. An engaged brake on a joint
    at rest locks it when the reaction it must supply is within its capacity; the joint then
    keeps ``q̇ = q̈ = 0`` exactly. Above capacity the joint slips with the kinetic torque
    ``capacity`` opposing its motion, and locks again when its speed crosses zero. A finite
    brake engaged on a moving joint slips until the joint stops; an ideal one stops it at
    once with a plastic impulse (:func:`plant.constrained.locking_velocities`). When both
    brakes are above capacity, the one with the larger ratio needed/capacity slips first
    and the other is checked again.

Payload
    ``payload_mass`` (input of :meth:`PassiveArmSimulator.step`) is added to the
    end-effector mass ``m3``: the tip mass is ``m3 + payload_mass``. The speeds stay
    continuous when it changes (the paper changes the parameter, not a collision).
"""

from __future__ import annotations

import math

from .arm import (ArmParameters, arm_constants, dynamics_terms, joint_positions,
                       kinetic_energy_of, potential_energy_of)
from .constrained import constrained_accelerations, locking_velocities
from .disturbance import Friction, HighFrequencyTorque, RandomTorque, Uncertainty

MAX_EVENTS_PER_STEP = 50
"""Brake events handled inside one internal step before the rest is integrated as is."""

EVENT_TIME_TOLERANCE = 1e-12
"""Event location tolerance, relative to the internal step."""

MAX_LOCATE_ITERATIONS = 100
"""Bound on the root-finding iterations of one event (it converges in about ten)."""

STEP_RATIO_TOLERANCE = 1e-9
"""Relative slack when comparing the communication step with the internal step."""

MAX_INTERNAL_STEPS = 1_000_000
"""Most RK4 steps one :meth:`PassiveArmSimulator.step` may take (about 15 s of work): a
tiny ``internal_step`` or a huge communication step is refused, not run for hours."""

STATE_KEYS = ("q", "qd", "qdd", "locked2", "locked3", "brake2_torque", "brake3_torque",
              "energy", "random_torque", "rng")


def _sign(x):
    return 1.0 if x > 0.0 else -1.0


class PassiveArmSimulator:
    """The three-link passive arm with brakes at joints 2 and 3.

    Parameters
    ----------
    params : ArmParameters
    brake2_capacity, brake3_capacity : float
        Holding torque (N·m) of the fully engaged brakes, >= 0; ``inf`` never slips.
    f_uncertainty, b_uncertainty, uncertainty_period : float
        See :class:`plant.disturbance.Uncertainty`.
    friction_viscous, friction_coulomb, friction_smoothing_speed : float
        See :class:`plant.disturbance.Friction`.
    disturbance_std : float
        Standard deviation (N·m) of the random torque on joint 1.
    disturbance_seed : int
        Seed of that torque.
    hf_disturbance_amplitude, hf_disturbance_frequency : float
        Sinusoidal torque on joint 1, amplitude (N·m) and frequency (Hz).
    internal_step : float
        RK4 step (s), > 0 and <= every communication step.
    """

    def __init__(self, params: ArmParameters = ArmParameters(), *,
                 brake2_capacity: float = math.inf, brake3_capacity: float = math.inf,
                 f_uncertainty: float = 0.0, b_uncertainty: float = 0.0,
                 uncertainty_period: float = 3.0, friction_viscous: float = 0.0,
                 friction_coulomb: float = 0.0, friction_smoothing_speed: float = 0.01,
                 disturbance_std: float = 0.0, disturbance_seed: int = 0,
                 hf_disturbance_amplitude: float = 0.0,
                 hf_disturbance_frequency: float = 25.0, internal_step: float = 1e-3):
        for name, value in (("brake2_capacity", brake2_capacity),
                            ("brake3_capacity", brake3_capacity)):
            if not value >= 0.0:
                raise ValueError(f"{name} = {value!r} must be >= 0 (inf: ideal brake)")
        if not (math.isfinite(internal_step) and internal_step > 0.0):
            raise ValueError(f"internal_step = {internal_step!r} must be finite and > 0")
        self.params = params
        self.brake2_capacity = float(brake2_capacity)
        self.brake3_capacity = float(brake3_capacity)
        self.uncertainty = Uncertainty(f_uncertainty, b_uncertainty, uncertainty_period)
        self.friction = Friction(friction_viscous, friction_coulomb,
                                 friction_smoothing_speed)
        self.random_torque_source = RandomTorque(disturbance_std, disturbance_seed)
        self.hf_torque = HighFrequencyTorque(hf_disturbance_amplitude,
                                             hf_disturbance_frequency)
        self.internal_step = float(internal_step)
        # The hot path reads plain attributes, not the dataclasses.
        self._uncertain = self.uncertainty.active
        self._hf = self.hf_torque.active
        self._rubbing = self.friction.active
        self._random_active = self.random_torque_source.active
        self._time_varying = self._uncertain or self._hf
        self._time_terms_at = math.nan
        # Inputs of the current step.
        self._tau1 = 0.0
        self._payload_mass = 0.0
        self._constants = self._arm_constants(0.0)
        self._cap2 = self._cap3 = 0.0
        self.reset()

    # -- state ---------------------------------------------------------------------------
    def reset(self, q0=(0.0, 0.0, 0.0), qd0=(0.0, 0.0, 0.0)) -> None:
        """Start from angles ``q0`` (rad) and speeds ``qd0`` (rad/s), brakes released.

        The random torque restarts from its seed; the accelerations and brake torques read
        zero until the first step.
        """
        values = [float(v) for v in q0] + [float(v) for v in qd0]
        names = ("q1_0", "q2_0", "q3_0", "qd1_0", "qd2_0", "qd3_0")
        if len(values) != 6:
            raise ValueError(f"q0 = {q0!r}, qd0 = {qd0!r}: need 3 angles and 3 speeds")
        for name, value in zip(names, values):
            if not math.isfinite(value):
                raise ValueError(f"{name} = {value!r} must be finite")
        self._y = tuple(values)  # (q1, q2, q3, qd1, qd2, qd3)
        self._forget_cached_terms()
        self._qdd1 = self._qdd2 = self._qdd3 = 0.0
        self._locked2 = self._locked3 = False
        self._slip_torque2 = self._slip_torque3 = 0.0
        self._slip_dir2 = self._slip_dir3 = 0.0
        self._events_armed = False
        self._brake2_torque = self._brake3_torque = 0.0
        self._random_torque = 0.0
        self.random_torque_source.reset()
        self._payload_mass = 0.0
        self._constants = self._arm_constants(0.0)
        self._energy = self._energy_of(dynamics_terms(*self._y, self._constants))

    def get_state(self) -> dict:
        """Everything the continuation depends on, as a JSON-serialisable dict."""
        return {
            "q": list(self._y[:3]),
            "qd": list(self._y[3:]),
            "qdd": [self._qdd1, self._qdd2, self._qdd3],
            "locked2": self._locked2,
            "locked3": self._locked3,
            "brake2_torque": self._brake2_torque,
            "brake3_torque": self._brake3_torque,
            "energy": self._energy,
            "random_torque": self._random_torque,
            "rng": self.random_torque_source.get_state(),
        }

    def set_state(self, state: dict) -> None:
        """Restore a state from :meth:`get_state`."""
        missing = [k for k in STATE_KEYS if k not in state]
        if missing:
            raise ValueError(f"state is missing {missing}")
        self._y = tuple(float(v) for v in state["q"]) + tuple(float(v) for v in state["qd"])
        self._forget_cached_terms()
        self._qdd1, self._qdd2, self._qdd3 = (float(v) for v in state["qdd"])
        self._locked2 = bool(state["locked2"])
        self._locked3 = bool(state["locked3"])
        self._brake2_torque = float(state["brake2_torque"])
        self._brake3_torque = float(state["brake3_torque"])
        self._energy = float(state["energy"])
        self._random_torque = float(state["random_torque"])
        self.random_torque_source.set_state(state["rng"])

    # -- outputs -------------------------------------------------------------------------
    @property
    def q(self) -> tuple[float, float, float]:
        """Joint angles (rad)."""
        return self._y[:3]

    @property
    def qd(self) -> tuple[float, float, float]:
        """Joint speeds (rad/s)."""
        return self._y[3:]

    @property
    def qdd(self) -> tuple[float, float, float]:
        """Joint accelerations (rad/s2) at the end of the last step, its inputs held."""
        return self._qdd1, self._qdd2, self._qdd3

    @property
    def brake2_torque(self) -> float:
        """Torque (N·m) brake 2 applies to joint 2: reaction when locked, kinetic when
        slipping, 0 when released."""
        return self._brake2_torque

    @property
    def brake3_torque(self) -> float:
        """Torque (N·m) brake 3 applies to joint 3, as :attr:`brake2_torque`."""
        return self._brake3_torque

    @property
    def locked2(self) -> bool:
        """Joint 2 is held by its brake."""
        return self._locked2

    @property
    def locked3(self) -> bool:
        """Joint 3 is held by its brake."""
        return self._locked3

    @property
    def tip(self) -> tuple[float, float]:
        """Tip position ``(x, y)`` (m)."""
        p = self.params
        return joint_positions(*self._y[:3], p.l1, p.l2, p.l3)[4:]

    @property
    def energy(self) -> float:
        """Kinetic plus potential energy (J) with the tip mass of the last step."""
        return self._energy

    # -- stepping ------------------------------------------------------------------------
    def step(self, t: float, dt: float, tau1: float, brake2: float = 0.0,
             brake3: float = 0.0, payload_mass: float = 0.0) -> None:
        """Advance from ``t`` to ``t + dt`` (s) with the inputs held.

        Parameters
        ----------
        t, dt : float
            Start time and communication step (s); ``dt >= internal_step``. Internal steps
            of ``internal_step``, the last one shorter when ``dt`` is not a multiple.
        tau1 : float
            Actuator torque at joint 1 (N·m).
        brake2, brake3 : float
            Brake commands in [0, 1] (0 released, 1 fully engaged); values outside raise
            ``ValueError`` (a command is a duty, not a torque to clip).
        payload_mass : float
            Mass (kg) added to the end-effector, >= 0.
        """
        if not 0.0 < dt < math.inf:
            raise ValueError(f"dt = {dt!r} must be finite and > 0")
        h = self.internal_step
        if dt < h * (1.0 - STEP_RATIO_TOLERANCE):
            raise ValueError(f"internal_step = {h!r} s is larger than the communication "
                             f"step dt = {dt!r} s")
        n_steps = math.ceil(dt / h - STEP_RATIO_TOLERANCE)
        if n_steps > MAX_INTERNAL_STEPS:
            raise ValueError(f"internal_step = {h!r} s would take {n_steps} RK4 steps for "
                             f"this communication step of {dt!r} s (at most "
                             f"{MAX_INTERNAL_STEPS}); use a larger internal_step or "
                             "shorter steps")
        self._set_inputs(t, tau1, brake2, brake3, payload_mass)
        for k in range(n_steps - 1):
            self._internal_step(t + k * h, h)
        self._internal_step(t + (n_steps - 1) * h, dt - (n_steps - 1) * h)
        self._update_outputs(t + dt)
        if not math.isfinite(self._energy):
            raise ValueError(f"the motion diverged by t = {t + dt!r} s: q = {self.q!r}, "
                             f"qd = {self.qd!r} (non-finite energy)")

    def initialize(self, t: float, tau1: float, brake2: float = 0.0, brake3: float = 0.0,
                   payload_mass: float = 0.0) -> None:
        """Apply inputs at time ``t`` (s) without advancing, and compute the outputs.

        The engaged brakes that can hold their joints lock (an ideal brake on a moving joint
        stops it), so the accelerations and brake torques are those of the first step's
        start. Arguments as for :meth:`step`.
        """
        self._set_inputs(t, tau1, brake2, brake3, payload_mass)
        self._y = self._update_modes(t, self._y)
        self._update_outputs(t)

    def _set_inputs(self, t, tau1, brake2, brake3, payload_mass):
        if not (-math.inf < tau1 < math.inf and 0.0 <= brake2 <= 1.0
                and 0.0 <= brake3 <= 1.0 and 0.0 <= payload_mass < math.inf
                and -math.inf < t < math.inf):
            for name, value, ok, requirement in (
                    ("t", t, -math.inf < t < math.inf, "finite"),
                    ("tau1", tau1, -math.inf < tau1 < math.inf, "finite"),
                    ("brake2", brake2, 0.0 <= brake2 <= 1.0, "in [0, 1]"),
                    ("brake3", brake3, 0.0 <= brake3 <= 1.0, "in [0, 1]"),
                    ("payload_mass", payload_mass, 0.0 <= payload_mass < math.inf,
                     "finite and >= 0")):
                if not ok:
                    raise ValueError(f"{name} = {value!r} must be {requirement}")
        self._tau1 = float(tau1)
        if payload_mass != self._payload_mass:
            self._payload_mass = float(payload_mass)
            self._constants = self._arm_constants(self._payload_mass)
            self._forget_cached_terms()
        self._cap2 = self.brake2_capacity * brake2 if brake2 > 0.0 else 0.0
        self._cap3 = self.brake3_capacity * brake3 if brake3 > 0.0 else 0.0

    def _internal_step(self, t, h):
        if self._random_active:
            self._random_torque = self.random_torque_source.draw()
        y = self._update_modes(t, self._y)
        remaining = h
        events = 0
        while True:
            y_end = self._rk4(t, remaining, y)
            if not self._events_armed or events == MAX_EVENTS_PER_STEP:
                break
            event = self._earliest_event(t, remaining, y, y_end)
            if event is None:
                break
            h_event, y = event
            events += 1
            t += h_event
            remaining -= h_event
            y = self._update_modes(t, y)
            if remaining <= EVENT_TIME_TOLERANCE * self.internal_step:
                y_end = y
                break
        self._y = y_end

    def _arm_constants(self, payload_mass):
        p = self.params
        return arm_constants(p.l1, p.l2, p.l3, p.m1, p.m2, p.m3 + payload_mass, p.g_plane)

    def _update_time_terms(self, t):
        """Uncertainty factors and sinusoidal torque at ``t`` (the RK4 stages and the
        outputs share times, so each is computed about twice a step)."""
        self._time_terms_at = t
        self._c_factor, self._tau_factor = self.uncertainty.factors(t)
        self._hf_value = self.hf_torque.torque(t) if self._hf else 0.0

    def _forget_cached_terms(self):
        self._terms_state = self._terms = None

    def _accelerations(self, t, q1, q2, q3, qd1, qd2, qd3, terms=None):
        """``(qdd1, qdd2, qdd3, reaction2, reaction3)`` in the current locking mode.

        ``terms``: :func:`plant.arm.dynamics_terms` at this state, when already known.
        """
        if terms is None:
            terms = dynamics_terms(q1, q2, q3, qd1, qd2, qd3, self._constants)
        m11, m12, m13, m22, m23, m33, c1, c2, c3 = terms
        tau1 = self._tau1 + self._random_torque
        tau2 = self._slip_torque2
        tau3 = self._slip_torque3
        if self._time_varying:
            if t != self._time_terms_at:
                self._update_time_terms(t)
            c_factor = self._c_factor
            c1 *= c_factor
            c2 *= c_factor
            c3 *= c_factor
            tau1 = self._tau1 * self._tau_factor + self._random_torque + self._hf_value
        if self._rubbing:
            # A locked joint does not turn: its friction is zero (and in its reaction).
            friction = self.friction.torque
            tau1 += friction(qd1)
            if not self._locked2:
                tau2 += friction(qd2)
            if not self._locked3:
                tau3 += friction(qd3)
        return constrained_accelerations(m11, m12, m13, m22, m23, m33, tau1 - c1,
                                         tau2 - c2, tau3 - c3, self._locked2,
                                         self._locked3)

    def _rk4(self, t, h, y):
        q1, q2, q3, v1, v2, v3 = y
        acc = self._accelerations
        hh = 0.5 * h
        a1, a2, a3, _, _ = acc(t, q1, q2, q3, v1, v2, v3,
                               self._terms if y is self._terms_state else None)
        u1, u2, u3 = v1 + hh * a1, v2 + hh * a2, v3 + hh * a3
        b1, b2, b3, _, _ = acc(t + hh, q1 + hh * v1, q2 + hh * v2, q3 + hh * v3, u1, u2, u3)
        w1, w2, w3 = v1 + hh * b1, v2 + hh * b2, v3 + hh * b3
        c1, c2, c3, _, _ = acc(t + hh, q1 + hh * u1, q2 + hh * u2, q3 + hh * u3, w1, w2, w3)
        z1, z2, z3 = v1 + h * c1, v2 + h * c2, v3 + h * c3
        d1, d2, d3, _, _ = acc(t + h, q1 + h * w1, q2 + h * w2, q3 + h * w3, z1, z2, z3)
        h6 = h / 6.0
        return (q1 + h6 * (v1 + 2.0 * (u1 + w1) + z1),
                q2 + h6 * (v2 + 2.0 * (u2 + w2) + z2),
                q3 + h6 * (v3 + 2.0 * (u3 + w3) + z3),
                v1 + h6 * (a1 + 2.0 * (b1 + c1) + d1),
                v2 + h6 * (a2 + 2.0 * (b2 + c2) + d2),
                v3 + h6 * (a3 + 2.0 * (b3 + c3) + d3))

    # -- brakes --------------------------------------------------------------------------
    def _update_modes(self, t, y):
        """Decide lock / slip / free for both brakes at state ``y``; return ``y`` (changed
        only by the impulse of an ideal brake engaging on a moving joint)."""
        cap2, cap3 = self._cap2, self._cap3
        if ((cap2 == 0.0 or cap2 == math.inf and self._locked2)
                and (cap3 == 0.0 or cap3 == math.inf and self._locked3)):
            # Released or ideally locked: nothing can change within the step.
            self._locked2 = self._locked2 and cap2 != 0.0
            self._locked3 = self._locked3 and cap3 != 0.0
            self._slip_dir2 = self._slip_dir3 = 0.0
            self._slip_torque2 = self._slip_torque3 = 0.0
            self._events_armed = False
            return y
        impulse = False
        for joint in (2, 3):
            capacity = self._cap2 if joint == 2 else self._cap3
            speed = y[joint + 2]
            locked = self._locked2 if joint == 2 else self._locked3
            slip_dir = 0.0
            if capacity == 0.0:
                locked = False
            elif not locked:
                if speed == 0.0:
                    locked = True
                elif capacity == math.inf:
                    locked = impulse = True
                else:
                    slip_dir = _sign(speed)
            if joint == 2:
                self._locked2, self._slip_dir2 = locked, slip_dir
                self._slip_torque2 = -capacity * slip_dir if slip_dir else 0.0
            else:
                self._locked3, self._slip_dir3 = locked, slip_dir
                self._slip_torque3 = -capacity * slip_dir if slip_dir else 0.0
        if impulse:
            q1, q2, q3, qd1, qd2, qd3 = y
            m = dynamics_terms(q1, q2, q3, qd1, qd2, qd3, self._constants)[:6]
            y = (q1, q2, q3) + locking_velocities(*m, qd1, qd2, qd3, self._locked2,
                                                  self._locked3)
        for _ in range(2):
            excess2 = excess3 = 0.0
            if not (self._holding_finite(2) or self._holding_finite(3)):
                break
            _, _, _, reaction2, reaction3 = self._accelerations(t, *y)
            if self._holding_finite(2):
                excess2 = abs(reaction2) / self._cap2
            if self._holding_finite(3):
                excess3 = abs(reaction3) / self._cap3
            if excess2 <= 1.0 and excess3 <= 1.0:
                break
            if excess2 >= excess3:
                self._locked2, self._slip_dir2 = False, -_sign(reaction2)
                self._slip_torque2 = self._cap2 * _sign(reaction2)
            else:
                self._locked3, self._slip_dir3 = False, -_sign(reaction3)
                self._slip_torque3 = self._cap3 * _sign(reaction3)
        self._events_armed = (self._slip_dir2 != 0.0 or self._slip_dir3 != 0.0
                              or self._holding_finite(2) or self._holding_finite(3))
        return y

    def _holding_finite(self, joint):
        if joint == 2:
            return self._locked2 and self._cap2 < math.inf
        return self._locked3 and self._cap3 < math.inf

    def _armed_events(self):
        """``(kind, joint)`` of the events the current mode can fire."""
        events = []
        for joint, slip_dir in ((2, self._slip_dir2), (3, self._slip_dir3)):
            if slip_dir:
                events.append(("slip", joint))
            elif self._holding_finite(joint):
                events.append(("hold", joint))
        return events

    def _event_value(self, kind, joint, t, y):
        """Event function at time ``t`` and state ``y``; the event fires when it is < 0.

        ``slip``: the slipping joint's speed times its direction of motion. ``hold``: the
        locked joint's capacity minus the magnitude of the reaction it must supply.
        """
        if kind == "slip":
            return (self._slip_dir2 if joint == 2 else self._slip_dir3) * y[joint + 2]
        _, _, _, reaction2, reaction3 = self._accelerations(t, *y)
        if joint == 2:
            return self._cap2 - abs(reaction2)
        return self._cap3 - abs(reaction3)

    def _earliest_event(self, t, h, y, y_end):
        """``(h_event, y_event)`` of the first event in ``(0, h]``, or ``None``."""
        earliest = None
        for kind, joint in self._armed_events():
            value_end = self._event_value(kind, joint, t + h, y_end)
            if value_end >= 0.0:
                continue

            def trial(h_trial, kind=kind, joint=joint):
                y_trial = self._rk4(t, h_trial, y) if h_trial > 0.0 else y
                return self._event_value(kind, joint, t + h_trial, y_trial), y_trial

            h_event, y_event = _locate_crossing(trial, h, value_end, y_end,
                                                EVENT_TIME_TOLERANCE * self.internal_step)
            if kind == "slip":
                # The joint stops here; _update_modes then locks it or reverses the slip.
                y_event = y_event[:joint + 2] + (0.0,) + y_event[joint + 3:]
            if earliest is None or h_event < earliest[0]:
                earliest = (h_event, y_event)
        return earliest

    def _update_outputs(self, t):
        y = self._y
        terms = dynamics_terms(*y, self._constants)
        # The next step's first RK4 stage is at this state: reuse the terms there.
        self._terms_state, self._terms = y, terms
        (self._qdd1, self._qdd2, self._qdd3, reaction2,
         reaction3) = self._accelerations(t, *y, terms)
        self._brake2_torque = reaction2 if self._locked2 else self._slip_torque2
        self._brake3_torque = reaction3 if self._locked3 else self._slip_torque3
        self._energy = self._energy_of(terms)

    def _energy_of(self, terms):
        return (kinetic_energy_of(*terms[:6], *self._y[3:])
                + potential_energy_of(*self._y[:3], self._constants))


def _locate_crossing(g, h_end, g_end, y_end, tolerance):
    """First root of an event function on ``(0, h_end]`` by the Illinois method.

    ``g(h)`` returns ``(value, state)``; ``value >= 0`` at 0 and ``g_end < 0`` at ``h_end``.
    Returns the step length just past the crossing (where ``value < 0``) and its state.
    """
    lo, (g_lo, _) = 0.0, g(0.0)
    hi, g_hi, y_hi = h_end, g_end, y_end
    if g_lo <= 0.0:
        # On the boundary at the start: move lo to where the event function is positive.
        for _ in range(60):
            mid = 0.5 * hi
            g_mid, y_mid = g(mid)
            if g_mid > 0.0:
                lo, g_lo = mid, g_mid
                break
            hi, g_hi, y_hi = mid, g_mid, y_mid
        else:
            return hi, y_hi
    side = 0
    for _ in range(MAX_LOCATE_ITERATIONS):
        if hi - lo <= tolerance:
            break
        x = hi - g_hi * (hi - lo) / (g_hi - g_lo)
        if not lo < x < hi:
            x = 0.5 * (lo + hi)
        g_x, y_x = g(x)
        if g_x < 0.0:
            hi, g_hi, y_hi = x, g_x, y_x
            if side == -1:
                g_lo *= 0.5
            side = -1
        else:
            lo, g_lo = x, g_x
            if side == 1:
                g_hi *= 0.5
            side = 1
    return hi, y_hi
