"""The master on the real PassiveArm and SlidingController FMUs, against the monolithic
solution: the same plant and controller cores called in a plain Python loop.

The paper scenario with the boundary-layer law (smooth, so the solution converges as the
step shrinks; CSMC's sgn S chatters at the step's frequency), without the random
disturbance (drawn per internal step) and with the plant's RK4 step equal to the
communication step.
"""

import math

import numpy as np
import pytest

from passive_arm.controller.digital import SlidingController
from passive_arm.controller.digital import PARAMETERS as CONTROLLER_PARAMETERS
from passive_arm.engine.fmi import model_description
from passive_arm.engine.master import run
from passive_arm.engine.scenario import ScenarioError, Scenario, load_scenario
from passive_arm.plant.arm import ArmParameters
from passive_arm.plant.simulator import PassiveArmSimulator

STOP_TIME = 1.0
REFERENCE_STEP = 2.5e-4


def paper_short(step, scheme="gauss-seidel", stop_time=STOP_TIME) -> dict:
    data = load_scenario("paper_boundary_layer").to_dict()
    data["experiment"].update(stop_time=stop_time, step=step, scheme=scheme,
                              record_interval=step)
    data["events"] = []
    data["components"]["plant"]["parameters"].update(internal_step=step, disturbance_std=0.0)
    return data


def settings(fmu_path, component: dict) -> dict:
    """Every parameter and input start value of a component: the FMU's defaults, then the
    scenario's."""
    values = {}
    for v in model_description(fmu_path).modelVariables:
        if v.causality in ("parameter", "input"):
            values[v.name] = int(v.start) if v.type == "Integer" else float(v.start)
    return {**values, **component["parameters"], **component["start"]}


def monolithic(data: dict, fmu_dir, step: float) -> np.ndarray:
    """q3 at every step of the plain loop: the controller samples the plant's state and its
    command is held over the step (what Gauss-Seidel, controller first, does)."""
    p = settings(fmu_dir / "PassiveArm.fmu", data["components"]["plant"])
    c = settings(fmu_dir / "SlidingController.fmu", data["components"]["controller"])
    assert c["output_mode"] == 0

    def arm(s):
        return ArmParameters(s["l1"], s["l2"], s["l3"], s["m1"], s["m2"], s["m3"], s["g"],
                             s["inclination"])

    plant = PassiveArmSimulator(
        arm(p), brake2_capacity=p["brake2_capacity"] or math.inf,
        brake3_capacity=p["brake3_capacity"] or math.inf,
        f_uncertainty=p["f_uncertainty"], b_uncertainty=p["b_uncertainty"],
        uncertainty_period=p["uncertainty_period"], friction_viscous=p["friction_viscous"],
        friction_coulomb=p["friction_coulomb"],
        friction_smoothing_speed=p["friction_smoothing_speed"],
        disturbance_std=p["disturbance_std"], disturbance_seed=p["disturbance_seed"],
        hf_disturbance_amplitude=p["hf_disturbance_amplitude"],
        hf_disturbance_frequency=p["hf_disturbance_frequency"], internal_step=step)
    plant.reset((p["q1_0"], p["q2_0"], p["q3_0"]), (p["qd1_0"], p["qd2_0"], p["qd3_0"]))
    plant.initialize(0.0, p["tau1"], p["brake2"], p["brake3"], p["payload_mass"])
    control = SlidingController.from_parameters(
        **{p.name: c[p.name] for p in CONTROLLER_PARAMETERS if p.name in c})
    q3 = [plant.q[2]]
    for k in range(round(data["experiment"]["stop_time"] / step)):
        t = k * step
        control.step(t, step, *plant.q, *plant.qd)
        out = control.output
        plant.step(t, step, out.tau1_cmd, out.brake2_cmd, out.brake3_cmd, p["payload_mass"])
        q3.append(plant.q[2])
    return np.array(q3)


def test_gauss_seidel_is_the_plain_loop_to_round_off(fmu_dir):
    data = paper_short(2e-3, stop_time=0.5)
    result = run(Scenario.from_dict(data), fmu_dir, build=False)
    assert result.status == "ok", result.error
    np.testing.assert_allclose(result.signals["plant.q3"], monolithic(data, fmu_dir, 2e-3),
                               rtol=0, atol=1e-12)
    assert result.units["plant.q3"] == "rad" and result.units["controller.singular"] == ""
    assert set(result.signals["controller.singular"]) <= {0.0, 1.0}


def test_both_schemes_converge_to_the_monolithic_solution(fmu_dir):
    reference = monolithic(paper_short(REFERENCE_STEP), fmu_dir, REFERENCE_STEP)
    errors = {}
    for scheme in ("gauss-seidel", "jacobi"):
        for step in (4e-3, 2e-3, 1e-3):
            result = run(Scenario.from_dict(paper_short(step, scheme)), fmu_dir, build=False)
            assert result.status == "ok", result.error
            stride = round(step / REFERENCE_STEP)
            exact = reference[::stride]
            errors[scheme, step] = float(np.max(np.abs(result.signals["plant.q3"] - exact)))
    for scheme in ("gauss-seidel", "jacobi"):
        e4, e2, e1 = (errors[scheme, step] for step in (4e-3, 2e-3, 1e-3))
        # Both sample-and-hold couplings are first order in the step.
        assert e4 > e2 > e1, errors
        assert e4 / e1 > 3.0, errors
    for step in (4e-3, 2e-3, 1e-3):
        assert errors["gauss-seidel", step] <= errors["jacobi", step], errors


def test_payload_event_reaches_the_plant_at_its_time(fmu_dir):
    data = paper_short(1e-3, stop_time=0.2)
    data["events"] = [{"time": 0.1, "set": {"plant.payload_mass": 1.85}}]
    data["experiment"]["record"] = ["plant.energy", "plant.qdd3"]
    with_event = run(Scenario.from_dict(data), fmu_dir, build=False)
    data["events"] = []
    without = run(Scenario.from_dict(data), fmu_dir, build=False)
    differs = with_event.time[with_event.signals["plant.qdd3"] != without.signals["plant.qdd3"]]
    # Identical up to the step that starts at 0.1 s, different from its end on.
    assert differs.min() == pytest.approx(0.101)


def test_bad_input_to_the_plant_is_refused_before_the_run_by_its_declared_range(fmu_dir):
    # (The FMU's own check of the same value, for hosts that ignore min/max, is tested in
    # tests/fmus/test_passive_arm.py.)
    data = paper_short(1e-3, stop_time=0.2)
    data["events"] = [{"time": 0.05, "set": {"plant.payload_mass": -1.0}}]
    with pytest.raises(ScenarioError, match=r"events\[0\]\.set\.plant\.payload_mass \(event at t = "
                                            r"0.05 s\) = -1.0 "
                                            r"is outside the range of payload_mass: >= 0 kg"):
        run(Scenario.from_dict(data), fmu_dir, build=False)
