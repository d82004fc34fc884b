"""DCMotor core: analytic steady states, exact current update, fine-step reference,
saturation at every sample, state, bad input."""

import dataclasses
import math
import random

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from passive_arm.plant.actuators.dc_motor import DCMotor
from passive_arm.plant.actuators.motor import RE40_HD160, MotorParameters

NO_FRICTION = dataclasses.replace(RE40_HD160, friction_coulomb=0.0)


def run(motor, voltage, duration, dt=1e-3, omega=0.0, q0=0.0, **kwargs):
    actuator = DCMotor(motor, **kwargs)
    actuator.initialize(voltage, omega, q0)
    for k in range(round(duration / dt)):
        actuator.step(k * dt, dt, voltage, omega, q0 + omega * k * dt)
    return actuator


@pytest.mark.parametrize("voltage", [2.0, 6.0, -4.0])
def test_stall_torque_and_current_are_analytic(voltage):
    actuator = run(NO_FRICTION, voltage, 0.3)
    assert actuator.current == pytest.approx(voltage / NO_FRICTION.resistance, rel=1e-9)
    expected = NO_FRICTION.gear_efficiency * NO_FRICTION.gear_ratio \
        * NO_FRICTION.torque_constant * voltage / NO_FRICTION.resistance
    assert actuator.tau == pytest.approx(expected, rel=1e-6)
    assert NO_FRICTION.stall_torque(voltage) == pytest.approx(expected)


def test_stall_with_coulomb_friction_is_within_the_static_friction_band():
    actuator = run(RE40_HD160, 6.0, 0.3)
    assert abs(actuator.tau - RE40_HD160.stall_torque(6.0)) <= RE40_HD160.friction_coulomb


def test_stall_at_full_voltage_is_limited_by_the_drive_current():
    # Current-limited, the drive removes the back-EMF damping: the gear mode rings with
    # the gear damping alone (decay time ~0.13 s), hence the longer run.
    actuator = run(NO_FRICTION, 48.0, 2.0)
    assert actuator.current == pytest.approx(NO_FRICTION.current_max, rel=1e-9)
    assert actuator.tau == pytest.approx(NO_FRICTION.torque_per_ampere
                                         * NO_FRICTION.current_max, rel=1e-6)
    # The drive lowered the voltage to hold the limit: R i_max.
    assert actuator.voltage == pytest.approx(NO_FRICTION.resistance
                                             * NO_FRICTION.current_max, rel=1e-6)


@pytest.mark.parametrize("voltage", [12.0, 48.0])
def test_no_load_speed_is_analytic(voltage):
    """A light free load (1 kg m2) on the joint: the speed settles where the motor
    torque balances friction alone."""
    actuator = DCMotor(RE40_HD160)
    actuator.initialize(voltage, 0.0, 0.0)
    q = omega = 0.0
    dt, load_inertia = 1e-4, 1.0
    for k in range(20000):
        actuator.step(k * dt, dt, voltage, omega, q)
        omega += dt * actuator.tau / load_inertia
        q += dt * omega
    assert omega == pytest.approx(RE40_HD160.no_load_speed(voltage), rel=1e-6)
    no_friction = voltage / RE40_HD160.back_emf_per_joint_speed
    assert omega < no_friction


def test_current_update_is_the_exact_exponential():
    """With the rotor speed held (huge rotor inertia, joint moving with it), the current
    is the analytic first-order response at every step, whatever the step."""
    motor = dataclasses.replace(NO_FRICTION, rotor_inertia=1e6, gear_damping=0.0)
    omega, voltage, dt = 2.0, 30.0, 1e-3
    actuator = DCMotor(motor)
    actuator.initialize(voltage, omega, 0.0)
    i_inf = (voltage - motor.back_emf_per_joint_speed * omega) / motor.resistance
    for k in range(1, 6):
        actuator.step((k - 1) * dt, dt, voltage, omega, omega * (k - 1) * dt)
        exact = i_inf * (1.0 - math.exp(-k * dt / motor.electrical_time_constant))
        assert actuator.current == pytest.approx(exact, rel=1e-9)


def test_full_model_matches_a_fine_step_reference():
    """Against scipy's DOP853 at tight tolerance (smooth model: no Coulomb friction, no
    current limit reached), for a held voltage ramp and a moving joint."""
    motor = NO_FRICTION
    omega, dt, stop = 0.8, 1e-3, 0.2

    def voltage(k):
        return 20.0 * k * dt / stop  # held over step k

    def rhs(t, x, v):
        i, theta, omega_r = x
        tau = motor.gear_stiffness * (theta - omega * t) + motor.gear_damping * (omega_r - omega)
        di = (v - motor.resistance * i
              - motor.back_emf_per_joint_speed * omega_r) / motor.inductance
        dw = (motor.torque_per_ampere * i - motor.friction_viscous * omega_r
              - tau) / motor.reflected_inertia
        return [di, omega_r, dw]

    n = round(stop / dt)
    reference = [np.array([0.0, 0.0, omega])]
    for k in range(n):
        sol = solve_ivp(rhs, (k * dt, (k + 1) * dt), reference[-1], method="DOP853",
                        args=(voltage(k),), rtol=1e-11, atol=1e-12)
        reference.append(sol.y[:, -1])
    actuator = DCMotor(motor)
    actuator.initialize(0.0, omega, 0.0)
    errors = []
    for k in range(n):
        actuator.step(k * dt, dt, voltage(k), omega, omega * k * dt)
        errors.append((abs(actuator.current - reference[k + 1][0]),
                       abs(actuator.omega_r - reference[k + 1][2])))
    errors = np.array(errors)
    # Exact discretisation: agreement to the reference's own tolerance.
    assert errors[:, 0].max() < 1e-9
    assert errors[:, 1].max() < 1e-10


def test_saturation_bounds_hold_at_every_sample():
    rng = random.Random(5)
    motor = dataclasses.replace(RE40_HD160, backlash=2e-3)
    actuator = DCMotor(motor)
    actuator.initialize(0.0, 0.0, 0.0)
    q = omega = 0.0
    dt = 1e-3
    for k in range(3000):
        command = rng.uniform(-200.0, 200.0) if k % 50 < 25 else rng.choice((-48.0, 48.0))
        actuator.step(k * dt, dt, command, omega, q)
        omega += dt * actuator.tau / 5.0
        q += dt * omega
        assert abs(actuator.current) <= motor.current_max * (1 + 1e-12)
        assert abs(actuator.voltage) <= motor.voltage_max * (1 + 1e-12)
        assert abs(actuator.power) <= motor.voltage_max * motor.current_max * (1 + 1e-12)


def test_backlash_transmits_no_torque_inside_the_gap():
    motor = dataclasses.replace(NO_FRICTION, backlash=0.01)
    actuator = DCMotor(motor)
    actuator.initialize(0.0, 0.0, 0.0)
    assert actuator.gear_torque(0.004, 1.0, 0.0, 0.0) == 0.0
    assert actuator.gear_torque(0.006, 0.0, 0.0, 0.0) == pytest.approx(
        motor.gear_stiffness * 0.001)


def test_state_round_trip_reproduces_the_run():
    actuator = run(RE40_HD160, 20.0, 0.05, omega=0.3)
    state = actuator.get_state()
    ahead = [actuator.step(0.05 + k * 1e-3, 1e-3, -10.0, 0.3, 0.0) or actuator.tau
             for k in range(10)]
    actuator.set_state(state)
    again = [actuator.step(0.05 + k * 1e-3, 1e-3, -10.0, 0.3, 0.0) or actuator.tau
             for k in range(10)]
    assert ahead == again


@pytest.mark.parametrize("name", ["resistance", "inductance", "gear_ratio",
                                  "torque_constant", "voltage_max", "current_max"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan])
def test_bad_motor_parameter_is_named(name, value):
    with pytest.raises(ValueError, match=name):
        MotorParameters(**{name: value})


def test_bad_efficiency_and_inputs_are_named():
    with pytest.raises(ValueError, match="gear_efficiency"):
        MotorParameters(gear_efficiency=1.2)
    with pytest.raises(ValueError, match="max_substep"):
        DCMotor(max_substep=0.0)
    actuator = DCMotor()
    actuator.initialize(0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="command"):
        actuator.step(0.0, 1e-3, math.nan, 0.0, 0.0)
    with pytest.raises(ValueError, match="omega"):
        actuator.step(0.0, 1e-3, 1.0, math.inf, 0.0)
