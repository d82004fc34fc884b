"""Two more engines run the paper scenario and agree with our master: libcosim (OSP's C++
master) from the exported SSP archive, and fmpy simulating the closed loop exported as one
container FMU.

The paper scenario (AFSC, 1 ms step) is shortened to 2.5 s with its payload event moved
from 12 s to 1.25 s, so the event is inside the run. Our master runs it with the Jacobi
scheme, which is what both other engines do: libcosim's fixed-step algorithm steps every
simulator at t_k, then transfers all connections; the container steps every component at
t_k (in turn, parallelDoStep off), then copies all connections.

Tolerance: 1e-10 on every recorded signal. Measured: libcosim 1.9e-14 (controller.tau1_cmd;
plant.q3 3.7e-15): its time points are integer nanoseconds converted to seconds, which differ
from the master's k*h by one ulp (up to 4.4e-16 s) at 676 of the 2501 points, and its step
sizes are differences of two such points, so not exactly h either; the container 0
(bit-identical: the components get the same times and step sizes as from the master).
What a real difference looks like: Gauss-Seidel instead of Jacobi (the plant steps with the
command of t_{k+1}) moves q3 by 1.1e-4 rad and tau1_cmd by 1.4e-3 N m;
leaving out the payload event moves q3 by 0.028 rad.

Initialisation: libcosim and the container read outputs and set inputs in initialization
mode; our master does not (it sets inputs only after exitInitializationMode). So the plant's
outputs that depend on its inputs (accelerations, brake torques) differ at t = 0: the
master's plant computed them with its input start values (tau1 = 2 N m), the others with the
controller's command. From the first step on every engine steps with the same inputs.
"""

import math
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.ssp.ssd import read_ssd
from fmpy.validation import validate_fmu

from passive_arm.interop.container import event_input, export_closed_loop_fmu
from passive_arm.engine.master import run
from passive_arm.engine.scenario import Scenario, load_scenario
from passive_arm.interop.ssp import SCENARIO_RESOURCE, export_ssp, run_libcosim

STOP_TIME = 2.5
EVENT_TIME = 1.25
TOLERANCE = 1e-10
# Plant outputs that are algebraic in its inputs: they differ at t = 0 (module docstring).
INPUT_DEPENDENT_AT_START = {"plant.qdd1", "plant.qdd2", "plant.qdd3",
                            "plant.brake2_torque", "plant.brake3_torque"}


def _short_paper(scheme="jacobi", events=True) -> Scenario:
    data = load_scenario("paper_afsc", overrides=[f"experiment.scheme={scheme}"]).to_dict()
    data["experiment"]["stop_time"] = STOP_TIME
    data["events"] = ([{**e, "time": EVENT_TIME} for e in data["events"]] if events else [])
    return Scenario.from_dict(data)


@pytest.fixture(scope="module")
def master(fmu_dir):
    result = run(_short_paper(), fmu_dir)
    assert result.status == "ok", result.error
    return result


def _real_signals(result):
    return [name for name, values in result.signals.items()
            if np.asarray(values).dtype.kind == "f"]


def _differences(master, other, names):
    """Largest |difference| per signal: from t = 0, or from the first step for the
    signals of INPUT_DEPENDENT_AT_START."""
    worst = {}
    for name in names:
        first = 1 if name in INPUT_DEPENDENT_AT_START else 0
        mine = np.asarray(master.signals[name], float)[first:]
        worst[name] = float(np.max(np.abs(mine - np.asarray(other[name], float)[first:])))
    return worst


def test_ssp_archive_is_readable_by_fmpy(master, fmu_dir, tmp_path, fmu_paths):
    scenario = _short_paper()
    ssp = export_ssp(scenario, fmu_paths, tmp_path / "paper.ssp")
    ssd = read_ssd(str(ssp))
    components = {c.name: c for c in ssd.system.elements}
    assert set(components) == set(scenario.components)
    assert len(ssd.system.connections) == len(scenario.connections)
    for name, component in scenario.components.items():
        bound = {p.name: p.value for b in components[name].parameterBindings
                 for s in b.parameterValues for p in s.parameters}
        for variable, value in {**component.parameters, **component.start}.items():
            assert float(bound[variable]) == float(value), (name, variable)
        assert components[name].source == f"resources/{component.fmu}.fmu"


@pytest.mark.libcosim
def test_libcosim_runs_the_exported_ssp_like_the_master(master, fmu_dir, tmp_path, fmu_paths):
    scenario = _short_paper()
    ssp = export_ssp(scenario, fmu_paths, tmp_path / "paper.ssp")
    with zipfile.ZipFile(ssp) as archive:
        assert SCENARIO_RESOURCE in archive.namelist()
    names = _real_signals(master)
    result = run_libcosim(ssp, STOP_TIME, scenario.step, names)
    np.testing.assert_allclose(result["time"], master.time, rtol=0, atol=1e-12)
    worst = _differences(master, result, names)
    assert max(worst.values()) <= TOLERANCE, sorted(worst.items(), key=lambda kv: -kv[1])[:5]


def test_the_comparison_would_see_a_scheme_or_event_difference(master, fmu_dir):
    """What the tolerance is up against: Gauss-Seidel, or the run without the payload
    event, differ from the Jacobi run by far more than round-off."""
    names = ["plant.q3", "controller.tau1_cmd"]
    for other in (run(_short_paper(scheme="gauss-seidel"), fmu_dir),
                  run(_short_paper(events=False), fmu_dir)):
        worst = _differences(master, {n: other.signals[n] for n in names}, names)
        assert max(worst.values()) > 1e6 * TOLERANCE


def test_container_fmu_runs_the_closed_loop_like_the_master(master, fmu_dir, tmp_path, fmu_paths):
    scenario = _short_paper()
    fmu = export_closed_loop_fmu(scenario, fmu_paths, tmp_path / "ClosedLoop.fmu")
    assert validate_fmu(str(fmu)) == []
    names = _real_signals(master)
    result = simulate_fmu(str(fmu), input=event_input(scenario, fmu), output=names,
                          output_interval=scenario.step, validate=False)
    # The container's default experiment is the scenario's.
    assert math.isclose(result["time"][-1], STOP_TIME)
    np.testing.assert_allclose(result["time"], master.time, rtol=0, atol=1e-12)
    worst = _differences(master, result, names)
    assert worst["plant.q3"] <= TOLERANCE
    assert max(worst.values()) <= TOLERANCE, sorted(worst.items(), key=lambda kv: -kv[1])[:5]


def test_container_refuses_multirate_components(fmu_dir, tmp_path, fmu_paths):
    data = _short_paper().to_dict()
    data["components"]["controller"]["step_multiple"] = 2
    with pytest.raises(ValueError, match="controller: step_multiple = 2"):
        export_closed_loop_fmu(Scenario.from_dict(data), fmu_paths,
                               tmp_path / "x.fmu")
