"""Reduced models of the three locking modes (paper eq. 2.5, 2.8, 2.10).

With the other passive joints braked, the controlled joint obeys
``q̈_controlled = f + b τ1`` (scalar floats; controllers evaluate this every step).

- ``controlled_joint=3``: joint 2 locked (eq. 2.5). Multiplying the paper's
  ``(m13 - m33 m11 / m31)⁻¹ (τ1 - c1 + m11 c3 / m31)`` through by ``m31`` gives
  ``f = (m31 c1 - m11 c3) / (m11 m33 - m13²)``, ``b = -m31 / (m11 m33 - m13²)``.
- ``controlled_joint=2``: joint 3 locked (eq. 2.8),
  ``f = (m21 c1 - m11 c2) / (m11 m22 - m12²)``, ``b = -m21 / (m11 m22 - m12²)``.
- ``controlled_joint=1``: joints 2 and 3 locked (eq. 2.10), ``f = -c1 / m11``,
  ``b = 1 / m11``.

The determinants are those of positive definite 2x2 blocks of ``M`` and never vanish; the
coupling inertia ``m31`` (``m21``) does: there ``b = 0`` and the link cannot be driven from
joint 1 (the paper's division by ``m31`` in eq. 2.4). Below ``min_coupling`` the functions
raise :class:`CouplingSingularityError` instead of returning a ``b`` a controller would
invert. The locked joints' speeds are taken as zero (eq. 2.3, 2.6, 2.9), whatever ``qd``
holds for them.
"""

from __future__ import annotations

from .arm import ArmParameters, constants_of, dynamics_terms

DEFAULT_MIN_COUPLING = 1e-3
"""Smallest accepted |coupling inertia| (kg·m2); 1e-3 is within 0.03° of the paper arm's
singular q3 ≈ ±115.3° (q2 = 0), where |dm31/dq3| ≈ 2 kg·m2/rad."""

CONTROLLED_JOINTS = (1, 2, 3)


class CouplingSingularityError(ValueError):
    """The coupling inertia to the controlled joint is (nearly) zero."""


def _check_joint(controlled_joint):
    if controlled_joint not in CONTROLLED_JOINTS:
        raise ValueError(f"controlled_joint = {controlled_joint!r} must be 1, 2 or 3")


def _locked_terms(controlled_joint, q, qd, constants):
    q1, q2, q3 = q
    qd1 = qd[0]
    qd2 = qd[1] if controlled_joint == 2 else 0.0
    qd3 = qd[2] if controlled_joint == 3 else 0.0
    return dynamics_terms(q1, q2, q3, qd1, qd2, qd3, constants)


def _floats(values):
    return tuple(float(v) for v in values)


def coupling_inertia(controlled_joint: int, q, params: ArmParameters) -> float:
    """Inertia coupling joint 1 to the controlled joint (kg·m2).

    ``m31`` for joint 3, ``m21`` for joint 2 and ``m11`` for joint 1.
    """
    _check_joint(controlled_joint)
    m11, m12, m13 = _locked_terms(controlled_joint, _floats(q), (0.0, 0.0, 0.0),
                                  constants_of(params))[:3]
    return (m11, m12, m13)[controlled_joint - 1]


def reduced_model(controlled_joint: int, q, qd, params: ArmParameters,
                  min_coupling: float = DEFAULT_MIN_COUPLING) -> tuple[float, float]:
    """``f`` (rad/s2) and ``b`` (rad/s2 per N·m) of ``q̈_controlled = f + b τ1``.

    Parameters
    ----------
    controlled_joint : {1, 2, 3}
        The joint driven through the coupling; the other passive joints are locked.
    q, qd : sequence of 3 float
        Joint angles (rad) and speeds (rad/s).
    params : ArmParameters
    min_coupling : float
        Smallest accepted |coupling inertia| (kg·m2), see :data:`DEFAULT_MIN_COUPLING`.

    Raises
    ------
    CouplingSingularityError
        ``|m31|`` (joint 3) or ``|m21|`` (joint 2) is below ``min_coupling``.
    """
    return reduced_model_of(controlled_joint, _floats(q), _floats(qd), constants_of(params),
                            min_coupling)


def reduced_model_of(controlled_joint: int, q: tuple, qd: tuple, constants: tuple,
                     min_coupling: float = DEFAULT_MIN_COUPLING) -> tuple[float, float]:
    """:func:`reduced_model` with the arm's :func:`plant.arm.arm_constants` computed once
    by the caller and ``q``, ``qd`` tuples of 3 floats (a controller's per-sample call)."""
    _check_joint(controlled_joint)
    m11, m12, m13, m22, _, m33, c1, c2, c3 = _locked_terms(controlled_joint, q, qd,
                                                             constants)
    if controlled_joint == 1:
        return -c1 / m11, 1.0 / m11
    if controlled_joint == 3:
        coupling, name, m_jj, c_j = m13, "m31", m33, c3
    else:
        coupling, name, m_jj, c_j = m12, "m21", m22, c2
    if not abs(coupling) >= min_coupling:
        raise CouplingSingularityError(
            f"coupling inertia {name} = {coupling:.3g} kg·m2 is below min_coupling = "
            f"{min_coupling:.3g} at q = ({q[0]:.4f}, {q[1]:.4f}, {q[2]:.4f}) rad: joint "
            f"{controlled_joint} cannot be driven from joint 1 there")
    det = m11 * m_jj - coupling * coupling
    return (coupling * c1 - m11 * c_j) / det, -coupling / det
