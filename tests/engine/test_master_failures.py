"""An FMU failing mid-run: a "failed" run with the FMU's own message and partial results."""

import json

import numpy as np
import pytest

from support.toys import build_toys, closed_loop_scenario
from passive_arm.engine import master
from passive_arm.engine.master import run
from passive_arm.engine.results import RESULTS_FILE, RUN_FILE, read_results_csv, write_run


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("toys")
    build_toys(root / "models", root / "fmus")
    return root / "fmus"


@pytest.fixture
def closes(monkeypatch):
    """Names of the instances closed (terminated and freed) by the master."""
    closed = []
    original = master.FmuInstance.close

    def close(self):
        closed.append(self.name)
        original(self)

    monkeypatch.setattr(master.FmuInstance, "close", close)
    return closed


def faulty_scenario(fmu_dir, scheme="gauss-seidel", **parameters):
    scenario = closed_loop_scenario(fmu_dir, scheme, 0.01, 0.2)
    # Declared (so instantiated) first: its log must not go to a later instance's logger.
    scenario["components"] = {"faulty": {"fmu": str(fmu_dir / "ToyFaulty.fmu"),
                                         "parameters": parameters},
                              **scenario["components"]}
    scenario["connections"].append("controller.u -> faulty.u")
    return scenario


@pytest.mark.parametrize("scheme", ["gauss-seidel", "jacobi"])
def test_exception_in_do_step_fails_the_run_with_the_fmu_text(fmu_dir, tmp_path, closes,
                                                              scheme):
    result = run(faulty_scenario(fmu_dir, scheme, fail_time=0.05), fmu_dir)
    assert result.status == "failed"
    assert result.error.startswith("component faulty: fmi2DoStep at t = 0.05 s returned "
                                   "fmi2")
    assert "deliberate failure at t = 0.05 s" in result.error
    # Samples up to the last step that completed: t = 0 .. 0.05.
    np.testing.assert_allclose(result.time, np.arange(6) * 0.01, atol=1e-12)
    assert all(len(v) == 6 for v in result.signals.values())
    assert result.steps_done == 5
    assert sorted(closes) == ["controller", "faulty", "plant"]

    write_run(result, tmp_path)
    time, signals = read_results_csv(tmp_path / RESULTS_FILE)
    np.testing.assert_array_equal(time, result.time)
    np.testing.assert_array_equal(signals["plant.x"], result.signals["plant.x"])
    record = json.loads((tmp_path / RUN_FILE).read_text())
    assert record["status"] == "failed"
    assert record["error"] == result.error
    assert "only the samples recorded before the failure" in record["partial_results"]


def test_nan_output_fails_the_run_naming_the_variable(fmu_dir):
    result = run(faulty_scenario(fmu_dir, nan_time=0.05), fmu_dir)
    assert result.status == "failed"
    assert result.error.startswith("component faulty: fmi2GetReal at t = 0.05 s returned a "
                                   "non-finite value: faulty.y = nan")
    assert result.time[-1] == pytest.approx(0.04)
    assert np.all(np.isfinite(result.signals["faulty.y"]))


def test_bad_parameter_fails_at_initialisation_with_the_fmu_text(fmu_dir, closes):
    scenario = closed_loop_scenario(fmu_dir)
    scenario["components"]["plant"]["parameters"]["m"] = -1.0
    result = run(scenario, fmu_dir)
    assert result.status == "failed"
    assert result.error.startswith("component plant: fmi2ExitInitializationMode")
    assert "m = -1.0 must be > 0" in result.error
    assert len(result.time) == 0 and result.steps_done == 0
    assert sorted(closes) == ["controller", "plant"]


def test_a_run_after_a_failed_one_is_unaffected(fmu_dir):
    run(faulty_scenario(fmu_dir, fail_time=0.05), fmu_dir)
    again = run(closed_loop_scenario(fmu_dir, "gauss-seidel", 0.01, 0.2), fmu_dir)
    fresh = run(closed_loop_scenario(fmu_dir, "gauss-seidel", 0.01, 0.2), fmu_dir)
    assert again.status == "ok"
    np.testing.assert_array_equal(again.signals["plant.x"], fresh.signals["plant.x"])


def test_write_run_of_an_ok_run(fmu_dir, tmp_path):
    result = run(closed_loop_scenario(fmu_dir, "jacobi", 0.01, 0.1), fmu_dir)
    write_run(result, tmp_path)
    record = json.loads((tmp_path / RUN_FILE).read_text())
    assert record["status"] == "ok" and record["error"] is None
    assert "partial_results" not in record
    assert record["units"]["plant.x"] == "rad"
    assert record["packages"]["fmpy"] and record["fmu_checksums"] == result.fmu_checksums
    assert record["scenario"]["experiment"]["scheme"] == "jacobi"
    header = (tmp_path / RESULTS_FILE).read_text().splitlines()[0]
    assert header == ",".join(["time", *result.signals])
    assert not list(tmp_path.glob(".*partial"))
