"""The sensor FMUs: the encoder FMU is its core, its state holds the delay line, filter,
previous readings and stream position, bad parameters fail initialisation naming them;
the IdealSensor FMU in the loop changes no result of any paper scenario (every recorded
signal bit-identical to the direct connection, and so the paper report's numbers)."""

import json
import math

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from passive_arm.engine.fmi import FmuLogger
from passive_arm.engine.master import run
from passive_arm.plant.sensors.encoder import EncoderSensor as Core
from passive_arm.reporting.metrics import compute_metrics
from passive_arm.studies.paper import EXTRA_RUNS, PAPER_RUNS, load
from passive_arm.studies.sensing import sensed_metrics

STEP = 1e-3
OUTPUTS = ("q1_meas", "q2_meas", "q3_meas", "qd1_meas", "qd2_meas", "qd3_meas")
INPUTS = ("q1", "q2", "q3", "qd1", "qd2", "qd3")
SHORT_S = 4.0


class Slave:
    def __init__(self, path, parameters=None, integers=None):
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.logger = FmuLogger()
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName="sensor")
        self.slave.instantiate(loggingOn=True, callbacks=self.logger.callbacks)
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        if parameters:
            self.slave.setReal([self.vr[k] for k in parameters], list(parameters.values()))
        if integers:
            self.slave.setInteger([self.vr[k] for k in integers], list(integers.values()))

    def start(self):
        self.slave.exitInitializationMode()
        return self

    def step(self, k, inputs):
        self.slave.setReal([self.vr[n] for n in INPUTS], list(inputs))
        self.slave.doStep(k * STEP, STEP)
        return tuple(self.slave.getReal([self.vr[n] for n in OUTPUTS]))

    def free(self):
        self.slave.terminate()
        self.slave.freeInstance()


def _inputs(k):
    t = k * STEP
    return (0.4 * math.sin(3 * t), -0.3 * t, 1.0 + 0.2 * math.cos(5 * t), 1.2 * math.cos(3 * t),
            -0.3, -math.sin(5 * t))


SETTINGS = {"speed_cutoff": 15.0, "noise_std": 3e-4}
INTEGERS = {"counts_per_rev_1": 1024, "counts_per_rev_2": 16384, "counts_per_rev_3": 4096,
            "noise_seed": 5, "delay_samples": 3}


def test_the_encoder_fmu_is_its_core_and_its_state_holds_everything(fmu_paths):
    fmu = Slave(fmu_paths["EncoderSensor"], SETTINGS, INTEGERS).start()
    core = Core(**{**SETTINGS, **INTEGERS})
    core.initialize((0.0,) * 3, (0.0,) * 3)  # the FMU's start inputs
    for k in range(40):
        core.step(k * STEP, STEP, _inputs(k)[:3], _inputs(k)[3:])
        assert fmu.step(k, _inputs(k)) == core.measured
    state = fmu.slave.getFMUstate()
    first = [fmu.step(k, _inputs(k)) for k in range(40, 80)]
    assert len(set(first)) > 20  # noise, filter and delay at work
    fmu.slave.setFMUstate(state)
    assert [fmu.step(k, _inputs(k)) for k in range(40, 80)] == first
    restored = fmu.slave.deSerializeFMUstate(fmu.slave.serializeFMUstate(state))
    fmu.slave.setFMUstate(restored)
    assert [fmu.step(k, _inputs(k)) for k in range(40, 80)] == first
    fmu.free()


@pytest.mark.parametrize("real, integer, text", [
    ({}, {"counts_per_rev_2": 0}, "counts_per_rev_2 = 0"),
    ({}, {"delay_samples": -1}, "delay_samples = -1"),
    ({"speed_cutoff": math.nan}, {}, "speed_cutoff = nan is not finite"),
    ({"noise_std": -1.0}, {}, "noise_std = -1.0 must be >= 0"),
])
def test_bad_parameters_fail_initialisation_naming_them(fmu_paths, real, integer, text):
    fmu = Slave(fmu_paths["EncoderSensor"], real, integer)
    with pytest.raises(FMICallException):
        fmu.slave.exitInitializationMode()
    assert text in fmu.logger.text()
    fmu.slave.freeInstance()


@pytest.mark.parametrize("spec", PAPER_RUNS + EXTRA_RUNS, ids=lambda s: s.scenario)
def test_the_ideal_sensor_changes_no_result_of_any_paper_scenario(fmu_dir, spec):
    direct = run(load(spec.scenario, stop_time=SHORT_S), fmu_dir)
    ideal = run(load(spec.scenario, ["sensor=ideal"], stop_time=SHORT_S), fmu_dir)
    assert ideal.scenario["components"]["sensor"]["fmu"] == "IdealSensor"
    assert (direct.status, direct.steps_done) == (ideal.status, ideal.steps_done)
    assert set(direct.signals) < set(ideal.signals)
    for name, values in direct.signals.items():
        np.testing.assert_array_equal(ideal.signals[name], values, err_msg=name)
    # The paper report's numbers: its metrics, and the sensor study's on the true error.
    if spec.role != "extra":
        paper = compute_metrics(direct, direct.scenario)
        assert compute_metrics(ideal, ideal.scenario) == paper
        sensed = sensed_metrics(ideal)
        del sensed["measured"], sensed["definitions"]["error"]
        del paper["definitions"]["error"]
        assert sensed == paper


def test_sensor_fragments_select_by_name_model_identifier_and_user_file(tmp_path):
    from passive_arm.engine.scenario import SENSOR_DIR, ScenarioError, load_scenario

    by_name = load_scenario("paper_afsc", ["sensor=encoder"])
    by_model = load_scenario("paper_afsc", ["sensor=EncoderSensor"])
    assert by_name.to_dict()["components"] == by_model.to_dict()["components"]
    assert by_name.order[:2] == ["sensor", "controller"]
    both = load_scenario("paper_afsc", ["sensor=encoder_realistic", "actuator=dc_motor"])
    assert {"sensor", "actuator"} <= set(both.components)
    assert both.components["controller"].parameters["output_mode"] == 1
    assert "sensor.q3_meas -> controller.q3" in [str(c) for c in both.connections]
    mine = (SENSOR_DIR / "encoder.toml").read_text().replace("counts_per_rev_3 = 4096",
                                                             "counts_per_rev_3 = 360")
    (tmp_path / "my_encoder.toml").write_text(mine)
    (tmp_path / "mine.toml").write_text('extends = "paper_csmc"\nsensor = "my_encoder.toml"\n')
    scenario = load_scenario(tmp_path / "mine.toml")
    assert scenario.components["sensor"].parameters["counts_per_rev_3"] == 360
    assert scenario.sensor == "my_encoder.toml"
    with pytest.raises(ScenarioError, match="unknown sensor 'Resolver'; known: "):
        load_scenario("paper_afsc", ["sensor=Resolver"])
    # A scenario that lists a measurement connection itself and has a sensor feeds
    # controller.q3 twice: an error naming it.
    (tmp_path / "twice.toml").write_text(
        'extends = "paper_csmc"\nsensor = "ideal"\n'
        'connections = ["controller.brake2_cmd -> plant.brake2", '
        '"controller.brake3_cmd -> plant.brake3", "plant.q3 -> controller.q3"]\n')
    with pytest.raises(ScenarioError, match="controller.q3 is connected twice"):
        load_scenario(tmp_path / "twice.toml")


def test_sensor_in_a_scenario_file_equals_the_set_override_and_the_command_line(
        tmp_path, fmu_dir, capsys):
    """``sensor = "encoder"`` in a file, ``--set sensor=encoder`` and the CLI's ``--set``
    give one scenario; combined with an actuator fragment, both are in the loop."""
    from passive_arm.cli import main
    from passive_arm.engine.scenario import load_scenario

    (tmp_path / "mine.toml").write_text('extends = "paper_afsc"\nsensor = "encoder"\n')
    in_file = load_scenario(tmp_path / "mine.toml").to_dict()
    by_set = load_scenario("paper_afsc", ["sensor=encoder"]).to_dict()
    assert in_file["components"] == by_set["components"]
    assert in_file["connections"] == by_set["connections"]
    assert in_file["components"]["sensor"]["fmu"] == "EncoderSensor"
    out = tmp_path / "run"
    assert main(["run", "paper_afsc", "--set", "sensor=encoder", "--set", "actuator=dc_motor",
                 "--set", "experiment.stop_time=12.01", "--fmus", str(fmu_dir), "--out",
                 str(out), "--quiet"]) == 0
    run_json = json.loads((out / "run.json").read_text())
    components = run_json["scenario"]["components"]
    assert components["sensor"]["fmu"] == "EncoderSensor"
    assert components["actuator"]["fmu"] == "DCMotor"
    assert "sensor.q3_meas -> controller.q3" in run_json["scenario"]["connections"]


@pytest.mark.parametrize("override, text", [
    ("sensor.counts_per_rev_3=0",
     "components.sensor.parameters.counts_per_rev_3 = 0 is outside the range of "
     "counts_per_rev_3: >= 1"),
    ("sensor.delay_samples=-1",
     "components.sensor.parameters.delay_samples = -1 is outside the range of "
     "delay_samples: >= 0 and <= 100"),
    ("sensor.speed_cutoff=nan", "components.sensor.parameters.speed_cutoff = nan is not "
                                "finite"),
    ("sensor.speed_cutoff=0", "components.sensor.parameters.speed_cutoff = 0 is outside "
                              "the range of speed_cutoff: > 0 Hz"),
])
def test_bad_sensor_parameters_are_named_before_any_instance(fmu_dir, tmp_path, capsys,
                                                             override, text):
    """The orchestrator refuses them from the declared ranges (or on loading), naming the
    override: no FMU is instantiated and no run folder written."""
    from passive_arm.cli import main

    out = tmp_path / "run"
    assert main(["run", "paper_afsc", "--set", "sensor=encoder", "--set", override,
                 "--fmus", str(fmu_dir), "--out", str(out), "--quiet"]) != 0
    error = capsys.readouterr().err
    assert f"--set {override}: {text}" in error, error
    assert error.count("\n") == 1 and not (out / "run.json").exists()


def test_a_sensor_fmu_built_after_a_python_fmu_ran_in_the_process_has_its_binaries(
        fmu_dir, tmp_path):
    """The sensor study builds the sensor FMUs after its first runs (the direct connection
    needs none); by then ``pythonfmu`` in this process is an FMU's embedded copy, which has
    no wrapper binaries."""
    import zipfile

    from passive_arm.fmus.build import build_all

    assert run(load("paper_csmc", stop_time=0.01), fmu_dir).status == "ok"
    path = build_all(tmp_path, names=["IdealSensor"])["IdealSensor"]
    with zipfile.ZipFile(path) as archive:
        binaries = [n for n in archive.namelist() if n.startswith("binaries/")]
    assert "binaries/linux64/IdealSensor.so" in binaries, binaries
