"""Reduced models (eq. 2.5, 2.8, 2.10) against the full constrained dynamics."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from passive_arm.plant.arm import ArmParameters, bias_vector, mass_matrix
from passive_arm.plant.constrained import constrained_accelerations
from passive_arm.plant.reduced import CouplingSingularityError, coupling_inertia, reduced_model
from passive_arm.plant.simulator import PassiveArmSimulator

PARAMS = ArmParameters(inclination=0.9)
LOCKED = {3: (2,), 2: (3,), 1: (2, 3)}  # controlled joint -> locked joints


def kkt_accelerations(q, qd, tau1, params, locked):
    """Full model with Lagrange multipliers for the locked joints, by numpy."""
    mass = mass_matrix(q, params)
    bias = bias_vector(q, qd, params)
    e = np.zeros((3, len(locked)))
    for k, joint in enumerate(locked):
        e[joint - 1, k] = 1.0
    kkt = np.block([[mass, -e], [e.T, np.zeros((len(locked), len(locked)))]])
    rhs = np.concatenate([np.array([tau1, 0.0, 0.0]) - bias, np.zeros(len(locked))])
    solution = np.linalg.solve(kkt, rhs)
    return solution[:3], solution[3:]


def random_locked_state(rng, controlled):
    q = rng.uniform(-1.5, 1.5, 3)
    qd = rng.uniform(-2.0, 2.0, 3)
    for joint in LOCKED[controlled]:
        qd[joint - 1] = 0.0
    return q, qd


@pytest.mark.parametrize("controlled", [1, 2, 3])
def test_reduced_model_equals_full_constrained_dynamics(controlled):
    rng = np.random.default_rng(controlled)
    for _ in range(50):
        q, qd = random_locked_state(rng, controlled)
        tau1 = rng.uniform(-20.0, 20.0)
        f, b = reduced_model(controlled, q, qd, PARAMS)
        qdd, reactions = kkt_accelerations(q, qd, tau1, PARAMS, LOCKED[controlled])
        assert f + b * tau1 == pytest.approx(qdd[controlled - 1], rel=1e-10, abs=1e-10)
        m = mass_matrix(q, PARAMS)
        c = bias_vector(q, qd, PARAMS)
        result = constrained_accelerations(
            m[0, 0], m[0, 1], m[0, 2], m[1, 1], m[1, 2], m[2, 2], tau1 - c[0], -c[1], -c[2],
            2 in LOCKED[controlled], 3 in LOCKED[controlled])
        np.testing.assert_allclose(result[:3], qdd, rtol=1e-10, atol=1e-10)
        for k, joint in enumerate(LOCKED[controlled]):
            assert result[joint + 1] == pytest.approx(reactions[k], rel=1e-10, abs=1e-10)


def test_paper_form_of_eq_2_5():
    """b and f of joint 3 as printed: (m13 - m33 m11/m31)⁻¹ (τ1 - c1 + m11 c3 / m31)."""
    q, qd = np.array([0.4, -0.3, 0.8]), np.array([0.7, 0.0, -1.1])
    m = mass_matrix(q, PARAMS)
    c = bias_vector(q, qd, PARAMS)
    gain = 1.0 / (m[0, 2] - m[2, 2] * m[0, 0] / m[2, 0])
    f, b = reduced_model(3, q, qd, PARAMS)
    assert b == pytest.approx(gain, rel=1e-12)
    assert f == pytest.approx(gain * (-c[0] + m[0, 0] * c[2] / m[2, 0]), rel=1e-12)
    assert b < 0.0


@pytest.mark.parametrize("controlled", [1, 2, 3])
def test_simulator_output_matches_reduced_model(controlled):
    sim = PassiveArmSimulator(PARAMS)
    q0, qd0 = random_locked_state(np.random.default_rng(10 + controlled), controlled)
    sim.reset(q0, qd0)
    brakes = {joint: 1.0 if joint in LOCKED[controlled] else 0.0 for joint in (2, 3)}
    t, tau1 = 0.0, 3.0
    for _ in range(20):
        sim.step(t, 1e-3, tau1, brakes[2], brakes[3])
        t += 1e-3
    f, b = reduced_model(controlled, sim.q, sim.qd, PARAMS)
    assert sim.qdd[controlled - 1] == pytest.approx(f + b * tau1, rel=1e-12, abs=1e-12)


def test_paper_uncertainty_is_eq_5_2_to_5_4():
    """c scaled by 1 + 0.9 sin(2πt/3) and τ1 by 1 + 0.2 sin(2πt/3) with joint 2 locked is
    f = (1 + 0.9 s) f̂, b = (1 + 0.2 s) b̂, i.e. d = 0.9 s f̂ + 0.2 s b̂ u."""
    nominal = ArmParameters(inclination=math.pi / 2)
    sim = PassiveArmSimulator(nominal, f_uncertainty=0.9, b_uncertainty=0.2,
                              uncertainty_period=3.0)
    sim.reset((0.2, 0.5, -0.7), (0.3, 0.0, 0.4))
    dt, t = 1e-3, 0.0
    checked = 0
    for k in range(2500):
        tau1 = 5.0 * math.sin(3.0 * t)
        sim.step(t, dt, tau1, 1.0, 0.0)
        t = (k + 1) * dt
        if k % 100 == 99:
            s = math.sin(2.0 * math.pi * t / 3.0)
            f_hat, b_hat = reduced_model(3, sim.q, sim.qd, nominal)
            d = 0.9 * s * f_hat + 0.2 * s * b_hat * tau1
            assert sim.qdd[2] == pytest.approx((1 + 0.9 * s) * f_hat + (1 + 0.2 * s) * b_hat
                                               * tau1, rel=1e-10, abs=1e-10)
            assert sim.qdd[2] == pytest.approx(f_hat + b_hat * tau1 + d, rel=1e-10,
                                               abs=1e-10)
            checked += 1
    assert checked == 25


def test_coupling_singularity_of_link_3_near_115_degrees():
    params = ArmParameters()
    for sign in (1.0, -1.0):
        q3_singular = brentq(lambda q3: coupling_inertia(3, (0.0, 0.0, q3), params),
                             sign * 1.5, sign * 2.5)
        assert abs(math.degrees(q3_singular)) == pytest.approx(115.3, abs=0.1)
        with pytest.raises(CouplingSingularityError, match=r"m31 .*q = \(0\.0000, 0\.0000"):
            reduced_model(3, (0.0, 0.0, q3_singular), (0.1, 0.0, 0.2), params)
        # 1° away the model is regular; its b is small but finite.
        f, b = reduced_model(3, (0.0, 0.0, q3_singular - sign * math.radians(1.0)),
                             (0.1, 0.0, 0.2), params)
        assert math.isfinite(f) and 0.0 < abs(b) < 0.1


def test_coupling_singularity_of_link_2():
    params = ArmParameters()
    q3 = 2.5
    q2_singular = brentq(lambda q2: coupling_inertia(2, (0.0, q2, q3), params), 0.5, 2.5)
    with pytest.raises(CouplingSingularityError, match="m21"):
        reduced_model(2, (0.0, q2_singular, q3), (0.0, 0.0, 0.0), params)
    assert isinstance(CouplingSingularityError("x"), ValueError)


def test_bad_controlled_joint():
    with pytest.raises(ValueError, match="controlled_joint = 4"):
        reduced_model(4, (0, 0, 0), (0, 0, 0), PARAMS)
    with pytest.raises(ValueError, match="controlled_joint = 0"):
        coupling_inertia(0, (0, 0, 0), PARAMS)
