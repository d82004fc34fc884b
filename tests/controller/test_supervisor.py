"""Brake logic and point-to-point sequencing; the quintic reference it uses."""

import json
import math

import pytest

from passive_arm.controller.reference import QuinticReference, SinusoidReference
from passive_arm.controller.supervisor import PointToPointSupervisor, brake_commands

TARGETS = (0.5, -0.4, 0.8)
DT = 0.01


def test_brakes_for_each_controlled_joint():
    assert brake_commands(3) == (1.0, 0.0)  # link 3: joint 2 locked, joint 3 free
    assert brake_commands(2) == (0.0, 1.0)  # link 2: joint 3 locked
    assert brake_commands(1) == (1.0, 1.0)  # link 1: both locked
    with pytest.raises(ValueError, match="controlled_joint"):
        brake_commands(4)


def test_quintic_reference_boundary_values_and_derivatives():
    ref = QuinticReference(0.2, 1.2, start_time=1.0, duration=2.0)
    assert ref.evaluate(0.5) == (0.2, 0.0, 0.0)
    assert ref.evaluate(3.5) == (1.2, 0.0, 0.0)
    q, qd, qdd = ref.evaluate(2.0)  # midpoint: half way, peak speed 15/8 * 1/2, qdd 0
    assert q == pytest.approx(0.7)
    assert qd == pytest.approx(15.0 / 16.0)
    assert qdd == pytest.approx(0.0, abs=1e-12)
    h = 1e-6
    for t in (1.3, 2.4, 2.9):
        assert ref.evaluate(t)[1] == pytest.approx(
            (ref.evaluate(t + h)[0] - ref.evaluate(t - h)[0]) / (2 * h), rel=1e-6)
        assert ref.evaluate(t)[2] == pytest.approx(
            (ref.evaluate(t + h)[1] - ref.evaluate(t - h)[1]) / (2 * h), rel=1e-5)


def test_sinusoid_reference_derivatives():
    ref = SinusoidReference(0.5, 2.0, offset=0.1)
    assert ref.evaluate(0.0) == (0.1, 1.0, 0.0)
    h = 1e-6
    t = 0.7
    assert ref.evaluate(t)[1] == pytest.approx(
        (ref.evaluate(t + h)[0] - ref.evaluate(t - h)[0]) / (2 * h), rel=1e-7)
    assert ref.evaluate(t)[2] == pytest.approx(
        (ref.evaluate(t + h)[1] - ref.evaluate(t - h)[1]) / (2 * h), rel=1e-6)


def _track_perfectly(sup, t_end, q0=(0.0, 0.0, 0.0), qd_offset=0.0):
    """Feed the supervisor a plant that follows its reference exactly."""
    q = list(q0)
    qd = [0.0, 0.0, 0.0]
    log = []
    for k in range(int(round(t_end / DT))):
        t = k * DT
        joint, q_ref, qd_ref, _, switched = sup.update(t, DT, q, qd)
        log.append((t, joint, switched, brake_commands(joint)))
        q[joint - 1] = q_ref
        qd = [0.0, 0.0, 0.0]
        qd[joint - 1] = qd_ref + qd_offset
    return log, q


def test_sequence_3_2_1_switches_brakes_when_settled():
    sup = PointToPointSupervisor(TARGETS, move_duration=1.0, dwell_time=0.1)
    log, q = _track_perfectly(sup, 5.0)
    switches = [(t, joint) for t, joint, switched, _ in log if switched]
    # Each move lasts 1 s; settled (inside the bands) from its end, the phase ends after
    # the 0.1 s dwell.
    assert [j for _, j in switches] == [2, 1]
    assert switches[0][0] == pytest.approx(1.1, abs=1.5 * DT)
    assert switches[1][0] == pytest.approx(2.2, abs=3 * DT)
    brakes = {joint: b for _, joint, _, b in log}
    assert brakes == {3: (1.0, 0.0), 2: (0.0, 1.0), 1: (1.0, 1.0)}
    assert sup.done
    assert q == pytest.approx(list(TARGETS))
    # After the last phase the supervisor holds joint 1 with both brakes.
    assert log[-1][1] == 1 and log[-1][3] == (1.0, 1.0)


def test_no_switch_while_the_speed_is_outside_the_band():
    sup = PointToPointSupervisor(TARGETS, move_duration=1.0, velocity_tolerance=0.02)
    log, _ = _track_perfectly(sup, 3.0, qd_offset=0.05)
    assert not any(switched for _, _, switched, _ in log)
    assert sup.controlled_joint == 3 and not sup.done


def test_dwell_restarts_when_the_joint_leaves_the_band():
    sup = PointToPointSupervisor(TARGETS, move_duration=0.5, dwell_time=0.2,
                                 position_tolerance=0.01)
    q = [0.0, 0.0, TARGETS[2]]
    qd = [0.0, 0.0, 0.0]
    sup.update(0.0, DT, q, qd)  # starts the move from q3 = target
    t = 0.5
    for _ in range(15):  # 0.15 s inside
        sup.update(t, DT, q, qd)
        t += DT
    sup.update(t, DT, [0.0, 0.0, TARGETS[2] + 0.05], qd)  # one sample outside
    t += DT
    assert sup.settled_for == 0.0
    for _ in range(15):
        joint = sup.update(t, DT, q, qd)[0]
        t += DT
    assert joint == 3  # 0.15 s < dwell again
    for _ in range(10):
        joint = sup.update(t, DT, q, qd)[0]
        t += DT
    assert joint == 2


def test_state_round_trip_is_json():
    sup = PointToPointSupervisor(TARGETS, move_duration=1.0, dwell_time=0.1)
    _track_perfectly(sup, 1.5)
    state = json.loads(json.dumps(sup.get_state()))
    other = PointToPointSupervisor(TARGETS, move_duration=1.0, dwell_time=0.1)
    other.set_state(state)
    q, qd = [0.1, -0.2, 0.3], [0.0, 0.0, 0.0]
    assert other.update(1.7, DT, q, qd) == sup.update(1.7, DT, q, qd)
    assert other.get_state() == sup.get_state()


@pytest.mark.parametrize("kwargs, name", [
    (dict(order=(1, 2, 3)), "order"),
    (dict(order=(3, 3, 1)), "order"),
    (dict(move_duration=0.0), "move_duration"),
    (dict(dwell_time=-1.0), "dwell_time"),
    (dict(position_tolerance=math.nan), "position_tolerance"),
])
def test_bad_supervisor_parameters(kwargs, name):
    with pytest.raises(ValueError, match=name):
        PointToPointSupervisor(TARGETS, **kwargs)


def test_bad_target_is_named():
    with pytest.raises(ValueError, match="target_q2"):
        PointToPointSupervisor((0.0, math.inf, 0.0))
