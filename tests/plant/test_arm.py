"""The rigid-body model of plant.arm against independent computations."""

import math

import numpy as np
import pytest
import sympy as sp

from passive_arm.plant.arm import (ArmParameters, bias_vector, energy, kinetic_energy, mass_matrix,
                       potential_energy, tip_position)

PARAMS = ArmParameters(l1=1.51, l2=1.3, l3=1.2, m1=1.0, m2=0.75, m3=0.65, g=9.81,
                       inclination=0.7)


def random_states(n, seed=1):
    rng = np.random.default_rng(seed)
    return rng.uniform(-math.pi, math.pi, (n, 3)), rng.uniform(-3.0, 3.0, (n, 3))


def positions(q, p):
    """Positions (m) of the three point masses, from the geometry alone."""
    a = np.cumsum(q)
    lengths = np.array([p.l1, p.l2, p.l3])
    return np.cumsum(lengths[:, None] * np.stack([np.cos(a), np.sin(a)], axis=1), axis=0)


def velocities(q, qd, p):
    """Velocities (m/s) of the three point masses: sums of the links' rotations."""
    a = np.cumsum(q)
    a_dot = np.cumsum(qd)
    lengths = np.array([p.l1, p.l2, p.l3])
    return np.cumsum((lengths * a_dot)[:, None] * np.stack([-np.sin(a), np.cos(a)], axis=1),
                     axis=0)


def lagrangian(q, qd, p):
    """Kinetic minus potential energy of the point masses."""
    v = velocities(q, qd, p)
    masses = np.array([p.m1, p.m2, p.m3])
    kinetic = 0.5 * float(masses @ np.sum(v * v, axis=1))
    return kinetic - p.g * math.sin(p.inclination) * float(masses @ positions(q, p)[:, 1])


@pytest.fixture(scope="module")
def sympy_model():
    """M and c from Lagrange's equations, by sympy, as numerical functions."""
    t = sp.symbols("t")
    l1, l2, l3, m1, m2, m3, g = sp.symbols("l1 l2 l3 m1 m2 m3 g")
    q = [sp.Function(f"q{i}")(t) for i in (1, 2, 3)]
    angles = [q[0], q[0] + q[1], q[0] + q[1] + q[2]]
    points, point = [], sp.Matrix([0, 0])
    for length, angle in zip((l1, l2, l3), angles):
        point = point + length * sp.Matrix([sp.cos(angle), sp.sin(angle)])
        points.append(point)
    kinetic = sum(m * p.diff(t).dot(p.diff(t)) for m, p in zip((m1, m2, m3), points)) / 2
    potential = g * sum(m * p[1] for m, p in zip((m1, m2, m3), points))
    lagr = kinetic - potential
    qd = [qi.diff(t) for qi in q]
    qdd = [qi.diff(t, 2) for qi in q]
    lhs = [sp.expand(lagr.diff(qd[i]).diff(t) - lagr.diff(q[i])) for i in range(3)]
    mass = [[lhs[i].coeff(qdd[j]) for j in range(3)] for i in range(3)]
    bias = [lhs[i].subs({a: 0 for a in qdd}) for i in range(3)]
    x = sp.symbols("x1:7")
    plain = {**{qd[i]: x[3 + i] for i in range(3)}}
    plain_q = {q[i]: x[i] for i in range(3)}
    args = (x, (l1, l2, l3, m1, m2, m3, g))
    to_plain = lambda e: e.subs(plain).subs(plain_q)  # noqa: E731 (speeds before angles)
    return (sp.lambdify(args, [[to_plain(e) for e in row] for row in mass], "math"),
            sp.lambdify(args, [to_plain(e) for e in bias], "math"))


def test_mass_matrix_symmetric_positive_definite():
    qs, _ = random_states(500)
    for q in qs:
        m = mass_matrix(q, PARAMS)
        assert np.array_equal(m, m.T)
        assert np.linalg.eigvalsh(m).min() > 0.0


def test_matches_sympy_lagrange(sympy_model):
    mass_fn, bias_fn = sympy_model
    p = PARAMS
    constants = (p.l1, p.l2, p.l3, p.m1, p.m2, p.m3, p.g_plane)
    for q, qd in zip(*random_states(50, seed=2)):
        x = tuple(q) + tuple(qd)
        np.testing.assert_allclose(mass_matrix(q, p), mass_fn(x, constants),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(bias_vector(q, qd, p), bias_fn(x, constants),
                                   rtol=1e-12, atol=1e-11)


def test_matches_numerical_lagrangian():
    """M = ∂²L/∂q̇², c = (∂²L/∂q̇∂q) q̇ - ∂L/∂q, by finite differences of the Lagrangian."""
    p = PARAMS
    eps_speed = 0.1  # L is quadratic in q̇: central differences are exact there
    eps = 1e-5
    for q, qd in zip(*random_states(5, seed=3)):
        def dl_dqd(q_, qd_):
            return np.array([(lagrangian(q_, qd_ + eps_speed * e, p)
                              - lagrangian(q_, qd_ - eps_speed * e, p)) / (2 * eps_speed)
                             for e in np.eye(3)])
        mass = np.array([(dl_dqd(q, qd + eps_speed * e) - dl_dqd(q, qd - eps_speed * e))
                         / (2 * eps_speed) for e in np.eye(3)])
        mixed = np.array([(dl_dqd(q + eps * e, qd) - dl_dqd(q - eps * e, qd)) / (2 * eps)
                          for e in np.eye(3)]).T
        dl_dq = np.array([(lagrangian(q + eps * e, qd, p) - lagrangian(q - eps * e, qd, p))
                          / (2 * eps) for e in np.eye(3)])
        np.testing.assert_allclose(mass_matrix(q, p), mass, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(bias_vector(q, qd, p), mixed @ qd - dl_dq, rtol=1e-7,
                                   atol=1e-7)


def test_energy_functions():
    p = PARAMS
    for q, qd in zip(*random_states(10, seed=4)):
        assert kinetic_energy(q, qd, p) - potential_energy(q, p) == pytest.approx(
            lagrangian(q, qd, p), rel=1e-12)
        assert energy(q, qd, p) == pytest.approx(
            kinetic_energy(q, qd, p) + potential_energy(q, p), rel=1e-15)
        # Gravity part of c is the gradient of the potential energy.
        eps = 1e-6
        grad = [(potential_energy(q + eps * e, p) - potential_energy(q - eps * e, p))
                / (2 * eps) for e in np.eye(3)]
        np.testing.assert_allclose(bias_vector(q, np.zeros(3), p), grad, atol=1e-7)
        np.testing.assert_allclose(tip_position(q, p), positions(q, p)[2], atol=1e-14)


def test_horizontal_plane_has_no_gravity():
    p = ArmParameters(inclination=0.0)
    assert np.array_equal(bias_vector([0.3, 0.2, 0.1], [0, 0, 0], p), np.zeros(3))
    assert potential_energy([0.3, 0.2, 0.1], p) == 0.0


@pytest.mark.parametrize("field, value", [("l1", 0.0), ("l2", -1.0), ("l3", math.nan),
                                          ("m1", 0.0), ("m2", math.inf), ("m3", -0.1),
                                          ("g", -9.81), ("inclination", math.nan)])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=rf"\b{field} = "):
        ArmParameters(**{field: value})


def test_parameter_info_covers_every_field_once():
    from dataclasses import fields

    from passive_arm.plant.arm import ARM_PARAMETERS, ArmParameters

    assert [p.name for p in ARM_PARAMETERS] == [f.name for f in fields(ArmParameters)]
    assert {p.name: p.default for p in ARM_PARAMETERS} == vars(ArmParameters())
