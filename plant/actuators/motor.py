"""Datasheet constants of a joint-1 drive: brushed DC servo motor and gearbox.

The default, :data:`RE40_HD160`, is a 48 V, 150 W graphite-brushed DC servo of the
maxon RE 40 class (catalogue-style constants, rounded) behind a harmonic-drive-like gear of
ratio 160 (size-20 class: efficiency ~0.75, torsional stiffness ~2.5e4 N·m/rad, no
backlash). Sizing for the arm's joint 1: the joint gets η N k_t = 7.24 N·m per ampere, so
the drive's peak current of 12 A gives 86.8 N·m, above the paper scenario's controller
torque limit of 50 N·m, and the rated 3.2 A 23 N·m continuously; the no-load joint speed at
48 V is V/(k_e N) = 5.0 rad/s, far above the joint speeds of the paper scenario. (Measured:
that scenario's torque peaks at 7.2 N·m during CSMC's reaching phase and is ~1-3 N·m while
tracking, so this drive has ample margin; its gear friction, 0.8 N·m, is of the order of
the tracking torque.)
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from ..parameters import Parameter, check_fields, declared, parameters_of


@dataclass(frozen=True)
class MotorParameters:
    """A permanent-magnet DC motor, its drive's limits and its gearbox.

    Parameters
    ----------
    resistance : float
        Terminal resistance R (Ohm), > 0.
    inductance : float
        Terminal inductance L (H), > 0.
    torque_constant : float
        k_t (N·m/A), > 0.
    back_emf_constant : float
        k_e (V·s/rad), > 0 (equal to k_t in SI units for an ideal machine).
    rotor_inertia : float
        J_m, motor rotor inertia (kg·m2), > 0; the joint sees J_m N².
    gear_ratio : float
        N (motor speed / joint speed), > 0.
    gear_efficiency : float
        η in (0, 1]: the joint gets η N k_t i (in both power directions).
    voltage_max : float
        Supply voltage (V), > 0: the terminal voltage is clipped to ±voltage_max.
    current_max : float
        Peak current of the drive (A), > 0.
    current_rated : float
        Continuous (rated) current (A), > 0; reported, not enforced.
    friction_coulomb : float
        Coulomb friction of motor and gear referred to the joint (N·m), >= 0.
    friction_viscous : float
        Viscous friction referred to the joint (N·m·s/rad), >= 0.
    gear_stiffness : float
        Torsional stiffness of the gear at the joint (N·m/rad), > 0.
    gear_damping : float
        Structural damping of the gear at the joint (N·m·s/rad), >= 0.
    backlash : float
        Total backlash of the gear at the joint (rad), >= 0.
    """

    resistance: float = declared(Parameter.positive, 1.16, "Ohm", "terminal resistance R")
    inductance: float = declared(Parameter.positive, 0.33e-3, "H", "terminal inductance L")
    torque_constant: float = declared(Parameter.positive, 60.3e-3, "N.m/A", "motor torque constant k_t")
    back_emf_constant: float = declared(Parameter.positive, 60.3e-3, "V.s/rad",
                                        "motor back-EMF constant k_e")
    rotor_inertia: float = declared(Parameter.positive, 142e-7, "kg.m2",
                                    "motor rotor inertia J_m (joint sees J_m N^2)")
    gear_ratio: float = declared(Parameter.positive, 160.0, "1",
                                 "gear ratio N (motor speed / joint speed)")
    gear_efficiency: float = declared(Parameter.bounded, 0.75, "1",
                                      "gear efficiency eta (joint torque eta N k_t i)",
                                      low=0.0, high=1.0, low_open=True)
    voltage_max: float = declared(Parameter.positive, 48.0, "V", "supply voltage: terminal voltage "
                                  "limited to +-voltage_max")
    current_max: float = declared(Parameter.positive, 12.0, "A", "peak current limit of the drive")
    current_rated: float = declared(Parameter.positive, 3.2, "A",
                                    "rated continuous current (reported only)")
    friction_coulomb: float = declared(Parameter.non_negative, 0.8, "N.m",
                                       "Coulomb friction of motor and gear at the joint")
    friction_viscous: float = declared(Parameter.non_negative, 0.5, "N.m.s/rad",
                                       "viscous friction of motor and gear at the joint")
    gear_stiffness: float = declared(Parameter.positive, 2.5e4, "N.m/rad",
                                     "torsional stiffness of the gear at the joint")
    gear_damping: float = declared(Parameter.non_negative, 5.0, "N.m.s/rad",
                                   "structural damping of the gear at the joint")
    backlash: float = declared(Parameter.non_negative, 0.0, "rad", "total gear backlash at the joint")

    def __post_init__(self):
        check_fields(self)

    @property
    def torque_per_ampere(self) -> float:
        """η N k_t, the joint torque per ampere (N·m/A)."""
        return self.gear_efficiency * self.gear_ratio * self.torque_constant

    @property
    def back_emf_per_joint_speed(self) -> float:
        """k_e N, the back-EMF per joint speed (V·s/rad)."""
        return self.back_emf_constant * self.gear_ratio

    @property
    def reflected_inertia(self) -> float:
        """J_m N², the rotor inertia seen at the joint (kg·m2)."""
        return self.rotor_inertia * self.gear_ratio ** 2

    @property
    def electrical_time_constant(self) -> float:
        """L / R (s)."""
        return self.inductance / self.resistance

    @property
    def gear_natural_frequency(self) -> float:
        """sqrt(stiffness / J_m N²), the rotor-on-gear mode with the joint held (rad/s)."""
        return math.sqrt(self.gear_stiffness / self.reflected_inertia)

    def stall_torque(self, voltage: float) -> float:
        """Steady joint torque with the joint held (N·m), at a terminal voltage (V).

        The current is V/R limited to the drive's peak current; the rotor is at rest, so
        only static friction could act, and it is indeterminate: this is the value without
        Coulomb friction.
        """
        current = max(-self.current_max, min(self.current_max, voltage / self.resistance))
        return self.torque_per_ampere * current

    def no_load_speed(self, voltage: float) -> float:
        """Steady joint speed with no load torque (rad/s), at a terminal voltage > 0 (V).

        Torque balance η N k_t (V - k_e N ω)/R = τ_c + b ω (current below the limit).
        """
        drive = self.torque_per_ampere * voltage / self.resistance - self.friction_coulomb
        damping = (self.torque_per_ampere * self.back_emf_per_joint_speed / self.resistance
                   + self.friction_viscous)
        return max(0.0, drive / damping)

    def as_dict(self) -> dict[str, float]:
        """The parameters by name."""
        return asdict(self)


MOTOR_PARAMETERS = parameters_of(MotorParameters)
"""The motor's declared parameters (name, default, unit, meaning, range)."""

RE40_HD160 = MotorParameters()
"""48 V, 150 W brushed DC servo (maxon RE 40 class) with a ratio-160 harmonic-drive-like gear."""
