"""TorqueLoopActuator core: exact ZOH discretisation, step response, saturation, state."""

import math
import random

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from passive_arm.plant.actuators.motor import RE40_HD160
from passive_arm.plant.actuators.torque_loop import TorqueLoopActuator


def test_discretisation_matches_a_fine_step_reference():
    """A held, varying command: the samples equal the continuous loop's solution."""
    wn, zeta, dt = 2 * math.pi * 15.0, 0.5, 1e-3
    actuator = TorqueLoopActuator(wn, zeta, tau_max=1e3)
    commands = [40.0 * math.sin(7.0 * k * dt) + (20.0 if k > 30 else 0.0) for k in range(120)]

    def rhs(t, x, u):
        return [x[1], wn ** 2 * (u - x[0]) - 2 * zeta * wn * x[1]]

    x = [0.0, 0.0]
    for k, u in enumerate(commands):
        x = solve_ivp(rhs, (k * dt, (k + 1) * dt), x, method="DOP853", args=(u,),
                      rtol=1e-11, atol=1e-11).y[:, -1]
        actuator.step(k * dt, dt, u, 0.0, 0.0)
        assert actuator.tau == pytest.approx(x[0], abs=1e-8)


def test_step_response_has_the_second_order_overshoot_and_settles():
    wn, zeta, dt = 2 * math.pi * 20.0, 0.7, 1e-4
    actuator = TorqueLoopActuator(wn, zeta)
    taus = []
    for k in range(2000):
        actuator.step(k * dt, dt, 30.0, 0.0, 0.0)
        taus.append(actuator.tau)
    overshoot = max(taus) / 30.0 - 1.0
    assert overshoot == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)),
                                      abs=1e-3)
    assert taus[-1] == pytest.approx(30.0, rel=1e-6)


def test_electrical_outputs_follow_the_motor():
    actuator = TorqueLoopActuator()
    for k in range(1000):
        actuator.step(k * 1e-3, 1e-3, 50.0, 0.5, 0.0)
    m = RE40_HD160
    current = 50.0 / m.torque_per_ampere
    assert actuator.current == pytest.approx(current, rel=1e-6)
    assert actuator.voltage == pytest.approx(m.resistance * current
                                             + m.back_emf_per_joint_speed * 0.5, rel=1e-6)
    assert actuator.power == pytest.approx(actuator.voltage * actuator.current)


def test_torque_bound_holds_at_every_sample():
    rng = random.Random(3)
    actuator = TorqueLoopActuator(2 * math.pi * 40.0, 0.3, tau_max=25.0)
    for k in range(3000):
        actuator.step(k * 1e-3, 1e-3, rng.choice((-1.0, 1.0)) * rng.uniform(0.0, 200.0),
                      1.0, 0.0)
        assert abs(actuator.tau) <= 25.0


def test_state_round_trip_and_bad_input():
    actuator = TorqueLoopActuator()
    actuator.step(0.0, 1e-3, 10.0, 0.0, 0.0)
    state = actuator.get_state()
    first = [actuator.step(k * 1e-3, 1e-3, 10.0, 0.0, 0.0) or actuator.tau for k in range(5)]
    actuator.set_state(state)
    assert [actuator.step(k * 1e-3, 1e-3, 10.0, 0.0, 0.0) or actuator.tau
            for k in range(5)] == first
    for name in ("natural_frequency", "damping_ratio", "tau_max"):
        with pytest.raises(ValueError, match=name):
            TorqueLoopActuator(**{name: -1.0})
    with pytest.raises(ValueError, match="command"):
        actuator.step(0.0, 1e-3, float("nan"), 0.0, 0.0)
    with pytest.raises(ValueError, match="dt"):
        actuator.step(0.0, 0.0, 1.0, 0.0, 0.0)


def test_discretize_is_python_control_zoh():
    actuator = TorqueLoopActuator()
    d = actuator.discretize(1e-3)
    assert d.dt == 1e-3
    poles = np.sort_complex(d.poles())
    wn, zeta = actuator.natural_frequency, actuator.damping_ratio
    s = -zeta * wn + 1j * wn * math.sqrt(1 - zeta ** 2)
    expected = np.sort_complex(np.exp(np.array([s, s.conjugate()]) * 1e-3))
    assert np.allclose(poles, expected, rtol=1e-12)
