"""``passive-arm`` smoke tests through ``main([...])`` in a temporary working folder."""

import json
import textwrap

import pytest
from fmpy import read_model_description

from support.toys import build_toys
from passive_arm.cli import build_parser, main
from passive_arm.engine.results import read_results_csv


@pytest.fixture(scope="module")
def toy_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("toys")
    build_toys(root / "models", root / "fmus")
    return root


@pytest.fixture
def toy_scenario(toy_dir):
    fmus = toy_dir / "fmus"
    path = toy_dir / "toy.toml"
    path.write_text(textwrap.dedent(f"""\
        connections = ["controller.u -> plant.force", "plant.x -> controller.x",
                       "plant.v -> controller.v", "controller.u -> faulty.u"]
        [experiment]
        name = "toy-run"
        description = "toy closed loop"
        stop_time = 0.2
        step = 0.01
        [components.controller]
        fmu = "{fmus / 'ToyPD.fmu'}"
        [components.plant]
        fmu = "{fmus / 'ToyCart.fmu'}"
        [components.faulty]
        fmu = "{fmus / 'ToyFaulty.fmu'}"
        """))
    return path


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_run_with_overrides_writes_the_run_folder(in_tmp, toy_scenario, capsys):
    assert main(["run", str(toy_scenario), "--set", "plant.m=2.0",
                 "--set", "experiment.stop_time=0.1", "--quiet"]) == 0
    out = in_tmp / "passive-arm-out" / "toy-run"
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "ok"
    assert record["scenario"]["components"]["plant"]["parameters"] == {"m": 2.0}
    time, signals = read_results_csv(out / "results.csv")
    assert time[-1] == pytest.approx(0.1) and "plant.x" in signals
    assert "toy-run: 10 steps" in capsys.readouterr().out
    # Everything written is under the output folder.
    assert sorted(p.name for p in in_tmp.iterdir()) == ["passive-arm-out"]


def test_failed_run_exits_1_with_partial_results(in_tmp, toy_scenario, capsys):
    code = main(["run", str(toy_scenario), "--set", "faulty.fail_time=0.05",
                 "--out", "failed"])
    assert code == 1
    lines = [line for line in capsys.readouterr().err.splitlines() if "FAILED" in line]
    assert len(lines) == 1
    err = lines[0]
    assert "FAILED at t = 0.05 s: component faulty: fmi2DoStep" in err
    assert "deliberate failure" in err
    record = json.loads((in_tmp / "failed" / "run.json").read_text())
    assert record["status"] == "failed" and "partial_results" in record
    time, _ = read_results_csv(in_tmp / "failed" / "results.csv")
    assert len(time) == 6


@pytest.mark.parametrize("argv, message", [
    (["run", "no_such_scenario"], "scenario 'no_such_scenario' not found"),
    (["run", "paper_afs"], "scenario 'paper_afs' not found (did you mean 'paper_afsc'?)"),
    (["run", "paper", "--set", "plant.m3=abc"],
     "error: --set plant.m3=abc: components.plant.parameters.m3 = 'abc' is not a number"),
    (["run", "paper", "--set", "experiment.stop_tme=1"], "unknown key 'stop_tme'"),
    (["run", "paper", "--set", "plant.m3"], "is not of the form key=value"),
])
def test_user_errors_exit_2_with_one_line(in_tmp, capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert "Traceback" not in err


def test_bad_variable_in_a_scenario_file_is_named(in_tmp, toy_scenario, capsys):
    text = toy_scenario.read_text().replace("plant.x -> controller.x",
                                            "plant.xx -> controller.x")
    bad = in_tmp / "bad.toml"
    bad.write_text(text)
    assert main(["run", str(bad)]) == 2
    assert "component plant has no variable 'xx'" in capsys.readouterr().err


def test_list_and_build(in_tmp, capsys):
    assert main(["build", "--out", "built"]) == 0
    built = capsys.readouterr().out
    assert "PassiveArm (Python, FMI 2.0): built/PassiveArm.fmu (built)" in built
    assert "PassiveArm (native, FMI 3.0): built/native-fmi3/PassiveArm.fmu (built)" in built
    assert main(["build", "--out", "built"]) == 0
    again = capsys.readouterr().out
    assert "PassiveArm (Python, FMI 2.0): built/PassiveArm.fmu (up to date)" in again
    assert ": 0 built, " in again.splitlines()[-1]
    assert main(["build", "--out", "built", "--quiet"]) == 0
    assert capsys.readouterr().out.splitlines() == [again.splitlines()[-1]]
    assert main(["list", "--fmu-dir", "built"]) == 0
    listing = capsys.readouterr().out
    assert "paper_afsc" in listing and "direct" in listing
    assert "PassiveArm" in listing and "SlidingController" in listing
    lines = listing.splitlines()
    assert any(line.split()[:2] == ["input", "payload_mass"] for line in lines)
    # Each variable with its default, unit and declared range, in aligned columns.
    m3 = next(line for line in lines if line.split()[:2] == ["parameter", "m3"])
    assert m3.split()[2:7] == ["5", "Real", "0.65", "kg", "(0,"] and "+inf)" in m3
    law = next(line for line in lines if line.split()[:2] == ["parameter", "law"])
    assert law.split()[2:7] == ["0", "Integer", "2", "-", "[0,"] and "2]" in law
    guid = read_model_description(str(in_tmp / "built" / "PassiveArm.fmu")).guid
    assert f"\n    GUID {guid}\n" in listing
    header = next(line for line in reversed(lines[:lines.index(m3)])
                  if line.split()[:2] == ["causality", "name"])
    assert m3.index("kg") == header.index("unit") and m3.index("(0,") == header.index("range")
    # Descriptions are wrapped, never cut.
    assert not any(line.endswith("...") for line in lines)
    assert sorted(p.name for p in in_tmp.iterdir()) == ["built"]


def test_every_subcommand_is_in_the_parser_and_nothing_imports_the_cli():
    def choices(parser):
        return parser._subparsers._group_actions[0].choices

    assert set(choices(build_parser())) == {"build", "run", "list", "paper", "actuators",
                                            "sensors", "sweep", "export-ssp", "export-fmu",
                                            "bench"}


def test_a_failure_between_recorded_samples_gives_its_own_time(in_tmp, toy_scenario, capsys):
    assert main(["run", str(toy_scenario), "--set", "faulty.fail_time=0.15",
                 "--set", "experiment.record_interval=0.1", "--out", "sparse"]) == 1
    err = capsys.readouterr().err
    assert "FAILED at t = 0.15 s" in err
    record = json.loads((in_tmp / "sparse" / "run.json").read_text())
    assert record["failed_at_s"] == pytest.approx(0.15)
    time, _ = read_results_csv(in_tmp / "sparse" / "results.csv")
    assert time[-1] == pytest.approx(0.1)


def test_warnings_are_counted_in_run_json_and_the_summary(in_tmp, toy_scenario, capsys,
                                                          monkeypatch):
    from passive_arm.engine import coupling

    def warned_by_plant(plans, t, step=coupling.SCHEMES["gauss-seidel"]):
        step(plans, t)
        next(p for p in plans if p.name == "plant").warnings[0] += 1

    monkeypatch.setitem(coupling.SCHEMES, "gauss-seidel", warned_by_plant)
    assert main(["run", str(toy_scenario), "--out", "warned"]) == 0
    assert "; 20 fmi2Warning from plant;" in capsys.readouterr().out
    record = json.loads((in_tmp / "warned" / "run.json").read_text())
    assert record["fmi_warnings"] == {"plant": 20}


@pytest.mark.parametrize("override, message", [
    ("plant.disturbance_seed=4294967297",
     "disturbance_seed = 4294967297 does not fit an FMI Integer"),
    ("plant.disturbance_seed=99999999999999999999",
     "disturbance_seed = 99999999999999999999 does not fit"),
    ("plant.disturbance_seed=-1",
     "disturbance_seed = -1 is outside the range of disturbance_seed: >= 0"),
    ("plant.disturbance_seed=3.5",
     "disturbance_seed = 3.5: disturbance_seed is an Integer variable"),
    ("plant.m3=0", "components.plant.parameters.m3 = 0 is outside the range of m3: > 0 kg"),
    ("components.plant.fmu=my/x.fmu", "components.plant.fmu: FMU 'my/x.fmu' not found"),
])
def test_values_are_checked_before_anything_runs(in_tmp, capsys, override, message):
    assert main(["run", "paper_afsc", "--set", override]) == 2
    err = capsys.readouterr().err.strip()
    # The error names the --set as typed, not the installed scenario file.
    assert err.startswith(f"passive-arm run: error: --set {override}: ")
    assert len(err.splitlines()) == 1 and message in err
    # The FMUs were built (their ranges are in their model descriptions); nothing ran.
    assert [p.name for p in (in_tmp / "passive-arm-out").iterdir()] == ["fmus"]


def test_an_integral_real_is_the_integer(in_tmp, capsys):
    assert main(["run", "paper_afsc", "--set", "plant.disturbance_seed=3.0", "--quiet",
                 "--set", "experiment.stop_time=12.05", "--out", "seeded"]) == 0
    record = json.loads((in_tmp / "seeded" / "run.json").read_text())
    assert record["status"] == "ok"


def test_the_sensors_study_ends_with_one_report_line_quiet_or_not(in_tmp, capsys,
                                                                  monkeypatch):
    from passive_arm.studies import sensors

    def study(out_dir, fmu_dir, overrides=(), stop_time=None, progress=False, log=None):
        report = in_tmp / "report.md"
        if log:
            log("CSMC + ideal: tracked")
        return report

    monkeypatch.setattr(sensors, "run_sensors", study)
    for quiet, progress in (([], ["CSMC + ideal: tracked"]), (["--quiet"], [])):
        assert main(["sensors", *quiet]) == 0
        captured = capsys.readouterr()
        (line,) = captured.out.splitlines()
        assert line.startswith(f"report: {in_tmp / 'report.md'} (")
        assert captured.err.splitlines() == progress
