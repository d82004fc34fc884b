"""Rigid-body model of the planar three-link passive arm (paper eq. 2.1-2.2).

Massless links of lengths ``l1, l2, l3``; point masses ``m1`` at joint 2, ``m2`` at joint 3
and ``m3`` (end-effector + payload) at the tip. ``q1`` is the absolute angle of link 1,
``q2`` and ``q3`` are relative joint angles. Gravity ``g`` acts in the plane of motion
along -y with the magnitude ``g * sin(inclination)``: inclination 0 is a horizontal plane
(gravity has no effect), pi/2 a vertical one.

The equations of motion are ``M(q) q̈ + c(q, q̇) = τ`` with ``c`` the sum of the
Coriolis/centripetal and gravity vectors. :func:`dynamics_terms` is the one implementation
of ``M`` and ``c`` (plain floats, used by the integrator's hot path); the array functions
wrap it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .parameters import Parameter, check_fields, declared, parameters_of


@dataclass(frozen=True)
class ArmParameters:
    """Geometry, masses and gravity of the arm.

    Parameters
    ----------
    l1, l2, l3 : float
        Link lengths (m), > 0.
    m1, m2, m3 : float
        Point masses (kg) at joint 2, joint 3 and the tip, > 0. ``m3`` is the end-effector;
        a payload is added to it by the simulator.
    g : float
        Gravitational acceleration (m/s2), >= 0.
    inclination : float
        Angle (rad) between the plane of motion and the horizontal; the in-plane gravity is
        ``g * sin(inclination)``.
    """

    l1: float = declared(Parameter.positive, 1.51, "m", "length of link 1")
    l2: float = declared(Parameter.positive, 1.3, "m", "length of link 2")
    l3: float = declared(Parameter.positive, 1.2, "m", "length of link 3")
    m1: float = declared(Parameter.positive, 1.0, "kg", "brake mass at joint 2")
    m2: float = declared(Parameter.positive, 0.75, "kg", "brake mass at joint 3")
    m3: float = declared(Parameter.positive, 0.65, "kg", "end-effector mass at the tip, without payload")
    g: float = declared(Parameter.non_negative, 9.81, "m/s2", "gravitational acceleration")
    inclination: float = declared(Parameter.finite, 0.0, "rad", "plane of motion against the "
                                  "horizontal; in-plane gravity g sin(inclination)")

    def __post_init__(self):
        check_fields(self)

    @property
    def g_plane(self) -> float:
        """In-plane gravitational acceleration ``g * sin(inclination)`` (m/s2)."""
        return self.g * math.sin(self.inclination)


ARM_PARAMETERS = parameters_of(ArmParameters)
"""The arm's declared parameters (name, default, unit, meaning, range)."""


def arm_constants(l1, l2, l3, m1, m2, m3, g_plane):
    """The configuration-independent products :func:`dynamics_terms` needs.

    Parameters
    ----------
    l1, l2, l3, m1, m2, m3 : float
        Link lengths (m) and point masses (kg).
    g_plane : float
        In-plane gravity (m/s2), see :attr:`ArmParameters.g_plane`.

    Returns
    -------
    tuple of float
        ``(k2, k23, k3, m33, m22_0, m11_0, g1, g2, g3)`` with ``k2 = l1 l2 (m2 + m3)``,
        ``k23 = l1 l3 m3``, ``k3 = l2 l3 m3`` (kg·m2), ``m33 = m3 l3²``,
        ``m22_0 = (m2 + m3) l2² + m3 l3²``, ``m11_0 = (m1 + m2 + m3) l1²`` (kg·m2) and the
        gravity moments ``g1 = g_plane (m1 + m2 + m3) l1``, ``g2 = g_plane (m2 + m3) l2``,
        ``g3 = g_plane m3 l3`` (N·m).
    """
    m33 = m3 * l3 * l3
    return (l1 * l2 * (m2 + m3), l1 * l3 * m3, l2 * l3 * m3, m33,
            (m2 + m3) * l2 * l2 + m33, (m1 + m2 + m3) * l1 * l1,
            g_plane * (m1 + m2 + m3) * l1, g_plane * (m2 + m3) * l2, g_plane * m3 * l3)


def dynamics_terms(q1, q2, q3, qd1, qd2, qd3, constants):
    """Entries of ``M(q)`` and ``c(q, q̇)`` in plain floats.

    Parameters
    ----------
    q1, q2, q3 : float
        Joint angles (rad).
    qd1, qd2, qd3 : float
        Joint speeds (rad/s).
    constants : tuple
        From :func:`arm_constants`.

    Returns
    -------
    tuple of float
        ``(m11, m12, m13, m22, m23, m33, c1, c2, c3)``; ``M`` is symmetric.

    Notes
    -----
    With the constants of :func:`arm_constants` and the absolute link speeds ``w1 = q̇1``,
    ``w12 = q̇1 + q̇2``, ``w123 = q̇1 + q̇2 + q̇3``::

        m33 = m3 l3²
        m23 = m33 + k3 cos q3
        m13 = m23 + k23 cos(q2 + q3)
        m22 = (m2 + m3) l2² + m3 l3² + 2 k3 cos q3
        m12 = m22 + k2 cos q2 + k23 cos(q2 + q3)
        m11 = m12 + (m1 + m2 + m3) l1² + k2 cos q2 + k23 cos(q2 + q3)
        c3 = k23 sin(q2 + q3) w1² + k3 sin q3 w12² + G3
        c2 = (k2 sin q2 + k23 sin(q2 + q3)) w1² - k3 sin q3 (w123² - w12²) + G2
        c1 = -k2 sin q2 (w12² - w1²) - k23 sin(q2 + q3) (w123² - w1²)
             - k3 sin q3 (w123² - w12²) + G1
        G3 = g3 cos(q1 + q2 + q3)
        G2 = G3 + g2 cos(q1 + q2)
        G1 = G2 + g1 cos q1
    """
    k2, k23, k3, m33, m22_0, m11_0, g1, g2, g3 = constants
    q23 = q2 + q3
    k2_cos2 = k2 * math.cos(q2)
    k3_cos3 = k3 * math.cos(q3)
    k23_cos23 = k23 * math.cos(q23)
    h2 = k2 * math.sin(q2)
    h23 = k23 * math.sin(q23)
    h3 = k3 * math.sin(q3)

    m23 = m33 + k3_cos3
    m13 = m23 + k23_cos23
    m22 = m22_0 + 2.0 * k3_cos3
    m12 = m22 + k2_cos2 + k23_cos23
    m11 = m12 + m11_0 + k2_cos2 + k23_cos23

    w1_sq = qd1 * qd1
    w12 = qd1 + qd2
    w12_sq = w12 * w12
    w123 = w12 + qd3
    w123_sq = w123 * w123
    h3_outer = h3 * (w123_sq - w12_sq)
    c3 = h23 * w1_sq + h3 * w12_sq
    c2 = (h2 + h23) * w1_sq - h3_outer
    c1 = -h2 * (w12_sq - w1_sq) - h23 * (w123_sq - w1_sq) - h3_outer
    if g3 != 0.0:
        q12 = q1 + q2
        gravity3 = g3 * math.cos(q12 + q3)
        gravity2 = gravity3 + g2 * math.cos(q12)
        c3 += gravity3
        c2 += gravity2
        c1 += gravity2 + g1 * math.cos(q1)
    return m11, m12, m13, m22, m23, m33, c1, c2, c3


def kinetic_energy_of(m11, m12, m13, m22, m23, m33, qd1, qd2, qd3):
    """Kinetic energy ``q̇ᵀ M q̇ / 2`` (J) from the entries of ``M``, in plain floats."""
    return (0.5 * (m11 * qd1 * qd1 + m22 * qd2 * qd2 + m33 * qd3 * qd3)
            + m12 * qd1 * qd2 + m13 * qd1 * qd3 + m23 * qd2 * qd3)


def potential_energy_of(q1, q2, q3, constants):
    """Potential energy (J) in plain floats, zero with every mass on the x axis.

    ``V = g1 sin q1 + g2 sin(q1 + q2) + g3 sin(q1 + q2 + q3)`` with the gravity moments of
    :func:`arm_constants` (so that ``∂V/∂q`` is the gravity part of ``c``).
    """
    g1, g2, g3 = constants[6:]
    if g3 == 0.0:
        # No in-plane gravity (g3 = 0 only if g_plane = 0, the masses being > 0).
        return 0.0
    q12 = q1 + q2
    return g1 * math.sin(q1) + g2 * math.sin(q12) + g3 * math.sin(q12 + q3)


def _terms(q, qd, params: ArmParameters):
    q1, q2, q3 = (float(v) for v in q)
    qd1, qd2, qd3 = (float(v) for v in qd)
    return dynamics_terms(q1, q2, q3, qd1, qd2, qd3, constants_of(params))


def constants_of(params: ArmParameters) -> tuple:
    """:func:`arm_constants` of a parameter set."""
    return arm_constants(params.l1, params.l2, params.l3, params.m1, params.m2, params.m3,
                         params.g_plane)


def mass_matrix(q, params: ArmParameters) -> np.ndarray:
    """Mass matrix ``M(q)`` (kg·m2), shape (3, 3)."""
    m11, m12, m13, m22, m23, m33, _, _, _ = _terms(q, (0.0, 0.0, 0.0), params)
    return np.array([[m11, m12, m13], [m12, m22, m23], [m13, m23, m33]])


def bias_vector(q, qd, params: ArmParameters) -> np.ndarray:
    """Coriolis/centripetal plus gravity vector ``c(q, q̇)`` (N·m), shape (3,)."""
    return np.array(_terms(q, qd, params)[6:])


def joint_positions(q1, q2, q3, l1, l2, l3):
    """Plane coordinates (m) of joint 2, joint 3 and the tip in plain floats.

    Returns
    -------
    tuple of float
        ``(x2, y2, x3, y3, x_tip, y_tip)``, joint 1 at the origin.
    """
    a12 = q1 + q2
    a123 = a12 + q3
    x2 = l1 * math.cos(q1)
    y2 = l1 * math.sin(q1)
    x3 = x2 + l2 * math.cos(a12)
    y3 = y2 + l2 * math.sin(a12)
    return x2, y2, x3, y3, x3 + l3 * math.cos(a123), y3 + l3 * math.sin(a123)


def tip_position(q, params: ArmParameters) -> tuple[float, float]:
    """Tip coordinates ``(x, y)`` (m) in the plane, joint 1 at the origin."""
    q1, q2, q3 = (float(v) for v in q)
    return joint_positions(q1, q2, q3, params.l1, params.l2, params.l3)[4:]


def kinetic_energy(q, qd, params: ArmParameters) -> float:
    """Kinetic energy ``q̇ᵀ M q̇ / 2`` (J)."""
    qd1, qd2, qd3 = (float(v) for v in qd)
    return kinetic_energy_of(*_terms(q, qd, params)[:6], qd1, qd2, qd3)


def potential_energy(q, params: ArmParameters) -> float:
    """Gravitational potential energy (J), zero with every mass on the x axis."""
    q1, q2, q3 = (float(v) for v in q)
    return potential_energy_of(q1, q2, q3, constants_of(params))


def energy(q, qd, params: ArmParameters) -> float:
    """Total mechanical energy, kinetic plus potential (J)."""
    return kinetic_energy(q, qd, params) + potential_energy(q, params)
