"""IdealActuator core: saturation, power, bad input, state."""

import math

import pytest

from passive_arm.plant.actuators.ideal import IdealActuator


def test_torque_is_the_saturated_command_and_power_is_mechanical():
    act = IdealActuator(tau_max=30.0)
    for command, omega in [(10.0, 2.0), (45.0, -1.0), (-80.0, 0.5)]:
        act.step(0.0, 1e-3, command, omega, 0.0)
        assert act.tau == max(-30.0, min(30.0, command))
        assert abs(act.tau) <= 30.0
        assert act.power == pytest.approx(act.tau * omega)
        assert act.current == 0.0 and act.voltage == 0.0


@pytest.mark.parametrize("name, kwargs", [
    ("command", dict(command=math.nan, omega=0.0, q=0.0)),
    ("omega", dict(command=1.0, omega=math.inf, q=0.0)),
    ("q", dict(command=1.0, omega=0.0, q=math.nan)),
])
def test_bad_inputs_name_the_variable(name, kwargs):
    with pytest.raises(ValueError, match=name):
        IdealActuator().step(0.0, 1e-3, **kwargs)


@pytest.mark.parametrize("tau_max", [0.0, -1.0, math.nan])
def test_bad_tau_max_is_named(tau_max):
    with pytest.raises(ValueError, match="tau_max"):
        IdealActuator(tau_max=tau_max)


def test_state_round_trip():
    act = IdealActuator()
    act.step(0.0, 1e-3, 12.0, 1.0, 0.0)
    state = act.get_state()
    act.step(1e-3, 1e-3, -5.0, 1.0, 0.0)
    act.set_state(state)
    assert act.tau == 12.0 and act.power == 12.0
