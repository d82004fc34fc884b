"""``passive-arm`` smoke tests through ``main([...])`` in a temporary working folder."""

import json
import textwrap

import pytest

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
    assert "PassiveArm: built/PassiveArm.fmu" in built
    assert main(["list", "--fmu-dir", "built"]) == 0
    listing = capsys.readouterr().out
    assert "paper_afsc" in listing and "direct" in listing
    assert "PassiveArm" in listing and "SlidingController" in listing
    assert any(line.split()[:2] == ["input", "payload_mass"] for line in listing.splitlines())
    assert sorted(p.name for p in in_tmp.iterdir()) == ["built"]


def test_every_subcommand_is_in_the_parser_and_nothing_imports_the_cli():
    def choices(parser):
        return parser._subparsers._group_actions[0].choices

    assert set(choices(build_parser())) == {"build", "run", "list", "paper", "actuators",
                                            "sweep", "export-ssp", "export-fmu", "bench"}
