"""The studies' runs with the native FMUs equal those with the Python FMUs: the whole 24 s
paper scenario for every controller, and the actuator study's runs (every actuator under
CSMC and AFSC), compared on every recorded signal."""

import numpy as np
import pytest

from passive_arm.engine.master import run
from passive_arm.engine.scenario import actuator_names, load_scenario
from passive_arm.studies.actuators import CONTROLLERS
from passive_arm.studies.paper import PAPER_RUNS

pytestmark = pytest.mark.slow
# Measured: 0 (bit-identical) for PassiveArm, SlidingController and IdealActuator; the
# TorqueLoop and DC motor discretisations come from a C matrix exponential that differs
# from scipy's in the last bits.
Q_TOLERANCE_RAD = 1e-9


def _compare(name, overrides, fmu_dir):
    python = run(load_scenario(name, overrides), fmu_dir)
    native = run(load_scenario(name, [*overrides, "implementation=native"]), fmu_dir)
    assert python.status == native.status == "ok", (python.error, native.error)
    worst = {signal: float(np.max(np.abs(np.asarray(native.signals[signal], float)
                                         - np.asarray(values, float))))
             for signal, values in python.signals.items()}
    angles = {s: d for s, d in worst.items() if s.split(".")[-1] in ("q1", "q2", "q3")}
    assert max(angles.values()) <= Q_TOLERANCE_RAD, (name, overrides, angles)
    return worst


@pytest.mark.parametrize("spec", PAPER_RUNS, ids=lambda s: s.scenario)
def test_the_paper_runs_equal_the_python_fmus(fmu_dir, native_fmu_paths, spec):
    worst = _compare(spec.scenario, [], fmu_dir)
    # Plant, controller and the direct actuator are bit-identical twins.
    assert max(worst.values()) == 0.0, sorted(worst.items(), key=lambda kv: -kv[1])[:3]


@pytest.mark.parametrize("actuator", actuator_names())
@pytest.mark.parametrize("controller, scenario", CONTROLLERS)
def test_the_actuator_study_runs_equal_the_python_fmus(fmu_dir, native_fmu_paths, controller,
                                                       scenario, actuator):
    _compare(scenario, [f"actuator={actuator}"], fmu_dir)
