"""Voltage-driven permanent-magnet DC motor with a compliant gearbox on joint 1.

States, all referred to the joint (motor angle and speed divided by N): armature current
``i`` (A), rotor angle ``theta`` (rad) and speed ``omega_r`` (rad/s). With the terminal
voltage V, the joint angle q and speed ω:

    L di/dt        = V - R i - k_e N omega_r
    J_m N² ω̇_r     = η N k_t i - τ_c sgn(omega_r) - b omega_r - tau
    tau            = k_g dz(theta - q) + c_g (omega_r - ω)     (in contact, else 0)

``dz`` is the backlash dead zone of total width ``backlash``; ``tau`` is the torque the
gear applies to joint 1. The rotor inertia thus reaches the arm through a compliant gear
inside the actuator, so the plant needs no extra parameter and gear elasticity and
backlash come with it.

Non-linear saturation, as a current-limiting drive does it: the terminal voltage is the
command clipped to ±V_max, and, where that voltage would drive |i| past ``current_max``
within a substep, the drive lowers the voltage to the value that lands i exactly on the
limit (cycle-by-cycle current limiting).

Integration: each step is split into substeps of at most ``max_substep``. Over a substep
the voltage, the joint speed ω (the joint moves as q + ω t), the Coulomb friction's sign
and the contact state of the backlash are held; the model is then linear in
x = (i, theta - q, omega_r) with constant inputs u = (V, ω, τ_offset), and is advanced by
its exact discretisation x⁺ = Ad x + Bd u (matrix exponential, computed once per substep
length and contact state; the mean current over the substep, for the electrical energy,
comes from the same exponential). The electrical time constant L/R = 0.28 ms and the
rotor-on-gear mode (262 rad/s) thus need no small substeps; the substeps only resolve the
non-linearities. Coulomb friction sticks the rotor (Karnopp) when the other torques are
below τ_c at rest, and stops it at zero instead of reversing within a substep.

Outputs: ``tau`` and ``current`` at the end of the step; ``voltage`` the mean terminal
voltage and ``power`` the mean electrical power V i over the step (so ∫ P dt is the sum of
``power`` times the step).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from ..parameters import Parameter
from .base import Actuator, Signal
from .motor import MOTOR_PARAMETERS, RE40_HD160, MotorParameters

MAX_SUBSTEP = Parameter.positive("max_substep", 5e-4, "s", "longest internal substep")
MAX_SUBSTEPS = 1_000_000
"""Most substeps one step may take (a tiny ``max_substep`` is refused, not run for hours)."""
MAX_CACHED_STEPS = 64
"""Distinct step lengths whose discretisation is kept (a host varying every step)."""


class DCMotor(Actuator):
    """Voltage-driven DC motor and compliant gear (module docstring).

    Parameters
    ----------
    motor : MotorParameters, optional
        Motor, drive and gear constants (default :data:`RE40_HD160`).
    max_substep : float, optional
        Longest internal substep (s), > 0.
    """

    parameters = (*MOTOR_PARAMETERS, MAX_SUBSTEP)
    command = Signal("command", "V", "terminal voltage command")
    notes = {"tau": "the gear's torque", "current": "armature current",
             "voltage": "mean terminal voltage over the last step",
             "power": "mean electrical power over the last step"}

    def __init__(self, motor: MotorParameters = RE40_HD160,
                 max_substep: float = MAX_SUBSTEP.default):
        super().__init__()
        self.motor = motor
        self.max_substep = MAX_SUBSTEP.check(max_substep, "DCMotor")
        self._substeps_cache: dict[float, tuple] = {}
        self.i = 0.0
        self.theta = 0.0
        self.omega_r = 0.0

    def initialize(self, command, omega, q):
        """Rotor at rest relative to the joint (no gear deflection), no current."""
        self.check_inputs(1.0, command, omega, q)
        self.i = 0.0
        self.theta = q
        self.omega_r = omega
        self.tau = 0.0
        self.current = 0.0
        self.voltage = 0.0
        self.power = 0.0

    def linear_model(self, in_contact: bool) -> tuple[np.ndarray, np.ndarray]:
        """Continuous (A, B) of x = (i, theta - q, omega_r), u = (V, ω, τ_offset).

        ``τ_offset`` is the torque held over a substep that opposes the rotor besides the
        linear terms: Coulomb friction τ_c sgn(omega_r) and, in contact, -k_g (±backlash/2).
        """
        m = self.motor
        L, J = m.inductance, m.reflected_inertia
        k, c = (m.gear_stiffness, m.gear_damping) if in_contact else (0.0, 0.0)
        a = np.array([[-m.resistance / L, 0.0, -m.back_emf_per_joint_speed / L],
                      [0.0, 0.0, 1.0],
                      [m.torque_per_ampere / J, -k / J, -(m.friction_viscous + c) / J]])
        b = np.array([[1.0 / L, 0.0, 0.0],
                      [0.0, -1.0, 0.0],
                      [0.0, c / J, -1.0 / J]])
        return a, b

    def discretize(self, h: float, in_contact: bool) -> tuple[np.ndarray, ...]:
        """Exact (Ad, Bd) over a substep ``h`` and the rows (Gx, Gu) of ∫ x dt over it.

        One matrix exponential of [[A, B, 0], [0, 0, 0], [I, 0, 0]] h (Van Loan) gives all
        four.
        """
        a, b = self.linear_model(in_contact)
        z = np.zeros((9, 9))
        z[0:3, 0:3], z[0:3, 3:6], z[6:9, 0:3] = a, b, np.eye(3)
        e = expm(z * h)
        return e[0:3, 0:3], e[0:3, 3:6], e[6:9, 0:3], e[6:9, 3:6]

    def _substeps(self, dt):
        """Substep count and length, and the flattened (Ad, Bd, Gx[0], Gu[0]) in contact
        and out of contact, for a step ``dt``."""
        # Callers that pass t_{k+1} - t_k vary dt in its last bits; one cache entry per step
        # length, not per rounding of it.
        key = round(dt, 12)
        cached = self._substeps_cache.get(key)
        if cached is None:
            n = max(1, math.ceil(dt / self.max_substep - 1e-9))
            if n > MAX_SUBSTEPS:
                raise ValueError(f"DCMotor: max_substep = {self.max_substep!r} s would take "
                                 f"{n} substeps for a step of {dt!r} s (at most "
                                 f"{MAX_SUBSTEPS}); use a larger max_substep or shorter "
                                 "steps")
            if len(self._substeps_cache) >= MAX_CACHED_STEPS:
                self._substeps_cache.clear()
            h = dt / n
            modes = tuple(tuple(float(v) for v in
                                np.concatenate([ad.ravel(), bd.ravel(), gx[0], gu[0]]))
                          for ad, bd, gx, gu in (self.discretize(h, True),
                                                 self.discretize(h, False)))
            decay = math.exp(-h * self.motor.resistance / self.motor.inductance)
            cached = (n, h, modes, decay)
            self._substeps_cache[key] = cached
        return cached

    def gear_torque(self, theta, omega_r, q, omega):
        """Torque (N·m) the gear applies to the joint at a rotor and joint state."""
        m = self.motor
        deflection = theta - q
        half = 0.5 * m.backlash
        if deflection > half:
            deflection -= half
        elif deflection < -half:
            deflection += half
        else:
            return 0.0
        return m.gear_stiffness * deflection + m.gear_damping * (omega_r - omega)

    def step(self, t, dt, command, omega, q):
        self.check_inputs(dt, command, omega, q)
        m = self.motor
        n, h, (contact, free), decay = self._substeps(dt)
        v_max, i_max, resistance = m.voltage_max, m.current_max, m.resistance
        half_gap, spring = 0.5 * m.backlash, m.gear_stiffness
        coulomb, torque_gain = m.friction_coulomb, m.torque_per_ampere
        v_cmd = max(-v_max, min(v_max, command))
        i, theta, omega_r = self.i, self.theta, self.omega_r
        energy = volt_seconds = 0.0
        rows = None
        for k in range(n):
            q_k = q + omega * (k * h)
            d = theta - q_k
            if d > half_gap or half_gap == 0.0:
                mode, offset = contact, -spring * half_gap
            elif d < -half_gap:
                mode, offset = contact, spring * half_gap
            else:
                mode, offset = free, 0.0
            if mode is not rows:
                rows = mode
                (a0, a1, a2, a3, a4, a5, a6, a7, a8, b0, b1, b2, b3, b4, b5, b6, b7, b8,
                 g0, g1, g2, u0, u1, u2) = rows
            if omega_r != 0.0:
                friction = math.copysign(coulomb, omega_r)
            else:
                driving = torque_gain * i - self.gear_torque(theta, 0.0, q_k, omega)
                if abs(driving) <= coulomb:
                    # Stuck rotor (static friction holds): only the current moves,
                    # exactly, without back-EMF.
                    gain = (1.0 - decay) / resistance
                    v = v_cmd
                    i_end = v * gain + i * decay
                    if abs(i_end) > i_max:
                        v = max(-v_max, min(v_max, (math.copysign(i_max, i_end)
                                                    - i * decay) / gain))
                        i_end = v * gain + i * decay
                    i_inf = v / resistance
                    energy += v * (i_inf * h + (i - i_inf) * (1.0 - decay)
                                   * m.electrical_time_constant)
                    volt_seconds += v * h
                    i = i_end
                    continue
                friction = math.copysign(coulomb, driving)
            tau_in = friction + offset
            # i_end = free_i + b0 V is linear in V: the current limit is solved exactly.
            free_i = a0 * i + a1 * d + a2 * omega_r + b1 * omega + b2 * tau_in
            v = v_cmd
            i_end = free_i + b0 * v
            if abs(i_end) > i_max:
                v = max(-v_max, min(v_max, (math.copysign(i_max, i_end) - free_i) / b0))
                i_end = free_i + b0 * v
            d_end = a3 * i + a4 * d + a5 * omega_r + b3 * v + b4 * omega + b5 * tau_in
            w_end = a6 * i + a7 * d + a8 * omega_r + b6 * v + b7 * omega + b8 * tau_in
            energy += v * (g0 * i + g1 * d + g2 * omega_r + u0 * v + u1 * omega
                           + u2 * tau_in)
            volt_seconds += v * h
            if w_end * omega_r < 0.0:
                # Stop at zero (Karnopp) instead of reversing with the wrong friction sign.
                w_end = 0.0
            i, omega_r = i_end, w_end
            theta = d_end + q_k + omega * h
        self.i, self.theta, self.omega_r = i, theta, omega_r
        self.current = i
        self.tau = self.gear_torque(theta, omega_r, q + omega * dt, omega)
        self.voltage = volt_seconds / dt
        self.power = energy / dt

    @classmethod
    def from_values(cls, values):
        motor = MotorParameters(**{p.name: values[p.name] for p in MOTOR_PARAMETERS})
        return cls(motor, max_substep=values["max_substep"])

    def get_state(self):
        return {**self.output_values(), "i": self.i, "theta": self.theta,
                "omega_r": self.omega_r}

    def set_state(self, state):
        super().set_state(state)
        self.i = float(state["i"])
        self.theta = float(state["theta"])
        self.omega_r = float(state["omega_r"])
