"""The master's coupling on toy FMUs whose co-simulated result is known exactly.

The toy closed loop is a rotor ``m x'' = u`` under a sampled PD law ``u = -kp x - kd v``.
Its continuous (monolithic) solution is ``expm(A t) x0``; each coupling scheme is a known
discrete recursion, so the tests check the master's semantics to round-off and the
convergence of both schemes to the monolithic solution as the step shrinks.
"""

import math
import tracemalloc

import numpy as np
import pytest
from scipy.linalg import expm

from support.toys import build_toys, closed_loop_scenario
from passive_arm.engine.master import run
from passive_arm.engine.scenario import Scenario

KP, KD, M, X0 = 4.0, 2.0, 1.0, 1.0


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("toys")
    build_toys(root / "models", root / "fmus")
    return root / "fmus"


def recursion(h, n_steps, lag="none", controller_multiple=1):
    """Angle of the sampled loop at every step. The controller samples (x, v) every
    ``controller_multiple`` steps; the plant uses its newest command (``lag="none"``),
    the same but 0 (its initial output) on the first step (``"first"``), or the command
    of the controller's previous step, 0 before its first (``"one"``)."""
    x, v = X0, 0.0
    held, previous = 0.0, 0.0
    xs = [x]
    for k in range(n_steps):
        if k % controller_multiple == 0:
            previous, held = held, -KP * x - KD * v
        u = {"none": held, "first": held if k else 0.0, "one": previous}[lag]
        x, v = x + v * h + 0.5 * u / M * h * h, v + u / M * h
        xs.append(x)
    return np.array(xs)


def monolithic(h, n_steps):
    """The continuous closed loop, exactly, at ``k h``."""
    transition = expm(np.array([[0.0, 1.0], [-KP / M, -KD / M]]) * h)
    states = [np.array([X0, 0.0])]
    for _ in range(n_steps):
        states.append(transition @ states[-1])
    return np.array(states)[:, 0]


@pytest.mark.parametrize("scheme, order, lag", [
    # The controller first: the plant steps with the command computed from its state.
    ("gauss-seidel", ("controller", "plant"), "none"),
    # The plant first: the controller then reads the new state, so the plant's next step
    # uses it; only the very first step runs on the controller's initial output.
    ("gauss-seidel", ("plant", "controller"), "first"),
    # Jacobi: one step of delay.
    ("jacobi", ("controller", "plant"), "one"),
])
def test_schemes_are_the_expected_recursions(fmu_dir, scheme, order, lag):
    h, stop = 0.01, 1.0
    result = run(closed_loop_scenario(fmu_dir, scheme, h, stop, order), fmu_dir)
    assert result.status == "ok", result.error
    expected = recursion(h, round(stop / h), lag)
    np.testing.assert_allclose(result.time, np.arange(len(expected)) * h, atol=1e-12)
    np.testing.assert_allclose(result.signals["plant.x"], expected, rtol=0, atol=1e-12)


def test_both_schemes_converge_to_the_monolithic_solution(fmu_dir):
    stop = 2.0
    errors = {}
    for scheme in ("gauss-seidel", "jacobi"):
        for h in (4e-3, 2e-3, 1e-3):
            result = run(closed_loop_scenario(fmu_dir, scheme, h, stop), fmu_dir)
            exact = monolithic(h, round(stop / h))
            errors[scheme, h] = float(np.max(np.abs(result.signals["plant.x"] - exact)))
    for scheme in ("gauss-seidel", "jacobi"):
        e4, e2, e1 = (errors[scheme, h] for h in (4e-3, 2e-3, 1e-3))
        assert e4 > e2 > e1
        # First order: halving the step halves the error.
        assert 1.7 < e4 / e2 < 2.3 and 1.7 < e2 / e1 < 2.3, errors
    for h in (4e-3, 2e-3, 1e-3):
        assert errors["gauss-seidel", h] <= errors["jacobi", h]


def test_multi_rate_controller_steps_every_n_base_steps(fmu_dir):
    h, stop, n = 1e-3, 0.2, 4
    scenario = closed_loop_scenario(fmu_dir, "gauss-seidel", h, stop)
    scenario["components"]["controller"]["step_multiple"] = n
    result = run(scenario, fmu_dir)
    assert result.status == "ok", result.error
    n_steps = round(stop / h)
    np.testing.assert_allclose(result.signals["plant.x"],
                               recursion(h, n_steps, "none", controller_multiple=n),
                               rtol=0, atol=1e-12)
    steps = result.signals["controller.steps"]
    assert steps[-1] == n_steps // n
    # The controller's step count rises only on its own grid.
    rises = result.time[1:][np.diff(steps) > 0]
    np.testing.assert_allclose(rises, np.arange(1, n_steps // n + 1) * n * h - (n - 1) * h)
    assert result.signals["controller.last_t"][-1] == pytest.approx((n_steps - n) * h)


def test_jacobi_multi_rate_runs_the_same_grid(fmu_dir):
    scenario = closed_loop_scenario(fmu_dir, "jacobi", 1e-3, 0.1)
    scenario["components"]["plant"]["step_multiple"] = 2
    result = run(scenario, fmu_dir)
    assert result.status == "ok", result.error
    assert result.signals["controller.steps"][-1] == 100


@pytest.mark.parametrize("event_time, first_seen", [(0.05, 0.06), (0.055, 0.07),
                                                     (0.0, 0.01)])
def test_event_sets_the_input_before_the_step_starting_at_its_time(fmu_dir, event_time,
                                                                   first_seen):
    scenario = closed_loop_scenario(fmu_dir, "gauss-seidel", 0.01, 0.2)
    scenario["events"] = [{"time": event_time, "set": {"plant.bias": 3.0}}]
    result = run(scenario, fmu_dir)
    seen = result.signals["plant.bias_seen"]
    on = result.time >= first_seen - 1e-9
    assert np.all(seen[on] == 3.0) and np.all(seen[~on] == 0.0)


def test_events_fire_once_each_in_time_order(fmu_dir):
    scenario = closed_loop_scenario(fmu_dir, "jacobi", 0.01, 0.2)
    scenario["events"] = [{"time": 0.1, "set": {"plant.bias": 2.0}},
                          {"time": 0.03, "set": {"plant.bias": 1.0}}]
    result = run(scenario, fmu_dir)
    seen = result.signals["plant.bias_seen"]
    changes = result.time[1:][np.diff(seen) != 0]
    np.testing.assert_allclose(changes, [0.04, 0.11])
    assert seen[-1] == 2.0


def test_decimated_recording_samples_the_full_run(fmu_dir):
    h = 1e-3
    full = run(closed_loop_scenario(fmu_dir, "gauss-seidel", h, 0.103), fmu_dir)
    decimated = run(closed_loop_scenario(fmu_dir, "gauss-seidel", h, 0.103,
                                         record_interval=0.01,
                                         record=["plant.x", "controller.u"]), fmu_dir)
    assert list(decimated.signals) == ["plant.x", "controller.u"]
    # Every 10th sample, and the stop time (off the 10 ms grid) as the last one.
    expected_times = [*np.arange(11) * 0.01, 0.103]
    np.testing.assert_allclose(decimated.time, expected_times, atol=1e-12)
    pick = [round(t / h) for t in expected_times]
    for name in ("plant.x", "controller.u"):
        np.testing.assert_array_equal(decimated.signals[name], full.signals[name][pick])
    assert decimated.units == {"plant.x": "rad", "controller.u": "N.m"}


def test_memory_does_not_grow_with_run_length_when_recording_is_decimated(fmu_dir):
    def peak(stop):
        scenario = closed_loop_scenario(fmu_dir, "gauss-seidel", 0.01, stop,
                                        record_interval=0.5)
        tracemalloc.start()
        result = run(scenario, fmu_dir)
        _, peak_bytes = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert result.status == "ok"
        return peak_bytes

    peak(0.5)  # warm the caches (extraction, model descriptions)
    short, long = peak(2.0), peak(40.0)
    # 3800 more steps; the recorded samples grow by 76 rows of 8 doubles (5 kB).
    assert long - short < 20_000, (short, long)


def test_initial_outputs_reach_connected_inputs_before_the_first_step(fmu_dir):
    scenario = closed_loop_scenario(fmu_dir, "gauss-seidel", 0.01, 0.01)
    scenario["components"]["plant"]["parameters"]["x0"] = 0.5
    result = run(scenario, fmu_dir)
    # The controller's first command used the plant's initial angle, not its input start.
    assert result.signals["controller.u"][1] == pytest.approx(-KP * 0.5)


def test_result_carries_the_resolved_scenario_and_checksums(fmu_dir):
    scenario = Scenario.from_dict(closed_loop_scenario(fmu_dir, "jacobi", 0.01, 0.05))
    result = run(scenario, fmu_dir)
    assert result.scenario == scenario.to_dict()
    assert set(result.fmu_checksums) == {"ToyPD", "ToyCart"}
    assert all(len(v) == 64 for v in result.fmu_checksums.values())
    assert result.steps_done == 5 and result.wall_time_s > 0
    assert not math.isnan(result.signals["plant.x"][-1])


def test_progress_is_reported_up_to_the_stop_time(fmu_dir):
    import io

    from passive_arm.engine.progress import LOG_LINES, ProgressLine

    seen = []
    run(closed_loop_scenario(fmu_dir, "gauss-seidel", 1e-3, 0.5), fmu_dir,
        progress=lambda t, stop: seen.append((t, stop)))
    times = [t for t, _ in seen]
    assert times == sorted(times) and times[-1] == pytest.approx(0.5) and len(times) > 10
    stream = io.StringIO()  # not a terminal: a new line every LOG_LINES-th of the total
    line = ProgressLine("toy", 0.5, "s", stream=stream)
    for t in times:
        line.update(t)
    line.finish()
    lines = stream.getvalue().splitlines()
    assert 0 < len(lines) <= LOG_LINES and "100.0%" in lines[-1] and "0.5/0.5 s" in lines[-1]
    quiet = io.StringIO()
    silent = ProgressLine("toy", 1.0, "s", stream=quiet, enabled=False)
    silent.update(1.0)
    assert quiet.getvalue() == ""
