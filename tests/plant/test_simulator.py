"""PassiveArmSimulator: integration, brakes (lock, stick-slip, impulse), disturbances,
state save/restore and input checking."""

import json
import math
import time

import numpy as np
import pytest

from passive_arm.plant.arm import ArmParameters, bias_vector, mass_matrix
from passive_arm.plant.simulator import PassiveArmSimulator

VERTICAL = ArmParameters(inclination=math.pi / 2)
HORIZONTAL = ArmParameters()
DT = 1e-3


def run(sim, duration, tau1=0.0, brake2=0.0, brake3=0.0, payload_mass=0.0, t0=0.0,
        record=False):
    """Step ``sim`` with constant inputs (``tau1`` may be a function of the simulator)."""
    rows = []
    n = round(duration / DT)
    for k in range(n):
        t = t0 + k * DT
        torque = tau1(sim, t) if callable(tau1) else tau1
        sim.step(t, DT, torque, brake2, brake3, payload_mass)
        if record:
            rows.append(sim.q + sim.qd + sim.qdd + (sim.brake2_torque, sim.brake3_torque,
                                                    sim.energy))
    return rows


def test_energy_conserved_unforced_frictionless_released():
    sim = PassiveArmSimulator(VERTICAL)
    sim.reset((0.3, 0.5, -0.4), (1.0, -1.5, 2.0))
    e0 = sim.energy
    energies = np.array(run(sim, 10.0, record=True))[:, -1]
    drift = np.max(np.abs(energies - e0)) / abs(e0)
    assert drift < 1e-6
    assert abs(e0) > 10.0  # the relative measure is against a non-vanishing energy


@pytest.mark.parametrize("brake2, brake3", [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0)])
def test_locked_joint_stays_locked_exactly(brake2, brake3):
    sim = PassiveArmSimulator(VERTICAL, brake2_capacity=1e6, brake3_capacity=math.inf)
    q0 = (0.2, -0.6, 0.9)
    sim.reset(q0, (0.5, 0.0, 0.0))
    rows = np.array(run(sim, 2.0, tau1=lambda s, t: 30.0 * math.sin(4.0 * t),
                        brake2=brake2, brake3=brake3, record=True))
    for joint, engaged in ((2, brake2), (3, brake3)):
        if engaged:
            assert np.all(rows[:, joint - 1] == q0[joint - 1])
            assert np.all(rows[:, joint + 2] == 0.0) and np.all(rows[:, joint + 5] == 0.0)
        else:
            assert np.ptp(rows[:, joint - 1]) > 0.01
    assert np.ptp(rows[:, 0]) > 0.1


def test_brake_reaction_is_the_torque_that_holds_the_joint():
    sim = PassiveArmSimulator(VERTICAL)
    sim.reset((0.4, 0.3, -0.2), (0.8, 0.0, 0.0))
    tau1 = 12.0
    run(sim, 0.3, tau1=tau1, brake2=1.0, brake3=1.0)
    generalized = (mass_matrix(sim.q, VERTICAL) @ np.array(sim.qdd)
                   + bias_vector(sim.q, sim.qd, VERTICAL))
    np.testing.assert_allclose(generalized, [tau1, sim.brake2_torque, sim.brake3_torque],
                               rtol=1e-12, atol=1e-12)


def gravity_hold_torques(q, params):
    """Joint-1 torque cancelling gravity with joints 2, 3 held, and joint 2's need."""
    c = bias_vector(q, (0.0, 0.0, 0.0), params)
    return c[0], c[1]


def test_brake_under_capacity_holds_above_slips():
    q0 = (0.0, 0.0, 0.0)  # stretched out horizontally in the vertical plane
    tau1, needed = gravity_hold_torques(q0, VERTICAL)
    assert needed == pytest.approx(9.81 * (1.4 * 1.3 + 0.65 * 1.2))
    holding = PassiveArmSimulator(VERTICAL, brake2_capacity=1.05 * needed)
    holding.reset(q0)
    run(holding, 0.01, tau1=tau1, brake2=1.0, brake3=1.0)
    assert holding.locked2 and holding.q[1] == 0.0
    assert holding.brake2_torque == pytest.approx(needed, rel=1e-9)

    slipping = PassiveArmSimulator(VERTICAL, brake2_capacity=0.8 * needed)
    slipping.reset(q0)
    run(slipping, 0.01, tau1=tau1, brake2=1.0, brake3=1.0)
    assert not slipping.locked2
    assert slipping.qd[1] < 0.0 and slipping.q[1] < 0.0  # falls
    assert slipping.brake2_torque == 0.8 * needed  # kinetic torque opposes the fall


def test_partial_command_scales_capacity():
    q0 = (0.0, 0.0, 0.0)
    tau1, needed = gravity_hold_torques(q0, VERTICAL)
    sim = PassiveArmSimulator(VERTICAL, brake2_capacity=2.0 * needed)
    sim.reset(q0)
    run(sim, 0.01, tau1=tau1, brake2=0.6, brake3=1.0)
    assert sim.locked2
    run(sim, 0.01, tau1=tau1, brake2=0.4, brake3=1.0, t0=0.01)
    assert not sim.locked2 and sim.brake2_torque == pytest.approx(0.8 * needed)


def test_slipping_joint_relocks_when_it_stops():
    """Links 2+3 fall from horizontal against a brake weaker than gravity's pull, slow down
    as the pull fades and lock where the brake can hold them (stick-slip-stick)."""
    q0 = (0.0, 0.0, 0.0)
    _, needed = gravity_hold_torques(q0, VERTICAL)
    capacity = 0.8 * needed
    sim = PassiveArmSimulator(VERTICAL, brake2_capacity=capacity)
    sim.reset(q0)

    def hold_joint1(s, t):  # stiff PD plus gravity compensation keeps link 1 still
        g1 = gravity_hold_torques(s.q, VERTICAL)[0]
        return g1 - 4000.0 * s.q[0] - 400.0 * s.qd[0]

    rows = np.array(run(sim, 3.0, tau1=hold_joint1, brake2=1.0, brake3=1.0, record=True))
    speeds2 = rows[:, 4]
    assert speeds2.min() < -0.1  # it slipped
    stopped = np.flatnonzero(speeds2 == 0.0)
    assert stopped.size and np.all(speeds2[stopped[0]:] == 0.0)  # locked for good
    assert sim.locked2
    q2_final = sim.q[1]
    assert np.all(rows[stopped[0]:, 1] == q2_final)
    assert -math.pi / 2 < q2_final < -0.1
    assert abs(sim.brake2_torque) <= capacity


def test_stop_inside_a_step_is_located_accurately():
    """Joint 3 slips to a stop against its brake in a horizontal plane (zero angular
    momentum, so nothing pulls it once it stops); with the crossing located, 1 ms steps
    agree with 0.1 ms steps to RK4 accuracy (a crossing handled at step ends only would be
    off by about the step length)."""
    q0 = (0.0, 0.4, 0.3)
    m = mass_matrix(q0, HORIZONTAL)
    qd0 = (-m[0, 2] / m[0, 0] * 1.3, 0.0, 1.3)
    finals = []
    for internal_step in (1e-3, 1e-4):
        sim = PassiveArmSimulator(HORIZONTAL, brake3_capacity=1.0,
                                  internal_step=internal_step)
        sim.reset(q0, qd0)
        rows = np.array(run(sim, 1.5, brake2=1.0, brake3=1.0, record=True))
        assert sim.locked3 and sim.qd[2] == 0.0 and abs(sim.qd[0]) < 1e-12
        stop = np.flatnonzero(rows[:, 5] == 0.0)[0]
        assert 0.1 < stop * DT < 1.4 and np.all(rows[stop:, 2] == sim.q[2])
        finals.append(np.array(sim.q + sim.qd))
    np.testing.assert_allclose(finals[0], finals[1], rtol=0.0, atol=1e-9)


def test_lock_breaking_inside_a_step_is_located_accurately():
    """Links swing down in a vertical plane with joint 3 ideally locked and brake 2 of
    5 N·m: the torque joint 2 needs grows with the swing until the brake gives way after
    0.1-1 s; 1 ms and 0.1 ms internal steps agree on the motion after that."""
    finals = []
    for internal_step in (1e-3, 1e-4):
        sim = PassiveArmSimulator(VERTICAL, brake2_capacity=5.0, internal_step=internal_step)
        sim.reset((1.2, -0.3, 0.4))
        rows = np.array(run(sim, 1.0, brake2=1.0, brake3=1.0, record=True))
        slipping = np.flatnonzero(rows[:, 4] != 0.0)
        assert 100 < slipping[0] < 990
        assert np.all(rows[:slipping[0], 1] == -0.3)
        assert np.all(np.abs(rows[:slipping[0], 9]) <= 5.0)
        assert np.all(np.abs(rows[slipping[0]:, 9]) == 5.0)
        finals.append(np.array(sim.q + sim.qd))
    np.testing.assert_allclose(finals[0], finals[1], rtol=0.0, atol=1e-9)


def test_ideal_brake_engaging_on_moving_joint_stops_it_conserving_other_momenta():
    sim = PassiveArmSimulator(HORIZONTAL, internal_step=1e-9)
    q0, qd0 = (0.1, 0.7, -0.5), (0.4, 1.2, -0.8)
    sim.reset(q0, qd0)
    momentum_before = mass_matrix(q0, HORIZONTAL) @ np.array(qd0)
    sim.step(0.0, 1e-9, 0.0, 1.0, 0.0)  # a tiny step: the impulse, hardly any motion
    assert sim.locked2 and sim.qd[1] == 0.0
    momentum_after = mass_matrix(sim.q, HORIZONTAL) @ np.array(sim.qd)
    np.testing.assert_allclose(momentum_after[[0, 2]], momentum_before[[0, 2]], rtol=1e-6)
    energy_before = 0.5 * np.array(qd0) @ momentum_before
    assert sim.energy < energy_before


def test_released_brake_gives_free_joint():
    free = PassiveArmSimulator(VERTICAL)
    braked_released = PassiveArmSimulator(VERTICAL, brake2_capacity=5.0,
                                          brake3_capacity=5.0)
    for sim in (free, braked_released):
        sim.reset((0.3, 0.2, 0.1), (0.0, 0.5, 0.0))
        run(sim, 0.5, tau1=1.0)
    assert free.q == braked_released.q and free.qd == braked_released.qd
    assert braked_released.brake2_torque == 0.0


def test_payload_is_added_to_the_tip_mass():
    with_payload = PassiveArmSimulator(VERTICAL)
    heavy_tip = PassiveArmSimulator(ArmParameters(m3=0.65 + 1.85, inclination=math.pi / 2))
    for sim, payload in ((with_payload, 1.85), (heavy_tip, 0.0)):
        sim.reset((0.3, 0.2, 0.1), (0.0, 0.5, 0.0))
        run(sim, 0.5, tau1=2.0, brake2=1.0, payload_mass=payload)
    np.testing.assert_allclose(with_payload.q + with_payload.qd,
                               heavy_tip.q + heavy_tip.qd, rtol=1e-13, atol=1e-13)
    assert with_payload.energy == pytest.approx(heavy_tip.energy, rel=1e-13)


def test_friction_dissipates_energy():
    sim = PassiveArmSimulator(HORIZONTAL, friction_viscous=0.5, friction_coulomb=0.3)
    sim.reset((0.0, 0.5, 0.5), (1.0, -1.0, 2.0))
    energies = np.array(run(sim, 3.0, record=True))[:, -1]
    assert np.all(np.diff(energies) <= 1e-12)
    assert energies[-1] < 0.7 * energies[0]


def test_joint1_disturbances():
    """Both joints locked in a horizontal plane: qdd1 = (τ1 + disturbance) / m11."""
    amplitude, frequency = 0.7, 25.0
    sim = PassiveArmSimulator(HORIZONTAL, hf_disturbance_amplitude=amplitude,
                              hf_disturbance_frequency=frequency)
    sim.reset((0.0, 0.4, -0.3))
    m11 = mass_matrix((0.0, 0.4, -0.3), HORIZONTAL)[0, 0]
    t = 0.0
    for k in range(37):
        sim.step(t, DT, 1.5, 1.0, 1.0)
        t = (k + 1) * DT
    expected = (1.5 + amplitude * math.sin(2 * math.pi * frequency * t)) / m11
    assert sim.qdd[0] == pytest.approx(expected, rel=1e-12)

    def random_run(seed, std=0.5):
        s = PassiveArmSimulator(HORIZONTAL, disturbance_std=std, disturbance_seed=seed)
        s.reset((0.0, 0.4, -0.3))
        return np.array(run(s, 0.05, brake2=1.0, brake3=1.0, record=True))[:, 6]

    torques = random_run(3) * m11
    assert np.array_equal(torques, random_run(3) * m11)
    assert not np.array_equal(torques, random_run(4) * m11)
    assert 0.2 < np.std(torques) < 1.0 and np.unique(torques).size == torques.size


def test_communication_step_not_a_multiple_of_internal_step():
    """dt = 2.5 internal steps: two full internal steps and a half one."""
    coarse = PassiveArmSimulator(VERTICAL, internal_step=1e-3)
    fine = PassiveArmSimulator(VERTICAL, internal_step=1e-5)
    for sim in (coarse, fine):
        sim.reset((0.3, 0.2, 0.1), (0.0, 0.5, 0.0))
        for k in range(40):
            sim.step(k * 2.5e-3, 2.5e-3, 1.0)
    np.testing.assert_allclose(coarse.q + coarse.qd, fine.q + fine.qd, atol=1e-9)


def all_features_simulator():
    return PassiveArmSimulator(
        VERTICAL, brake2_capacity=30.0, brake3_capacity=8.0, f_uncertainty=0.9,
        b_uncertainty=0.2, friction_viscous=0.02, friction_coulomb=0.05,
        disturbance_std=0.3, disturbance_seed=7, hf_disturbance_amplitude=0.2)


def test_state_round_trip_reproduces_the_continuation_exactly():
    def controls(s, t):
        return 20.0 * math.sin(2.0 * t) - 5.0 * s.qd[0]

    sim = all_features_simulator()
    sim.reset((0.1, 0.2, -0.3), (0.0, 0.5, -0.5))
    brake_schedule = [(1.0, 1.0), (0.3, 1.0), (1.0, 0.0), (1.0, 0.7)]
    t = 0.0
    for brakes in brake_schedule[:2]:
        run(sim, 0.25, tau1=controls, brake2=brakes[0], brake3=brakes[1], t0=t)
        t += 0.25
    saved = json.loads(json.dumps(sim.get_state()))

    def continuation(s):
        rows = []
        for k, brakes in enumerate(brake_schedule[2:]):
            rows += run(s, 0.25, tau1=controls, brake2=brakes[0], brake3=brakes[1],
                        t0=t + 0.25 * k, record=True)
        return rows

    first = continuation(sim)
    other = all_features_simulator()
    other.set_state(saved)
    assert continuation(other) == first
    sim.set_state(saved)
    assert continuation(sim) == first
    # The continuation has stick and slip phases on both joints.
    speeds = np.array(first)[:, 4:6]
    assert np.all(np.any(speeds == 0.0, axis=0)) and np.all(np.any(speeds != 0.0, axis=0))


def test_reset_restarts_random_sequence():
    sim = all_features_simulator()
    sim.reset((0.1, 0.2, -0.3))
    first = run(sim, 0.05, tau1=1.0, brake2=1.0, record=True)
    sim.reset((0.1, 0.2, -0.3))
    assert run(sim, 0.05, tau1=1.0, brake2=1.0, record=True) == first


@pytest.mark.parametrize("kwargs, name", [
    (dict(tau1=math.nan), "tau1"), (dict(tau1=math.inf), "tau1"),
    (dict(brake2=math.nan), "brake2"), (dict(brake3=1.5), "brake3"),
    (dict(brake2=-0.1), "brake2"), (dict(payload_mass=-1.0), "payload_mass"),
    (dict(payload_mass=math.nan), "payload_mass"), (dict(dt=0.0), "dt"),
    (dict(dt=5e-4), "internal_step"), (dict(t=math.nan), "t")])
def test_bad_step_input_names_the_variable(kwargs, name):
    sim = PassiveArmSimulator(HORIZONTAL)
    args = dict(t=0.0, dt=1e-3, tau1=0.0, brake2=0.0, brake3=0.0, payload_mass=0.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=rf"\b{name} = "):
        sim.step(**args)


@pytest.mark.parametrize("kwargs, name", [
    (dict(internal_step=0.0), "internal_step"), (dict(internal_step=math.nan),
                                                 "internal_step"),
    (dict(brake2_capacity=-1.0), "brake2_capacity"),
    (dict(brake3_capacity=math.nan), "brake3_capacity"),
    (dict(uncertainty_period=0.0), "uncertainty_period"),
    (dict(f_uncertainty=math.inf), "f_uncertainty"),
    (dict(friction_viscous=-0.1), "friction_viscous"),
    (dict(friction_coulomb=math.nan), "friction_coulomb"),
    (dict(disturbance_std=-1.0), "disturbance_std"),
    (dict(disturbance_seed=1.5), "disturbance_seed"),
    (dict(hf_disturbance_frequency=0.0), "hf_disturbance_frequency")])
def test_bad_parameter_names_the_variable(kwargs, name):
    with pytest.raises(ValueError, match=rf"\b{name} = "):
        PassiveArmSimulator(HORIZONTAL, **kwargs)


def test_diverging_motion_raises_instead_of_returning_nan():
    sim = PassiveArmSimulator(HORIZONTAL)
    with pytest.raises(ValueError, match="diverged"):
        for k in range(100):
            sim.step(k * DT, DT, 1e300)


def test_bad_initial_state_names_the_variable():
    sim = PassiveArmSimulator(HORIZONTAL)
    with pytest.raises(ValueError, match=r"\bq2_0 = nan"):
        sim.reset((0.0, math.nan, 0.0))
    with pytest.raises(ValueError, match=r"\bqd3_0 = inf"):
        sim.reset((0.0, 0.0, 0.0), (0.0, 0.0, math.inf))


def test_initialize_gives_the_outputs_of_the_first_step_start():
    from passive_arm.plant.reduced import reduced_model

    sim = PassiveArmSimulator(VERTICAL, brake2_capacity=100.0)
    q0, qd0 = (0.2, 0.3, -0.4), (0.5, 0.0, 0.7)
    sim.reset(q0, qd0)
    sim.initialize(0.0, 4.0, 1.0, 0.0)
    assert sim.locked2 and sim.q == q0 and sim.qd == qd0
    f, b = reduced_model(3, q0, qd0, VERTICAL)
    assert sim.qdd[2] == pytest.approx(f + b * 4.0, rel=1e-12)
    state = sim.get_state()
    sim.initialize(0.0, 4.0, 1.0, 0.0)
    assert sim.get_state() == state
    stepped = PassiveArmSimulator(VERTICAL, brake2_capacity=100.0)
    stepped.reset(q0, qd0)
    for s in (sim, stepped):
        s.step(0.0, DT, 4.0, 1.0, 0.0)
    assert sim.get_state() == stepped.get_state()


@pytest.mark.parametrize("internal_step, dt", [(1e-12, 1e-3), (1e-3, 1e6)])
def test_a_step_that_would_take_too_many_internal_steps_is_refused(internal_step, dt):
    sim = PassiveArmSimulator(ArmParameters(), internal_step=internal_step)
    sim.initialize(0.0, 0.0, 1.0, 0.0, 0.0)
    started = time.perf_counter()
    with pytest.raises(ValueError, match=r"internal_step = .* RK4 steps .*at most 1000000"):
        sim.step(0.0, dt, 1.0, 1.0, 0.0)
    assert time.perf_counter() - started < 1.0
