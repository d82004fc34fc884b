"""Current-loop design (bandwidth, phase margin) and the discrete PI with anti-windup."""

import dataclasses
import math

import pytest

from passive_arm.controller.current_loop import CurrentLoop, VoltageOutputStage, design_current_loop
from passive_arm.controller.digital import SlidingController
from passive_arm.plant.actuators.dc_motor import DCMotor
from passive_arm.plant.actuators.motor import RE40_HD160

M = RE40_HD160


@pytest.mark.parametrize("bandwidth_hz, delay", [(50.0, 0), (100.0, 0), (50.0, 1)])
def test_design_meets_its_crossover_and_phase_margin(bandwidth_hz, delay):
    dt = 1e-3
    wc = 2 * math.pi * bandwidth_hz
    design = design_current_loop(M.resistance, M.inductance, dt, wc, delay)
    assert design.crossover == pytest.approx(wc, rel=1e-6)
    # The pole-cancelling PI leaves g z^-d / (z - 1): PM = 90 deg - (d + 1/2) wc T.
    assert design.phase_margin == pytest.approx(90.0 - math.degrees((delay + 0.5) * wc * dt),
                                                abs=1e-6)
    assert design.gain_margin > 1.0


def test_design_rejects_bad_parameters_by_name():
    for name, args in [("resistance", (0.0, 1e-3, 1e-3, 100.0)),
                       ("inductance", (1.0, -1e-3, 1e-3, 100.0)),
                       ("sample_time", (1.0, 1e-3, math.nan, 100.0)),
                       ("bandwidth", (1.0, 1e-3, 1e-3, 4000.0))]:
        with pytest.raises(ValueError, match=name):
            design_current_loop(*args)


def _closed_loop(design, dt, n, current_ref, omega=0.0, motor=M):
    loop = CurrentLoop(design.kp, design.ki, motor.back_emf_per_joint_speed,
                       motor.voltage_max, motor.current_max)
    actuator = DCMotor(motor)
    actuator.initialize(0.0, omega, 0.0)
    currents, voltages = [], []
    for k in range(n):
        v = loop.step(dt, current_ref, actuator.current, omega)
        actuator.step(k * dt, dt, v, omega, omega * k * dt)
        currents.append(actuator.current)
        voltages.append(v)
    return loop, currents, voltages


def test_closed_loop_on_the_armature_settles_at_the_designed_rate():
    """On the DCMotor core with the rotor locked (huge inertia: the armature alone, the
    plant of the design), the sampled loop is g/(z-1): the error decays as (1 - g)^k."""
    dt = 1e-3
    design = design_current_loop(M.resistance, M.inductance, dt, 2 * math.pi * 50.0)
    locked = dataclasses.replace(M, rotor_inertia=1e6)
    _, currents, _ = _closed_loop(design, dt, 20, 4.0, motor=locked)
    g = 2 * math.sin(math.pi * 50.0 * dt)
    for k, current in enumerate(currents):
        assert current == pytest.approx(4.0 * (1 - (1 - g) ** (k + 1)), rel=1e-6)


def test_closed_loop_on_the_free_rotor_settles():
    """With the rotor free on the gear against the held joint, the back-EMF the
    feed-forward does not see (it uses the joint speed) is rejected by the integrator."""
    dt = 1e-3
    design = design_current_loop(M.resistance, M.inductance, dt, 2 * math.pi * 50.0)
    _, currents, _ = _closed_loop(design, dt, 500, 4.0)
    assert currents[-1] == pytest.approx(4.0, rel=1e-4)


def test_voltage_saturates_and_the_integrator_does_not_wind_up():
    """A reference the supply cannot reach (at high speed): the voltage sits at the
    limit; when the reference drops, it leaves the limit at once (no wound-up integral)."""
    dt = 1e-3
    design = design_current_loop(M.resistance, M.inductance, dt, 2 * math.pi * 50.0)
    omega = 4.5  # back-EMF 43 V of the 48 V supply: at most ~4.2 A
    loop, currents, voltages = _closed_loop(design, dt, 300, 10.0, omega=omega)
    assert max(abs(v) for v in voltages) <= M.voltage_max
    assert voltages[-1] == M.voltage_max and loop.saturated
    bound = abs(loop.integral)
    assert bound < 2 * M.voltage_max
    assert loop.step(dt, 0.0, currents[-1], omega) < M.voltage_max


def test_current_reference_is_limited_and_bad_input_is_named():
    loop = CurrentLoop(1.0, 100.0, 9.6, 48.0, 12.0)
    v = loop.step(1e-3, 100.0, 0.0, 0.0)
    assert v == pytest.approx(12.0)  # kp * min(100, 12) A
    with pytest.raises(ValueError, match="current"):
        loop.step(1e-3, 1.0, math.nan, 0.0)
    with pytest.raises(ValueError, match="voltage_max"):
        CurrentLoop(1.0, 1.0, 1.0, 0.0, 1.0)
    state = loop.get_state()
    loop.step(1e-3, 5.0, 0.0, 0.0)
    loop.set_state(state)
    assert loop.get_state() == state


def _stage(bandwidth=2 * math.pi * 100.0):
    return VoltageOutputStage(M.resistance, M.inductance, M.torque_constant,
                              M.back_emf_constant, M.gear_ratio, M.gear_efficiency,
                              M.voltage_max, M.current_max, bandwidth)


def test_controller_voltage_output_turns_the_torque_demand_into_a_voltage():
    controller = SlidingController.from_parameters(law="afsc", mode=3, lambda_s=1.0,
                                                   output_mode=1)
    measured = (0.0, 0.0, 1.0, 0.3, 0.0, 0.0)
    preview = controller.preview(0.0, *measured)
    assert preview.voltage_cmd == pytest.approx(M.back_emf_per_joint_speed * 0.3)
    dt, current = 1e-3, 0.05
    out = controller.step(0.0, dt, *measured, current=current)
    design = design_current_loop(M.resistance, M.inductance, dt, 2 * math.pi * 100.0)
    i_ref = out.tau_demand / M.torque_per_ampere
    assert out.tau1_cmd == out.tau_demand
    assert out.voltage_cmd == pytest.approx(design.kp * (i_ref - current)
                                            + M.back_emf_per_joint_speed * 0.3)
    state = controller.get_state()
    second = controller.step(dt, dt, *measured, current=current)
    controller.set_state(state)
    assert controller.step(dt, dt, *measured, current=current) == second
    # Torque output (no stage): no voltage.
    torque_only = SlidingController.from_parameters(law="afsc", mode=3, lambda_s=1.0)
    assert torque_only.step(0.0, dt, *measured).voltage_cmd == 0.0


def test_output_stage_names_bad_motor_parameters():
    with pytest.raises(ValueError, match="motor_inductance"):
        VoltageOutputStage(1.0, 0.0, 0.06, 0.06, 100.0, 0.8, 48.0, 10.0, 100.0)
    with pytest.raises(ValueError, match="motor_gear_efficiency"):
        VoltageOutputStage(1.0, 1e-3, 0.06, 0.06, 100.0, 1.5, 48.0, 10.0, 100.0)
    with pytest.raises(ValueError, match="current_loop_bandwidth"):
        _stage(bandwidth=-1.0)


def test_a_restored_stage_continues_exactly_when_the_period_jitters():
    # Hosts pass t_{k+1} - t_k: the period varies in its last bits, within the redesign
    # tolerance, so the running stage keeps its gains; a restored one must keep them too.
    running = _stage()
    for k in range(5):
        running.step(1e-3, 0.5, 0.1 * k, 2.0)
    state = running.get_state()
    restored = _stage()
    restored.set_state(state)
    jittered = 1e-3 * (1 + 1e-12)
    for k in range(50):
        assert restored.step(jittered, 0.5, 0.2, 2.0) == running.step(jittered, 0.5, 0.2, 2.0)
