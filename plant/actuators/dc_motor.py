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

Integration: each step is split into substeps h no longer than ``max_substep`` and
0.1 / sqrt(k_g / J_m N²) (so the gear mode is resolved at any communication step). Over a
substep V and omega_r are held, so the current equation is linear in i and is advanced by
its exact exponential solution, i(h) = i∞ + (i - i∞) exp(-h R/L), i∞ = (V - k_e N ω_r)/R
(L/R = 0.28 ms is far below the step: no stiffness problem). The rotor is advanced by
semi-implicit Euler with the substep's mean current; Coulomb friction sticks the rotor
(Karnopp) when it would reverse within a substep and the other torques are below τ_c.
Between the arm's samples the joint moves as q + ω (t - t_k).

Outputs: ``tau`` and ``current`` at the end of the step; ``voltage`` the mean terminal
voltage and ``power`` the mean electrical power V i over the step (so ∫ P dt is the sum of
``power`` times the step).
"""

from __future__ import annotations

import math

from plant.actuators.base import Actuator, positive
from plant.actuators.motor import RE40_HD160, MotorParameters

# Phase of the rotor-on-gear mode per substep: at 0.1 rad semi-implicit Euler's frequency
# error is (0.1)²/24 = 0.04 %.
GEAR_MODE_RAD_PER_SUBSTEP = 0.1


class DCMotor(Actuator):
    """Voltage-driven DC motor and compliant gear (module docstring).

    Parameters
    ----------
    motor : MotorParameters, optional
        Motor, drive and gear constants (default :data:`RE40_HD160`).
    max_substep : float, optional
        Longest internal substep (s), > 0.
    """

    def __init__(self, motor: MotorParameters = RE40_HD160, max_substep: float = 2.5e-4):
        super().__init__()
        self.motor = motor
        self.max_substep = min(positive("DCMotor", "max_substep", max_substep),
                               GEAR_MODE_RAD_PER_SUBSTEP / motor.gear_natural_frequency)
        m = motor
        self._r_over_l = m.resistance / m.inductance
        self._substeps_cache: dict[float, tuple[int, float, float, float]] = {}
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

    def _substeps(self, dt):
        """Number of substeps, their length, exp(-h R/L) and the mean-current factor."""
        cached = self._substeps_cache.get(dt)
        if cached is None:
            n = max(1, math.ceil(dt / self.max_substep - 1e-9))
            h = dt / n
            x = h * self._r_over_l
            decay = math.exp(-x)
            cached = (n, h, decay, -math.expm1(-x) / x)
            self._substeps_cache[dt] = cached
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
        n, h, decay, mean_factor = self._substeps(dt)
        R, v_max, i_max = m.resistance, m.voltage_max, m.current_max
        emf_gain, torque_gain = m.back_emf_per_joint_speed, m.torque_per_ampere
        inertia = m.reflected_inertia
        coulomb, viscous = m.friction_coulomb, m.friction_viscous
        stiffness, damping, half_gap = m.gear_stiffness, m.gear_damping, 0.5 * m.backlash
        v_cmd = max(-v_max, min(v_max, command))
        i, theta, omega_r = self.i, self.theta, self.omega_r
        energy = 0.0
        volt_seconds = 0.0
        for k in range(n):
            q_joint = q + omega * (k * h)
            emf = emf_gain * omega_r
            v = v_cmd
            i_end = (v - emf) / R * (1.0 - decay) + i * decay
            if abs(i_end) > i_max:
                # Current limiting: the voltage that ends the substep on the limit.
                i_end = math.copysign(i_max, i_end)
                v = max(-v_max, min(v_max, emf + R * (i_end - i * decay) / (1.0 - decay)))
                i_end = (v - emf) / R * (1.0 - decay) + i * decay
            i_inf = (v - emf) / R
            i_mean = i_inf + (i - i_inf) * mean_factor
            energy += v * i_mean * h
            volt_seconds += v * h
            i = i_end
            # Gear torque inline (self.gear_torque): this loop is the hot path.
            deflection = theta - q_joint
            if deflection > half_gap:
                gear = stiffness * (deflection - half_gap) + damping * (omega_r - omega)
            elif deflection < -half_gap:
                gear = stiffness * (deflection + half_gap) + damping * (omega_r - omega)
            else:
                gear = 0.0
            driving = torque_gain * i_mean - gear
            if omega_r != 0.0:
                new = omega_r + h * (driving - viscous * omega_r
                                     - math.copysign(coulomb, omega_r)) / inertia
                # Stop at zero (Karnopp) instead of reversing within one substep.
                if new * omega_r < 0.0 and abs(driving) <= coulomb:
                    new = 0.0
            elif abs(driving) > coulomb:
                new = h * (driving - math.copysign(coulomb, driving)) / inertia
            else:
                new = 0.0
            omega_r = new
            theta += h * omega_r
        self.i, self.theta, self.omega_r = i, theta, omega_r
        self.current = i
        self.tau = self.gear_torque(theta, omega_r, q + omega * dt, omega)
        self.voltage = volt_seconds / dt
        self.power = energy / dt

    def get_state(self):
        return {**self.outputs(), "i": self.i, "theta": self.theta, "omega_r": self.omega_r}

    def set_state(self, state):
        super().set_state(state)
        self.i = float(state["i"])
        self.theta = float(state["theta"])
        self.omega_r = float(state["omega_r"])
