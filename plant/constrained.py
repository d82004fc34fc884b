"""Dynamics of the arm with any of its passive joints locked, in plain floats.

The equations of motion are ``M q̈ + c = τ + R2 e2 + R3 e3``: ``τ`` holds every known joint
torque (actuator, friction, disturbance, slipping-brake torque) and ``R2``, ``R3`` are the
reactions of the brakes of locked joints (zero for unlocked ones). A locked joint ``j`` has
``q̇j = q̈j = 0``; its equation then gives ``Rj`` instead of ``q̈j``. Writing ``r = τ - c``,
each locking mode is a 1x1, 2x2 or 3x3 linear system of ``M``'s blocks, solved in closed
form (Cramer's rule; the blocks of a positive definite ``M`` are positive definite).
"""

from __future__ import annotations


def constrained_accelerations(m11, m12, m13, m22, m23, m33, r1, r2, r3, locked2, locked3):
    """Joint accelerations and brake reactions for a locking mode.

    Parameters
    ----------
    m11, m12, m13, m22, m23, m33 : float
        Entries of the mass matrix (kg·m2).
    r1, r2, r3 : float
        Known joint torques minus ``c`` (N·m).
    locked2, locked3 : bool
        Joints 2 and 3 locked by their brakes.

    Returns
    -------
    tuple of float
        ``(qdd1, qdd2, qdd3, reaction2, reaction3)``: accelerations (rad/s2; exactly 0 for a
        locked joint) and the torques (N·m) the brakes of the locked joints apply to hold
        them (0 for an unlocked joint).
    """
    if locked2 and locked3:
        qdd1 = r1 / m11
        return qdd1, 0.0, 0.0, m12 * qdd1 - r2, m13 * qdd1 - r3
    if locked2:
        det = m11 * m33 - m13 * m13
        qdd1 = (m33 * r1 - m13 * r3) / det
        qdd3 = (m11 * r3 - m13 * r1) / det
        return qdd1, 0.0, qdd3, m12 * qdd1 + m23 * qdd3 - r2, 0.0
    if locked3:
        det = m11 * m22 - m12 * m12
        qdd1 = (m22 * r1 - m12 * r2) / det
        qdd2 = (m11 * r2 - m12 * r1) / det
        return qdd1, qdd2, 0.0, 0.0, m13 * qdd1 + m23 * qdd2 - r3
    a11 = m22 * m33 - m23 * m23
    a12 = m13 * m23 - m12 * m33
    a13 = m12 * m23 - m13 * m22
    a22 = m11 * m33 - m13 * m13
    a23 = m12 * m13 - m11 * m23
    a33 = m11 * m22 - m12 * m12
    det = m11 * a11 + m12 * a12 + m13 * a13
    return ((a11 * r1 + a12 * r2 + a13 * r3) / det,
            (a12 * r1 + a22 * r2 + a23 * r3) / det,
            (a13 * r1 + a23 * r2 + a33 * r3) / det,
            0.0, 0.0)


def locking_velocities(m11, m12, m13, m22, m23, m33, qd1, qd2, qd3, locked2, locked3):
    """Joint speeds just after ideal brakes lock moving joints (a plastic impulse).

    The impulses act on the locked joints only, so the generalized momenta ``(M q̇)_i`` of
    the unlocked joints are conserved while the locked joints' speeds drop to zero.

    Returns
    -------
    tuple of float
        ``(qd1, qd2, qd3)`` (rad/s) after locking.
    """
    p1 = m11 * qd1 + m12 * qd2 + m13 * qd3
    if locked2 and locked3:
        return p1 / m11, 0.0, 0.0
    if locked2:
        p3 = m13 * qd1 + m23 * qd2 + m33 * qd3
        det = m11 * m33 - m13 * m13
        return (m33 * p1 - m13 * p3) / det, 0.0, (m11 * p3 - m13 * p1) / det
    if locked3:
        p2 = m12 * qd1 + m22 * qd2 + m23 * qd3
        det = m11 * m22 - m12 * m12
        return (m22 * p1 - m12 * p2) / det, (m11 * p2 - m12 * p1) / det, 0.0
    return qd1, qd2, qd3
