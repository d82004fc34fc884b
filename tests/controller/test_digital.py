"""The digital SlidingController: modes, singularity guard, state, bad input, closed loop."""

import json
import math

import numpy as np
import pytest

from passive_arm.controller.digital import SlidingController
from passive_arm.plant.arm import ArmParameters
from passive_arm.plant.reduced import CouplingSingularityError
from passive_arm.plant.simulator import PassiveArmSimulator

DT = 1e-3
ARM = ArmParameters()
# m31 = m3 l3 (l3 + l1 cos(q2 + q3) + l2 cos q3) = 0 at q2 = 0:
Q3_SINGULAR = math.acos(-ARM.l3 / (ARM.l1 + ARM.l2))  # 115.28°


@pytest.mark.parametrize("mode, brakes", [(3, (1.0, 0.0)), (2, (0.0, 1.0)),
                                          (1, (1.0, 1.0))])
def test_tracking_modes_command_the_brakes_and_the_joint(mode, brakes):
    ctrl = SlidingController.from_parameters(law="boundary_layer", mode=mode)
    q = [0.1, 0.2, 0.3]
    out = ctrl.step(0.0, DT, *q, 0.0, 0.0, 0.0)
    assert (out.brake2_cmd, out.brake3_cmd) == brakes
    assert out.controlled_joint == mode
    assert out.e == pytest.approx(q[mode - 1] - out.q_ref)
    assert out.tau1_cmd == out.tau_demand  # torque output: the demand is the command


def test_singularity_holds_the_torque_and_raises_the_flag():
    ctrl = SlidingController.from_parameters(law="afsc", mode=3, ref_offset=1.5)
    first = ctrl.step(0.0, DT, 0.0, 0.0, Q3_SINGULAR - 0.3, 0.0, 0.0, 0.0)
    assert not first.singular and not first.saturated
    theta = list(ctrl.law.theta)
    assert theta != list(first.theta)  # the first sample adapted
    out = ctrl.step(DT, DT, 0.0, 0.0, Q3_SINGULAR, 0.0, 0.0, 0.0)
    assert out.singular
    assert out.tau1_cmd == first.tau1_cmd  # held, no division by m31 ~ 0
    assert ctrl.law.theta == theta  # no adaptation while the loop gain is unknown
    assert math.isfinite(out.S) and math.isfinite(out.d_hat)
    out = ctrl.step(2 * DT, DT, 0.0, 0.0, Q3_SINGULAR - 0.3, 0.0, 0.0, 0.0)
    assert not out.singular


def test_injected_nominal_model_and_its_singularity():
    from passive_arm.controller.reference import SinusoidReference
    from passive_arm.controller.sliding import ConventionalSMC

    def toy(joint, q, qd):
        if abs(q[2]) > 1.0:
            raise CouplingSingularityError("toy coupling lost")
        return 0.5, -2.0

    ctrl = SlidingController(ConventionalSMC(2.0, K=1.0, tau_max=10.0), 3, toy,
                             reference=SinusoidReference(0.0, 1.0))
    out = ctrl.step(0.0, DT, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0)
    # S = 2 * 0.5 = 1: τ = (-0.5 + 0 - 0 - 1) / -2
    assert out.tau1_cmd == pytest.approx(0.75)
    assert ctrl.step(DT, DT, 0.0, 0.0, 1.5, 0.0, 0.0, 0.0).singular


def _run(ctrl, steps):
    outs = []
    for k in range(steps):
        t = k * DT
        outs.append(ctrl.step(t, DT, 0.01 * k, 0.0, 1.0 - 0.001 * k, 0.1, 0.0, -0.5))
    return outs


@pytest.mark.parametrize("mode", [3, 0])
def test_state_round_trip_reproduces_the_continuation(mode):
    ctrl = SlidingController.from_parameters(law="afsc", mode=mode, gamma=5.0)
    _run(ctrl, 50)
    state = json.loads(json.dumps(ctrl.get_state()))
    later = [ctrl.step(0.05 + k * DT, DT, 0.3, 0.1, 0.6, 0.2, 0.0, -0.3)
             for k in range(20)]
    ctrl.set_state(state)
    again = [ctrl.step(0.05 + k * DT, DT, 0.3, 0.1, 0.6, 0.2, 0.0, -0.3)
             for k in range(20)]
    assert again == later
    assert later[-1].theta != later[0].theta  # θ really moved, so the test can fail


def test_preview_changes_no_state():
    ctrl = SlidingController.from_parameters(law="afsc", mode=0)
    before = ctrl.get_state()
    out = ctrl.preview(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    assert ctrl.output == out
    state = ctrl.get_state()
    assert state["law"] == before["law"] and state["supervisor"] == before["supervisor"]
    assert ctrl.step(0.0, DT, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0) == out


@pytest.mark.parametrize("index, name", [(0, "q1"), (2, "q3"), (4, "qd2"), (5, "qd3")])
def test_nan_measurement_is_named(index, name):
    ctrl = SlidingController.from_parameters()
    values = [0.0] * 6
    values[index] = math.nan
    with pytest.raises(ValueError, match=name):
        ctrl.step(0.0, DT, *values)


@pytest.mark.parametrize("kwargs, name", [
    (dict(lambda_s=0.0), "lambda_s"), (dict(lambda_s=-2.0), "lambda_s"),
    (dict(gamma=0.0), "gamma"), (dict(gamma=-0.07, law="csmc"), "gamma"),
    (dict(law="pid"), "law"), (dict(mode=7), "mode"), (dict(mode=-1), "mode"),
    (dict(tau_max=-1.0), "tau_max"), (dict(ref_frequency=math.nan), "ref_frequency"),
    (dict(target_q3=math.nan), "target_q3"),
])
def test_bad_parameters_are_named(kwargs, name):
    with pytest.raises(ValueError, match=name):
        SlidingController.from_parameters(**kwargs)


def test_bad_sample_period():
    ctrl = SlidingController.from_parameters()
    with pytest.raises(ValueError, match="dt"):
        ctrl.step(0.0, 0.0, *[0.0] * 6)


def _closed_loop(ctrl, t_end, q0, **plant_options):
    plant = PassiveArmSimulator(ARM, internal_step=DT, **plant_options)
    plant.reset(q0)
    rows = []
    for k in range(int(round(t_end / DT))):
        t = k * DT
        out = ctrl.step(t, DT, *plant.q, *plant.qd)
        plant.step(t, DT, out.tau1_cmd, out.brake2_cmd, out.brake3_cmd)
        rows.append((t, out.e, out.tau1_cmd, out.controlled_joint, *plant.q))
    return np.array(rows)


def test_afsc_tracks_a_sinusoid_on_link_3_with_joint_2_locked():
    # Horizontal plane, the paper's uncertainty (5.2)-(5.3) in the plant, 1 rad initial
    # error, the paper's θ0 and γ = 0.07, default sets and λ = 2 1/s.
    ctrl = SlidingController.from_parameters(law="afsc", mode=3)
    a = _closed_loop(ctrl, 10.0, (0.0, 0.0, 1.0), f_uncertainty=0.9, b_uncertainty=0.2)
    t, e = a[:, 0], a[:, 1]
    assert abs(e[0]) == pytest.approx(1.0)
    assert np.all(a[:, 5] == 0.0)  # joint 2 stayed locked
    # Measured: max |e| = 0.0435 rad over 6-10 s (0.074 over 2-6 s).
    assert np.max(np.abs(e[t >= 6.0])) < 0.06
    assert np.max(np.abs(e[(t >= 2.0) & (t < 6.0)])) < 0.1


def test_supervisor_positions_all_three_joints():
    targets = (0.5, -0.5, 0.8)
    ctrl = SlidingController.from_parameters(law="boundary_layer", mode=0,
                                             **dict(zip(("target_q1", "target_q2",
                                                         "target_q3"), targets)))
    a = _closed_loop(ctrl, 10.0, (0.0, 0.0, 0.0))  # 3 moves of 3 s + dwell
    joint = a[:, 3]
    changes = [int(joint[i]) for i in range(1, len(joint)) if joint[i] != joint[i - 1]]
    assert [int(joint[0])] + changes == [3, 2, 1]
    phase2 = joint == 2
    assert np.ptp(a[phase2, 6]) == 0.0  # joint 3 locked while link 2 moves
    assert np.ptp(a[joint == 3, 5]) == 0.0  # joint 2 locked while link 3 moves
    assert ctrl.supervisor.done
    # Measured final errors ~1e-5 rad; the settling band is 0.01 rad.
    assert a[-1, 4:7] == pytest.approx(targets, abs=0.01)
