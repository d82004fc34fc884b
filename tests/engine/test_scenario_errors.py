"""Scenario files: resolution (extends, actuator fragment, overrides) and every error,
each naming the offending thing, raised before any FMU is instantiated."""

import re
import textwrap

import pytest

from support.toys import build_toys
from passive_arm.engine import master
from passive_arm.engine.master import run
from passive_arm.engine.scenario import (Scenario, ScenarioError, load_scenario,
                                    parse_override)


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("toys")
    build_toys(root / "models", root / "fmus")
    return root / "fmus"


def toy_toml(fmu_dir, experiment="", components="", connections=None, events=""):
    connections = connections if connections is not None else [
        "controller.u -> plant.force", "plant.x -> controller.x", "plant.v -> controller.v"]
    listed = ", ".join(f'"{c}"' for c in connections)
    return textwrap.dedent(f"""\
        connections = [{listed}]
        [experiment]
        name = "toy"
        stop_time = 0.1
        step = 0.01
        {experiment}
        [components.controller]
        fmu = "{fmu_dir / 'ToyPD.fmu'}"
        [components.plant]
        fmu = "{fmu_dir / 'ToyCart.fmu'}"
        {components}
        {events}
        """)


def write(tmp_path, text, name="scenario.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture
def no_instances(monkeypatch):
    """Fails the test if the master instantiates an FMU."""
    def refuse(self, *args, **kwargs):
        raise AssertionError("an FMU was instantiated before the scenario was checked")

    monkeypatch.setattr(master.FmuInstance, "__init__", refuse)


def test_a_valid_toy_scenario_runs(fmu_dir, tmp_path):
    result = run(load_scenario(write(tmp_path, toy_toml(fmu_dir))), fmu_dir)
    assert result.status == "ok" and len(result.time) == 11


@pytest.mark.parametrize("experiment, message", [
    ("stop_tme = 3", "unknown key 'stop_tme' (did you mean 'stop_time'?)"),
    ("scheme = 'gauss'", "experiment.scheme = 'gauss'"),
    ("record_interval = 0.015", "record_interval = 0.015 is not a multiple of "
                                "experiment.step = 0.01"),
    ("record_interval = -0.01", "record_interval = -0.01 must be a positive"),
    ("order = ['controller', 'controller']", "order names ['controller'] twice"),
    ("record = ['plant2.x']", "unknown component 'plant2'"),
    ("record = ['plant']", "'plant' is not of the form component.variable"),
])
def test_experiment_errors(fmu_dir, tmp_path, experiment, message):
    with pytest.raises(ScenarioError, match="scenario.toml") as error:
        load_scenario(write(tmp_path, toy_toml(fmu_dir, experiment=experiment)))
    assert message in str(error.value)


@pytest.mark.parametrize("text, message", [
    ("[experiment]\nstep = 0\nstop_time = 1\n[components.a]\nfmu = 'X'\n",
     "experiment.step = 0 must be a positive"),
    ("[experiment]\nstep = 0.003\nstop_time = 1\n[components.a]\nfmu = 'X'\n",
     "stop_time = 1.0 is not a multiple of experiment.step = 0.003"),
    ("[experiment]\nstep = 0.01\nstop_time = 1\n", "no [components.<name>] tables"),
    ("stop_time = 1\n[experiment]\nstep = 0.01\n", "unknown key 'stop_time'"),
    ("[experiment]\nstep = 0.01\nstop_time = 1\n[components.a]\nfmu = 'X'\n"
     "step_multiple = 0\n", "step_multiple = 0 must be an integer >= 1"),
    ("[experiment]\nstep = 0.01\nstop_time = 1\n[components.a]\nfmu = 'X'\nparams = {}\n",
     "unknown key 'params' (did you mean 'parameters'?)"),
    ("[experiment]\nstep = 0.01\nstop_time = 1\n[components.a]\nfmu = 'X'\n"
     "step_multiple = 3\n", "step_multiple = 3: its step 0.03 s does not divide stop_time"),
])
def test_structure_errors(tmp_path, text, message):
    with pytest.raises(ScenarioError) as error:
        load_scenario(write(tmp_path, text))
    assert message in str(error.value)


def test_malformed_toml_names_the_file_and_line(tmp_path):
    path = write(tmp_path, "[experiment]\nstep = 0.01\nstop_time = = 1\n")
    with pytest.raises(ScenarioError, match=r"scenario\.toml: malformed TOML: .*line 3"):
        load_scenario(path)


@pytest.mark.parametrize("connections, message", [
    (["controller.u -> plant2.force"], "unknown component 'plant2'"),
    (["controller.u plant.force"], "is not of the form 'a.x -> b.y'"),
    (["controller.u -> plant.force", "plant.x -> plant.force"],
     "input plant.force is connected twice (from controller.u and from plant.x)"),
])
def test_connection_errors_found_when_loading(fmu_dir, tmp_path, connections, message):
    with pytest.raises(ScenarioError) as error:
        load_scenario(write(tmp_path, toy_toml(fmu_dir, connections=connections)))
    assert message in str(error.value)


@pytest.mark.parametrize("connections, components, events, message", [
    (["controller.u -> plant.forse"], "", "",
     "connection controller.u -> plant.forse: component plant has no variable 'forse'"),
    (["controller.x -> plant.force"], "", "",
     "source controller.x is an input, not an output"),
    (["controller.u -> plant.x"], "", "", "target plant.x is an output, not an input"),
    (["controller.u -> plant.force"], "[components.plant.parameters]\nmass = 2.0", "",
     "components.plant.parameters.mass: component plant has no variable 'mass'"),
    (["controller.u -> plant.force"], "[components.plant.parameters]\nx = 2.0", "",
     "x is an output, not a parameter or input"),
    (["controller.u -> plant.force"], "[components.plant.start]\nforce = 2.0", "",
     "input plant.force is connected (controller.u -> plant.force)"),
    (["controller.u -> plant.force"], "",
     "[[events]]\ntime = 0.05\nset = { 'plant.v' = 1.0 }", "v is an output; events set "
                                                             "inputs only"),
    (["controller.u -> plant.force"], "",
     "[[events]]\ntime = 0.05\nset = { 'plant.bias2' = 1.0 }", "has no variable 'bias2'"),
])
def test_errors_against_the_fmus_come_before_any_instantiation(
        fmu_dir, tmp_path, no_instances, connections, components, events, message):
    scenario = load_scenario(write(tmp_path, toy_toml(fmu_dir, components=components,
                                                      connections=connections,
                                                      events=events)))
    with pytest.raises(ScenarioError) as error:
        run(scenario, fmu_dir)
    assert message in str(error.value)


@pytest.mark.parametrize("events, message", [
    ("[[events]]\ntime = 0.2\nset = { 'plant.bias' = 1.0 }",
     "events[0].time = 0.2 is outside [0, stop_time = 0.1]"),
    ("[[events]]\ntime = -1\nset = { 'plant.bias' = 1.0 }", "time = -1 is outside"),
    ("[[events]]\ntime = 0.05\nset = { 'plant.force' = 1.0 }",
     "sets plant.force, which is connected from controller.u"),
    ("[[events]]\ntime = 0.05\nset = { 'motor.bias' = 1.0 }", "unknown component 'motor'"),
    ("[[events]]\ntime = 0.05\nset = { 'plant.bias' = 'high' }", "is not a number"),
    ("[[events]]\ntime = 0.05\nsett = { 'plant.bias' = 1.0 }", "unknown key 'sett'"),
])
def test_event_errors(fmu_dir, tmp_path, events, message):
    with pytest.raises(ScenarioError) as error:
        load_scenario(write(tmp_path, toy_toml(fmu_dir, events=events)))
    assert message in str(error.value)


def test_unknown_fmu_is_named(fmu_dir, tmp_path, no_instances):
    text = toy_toml(fmu_dir).replace(str(fmu_dir / "ToyCart.fmu"), "NoSuchModel")
    with pytest.raises(ScenarioError, match="components.plant.fmu: FMU 'NoSuchModel' not "
                                            "found"):
        run(load_scenario(write(tmp_path, text)), fmu_dir, build=False)


def test_extends_deep_merges_and_this_file_wins(fmu_dir, tmp_path):
    base = toy_toml(fmu_dir, components="[components.plant.parameters]\nm = 2.0\nx0 = 0.5")
    write(tmp_path, base, "base.toml")
    child = write(tmp_path, textwrap.dedent("""\
        extends = "base.toml"
        [experiment]
        stop_time = 0.2
        [components.plant.parameters]
        m = 3.0
        """), "child.toml")
    scenario = load_scenario(child)
    assert scenario.stop_time == 0.2 and scenario.step == 0.01
    assert scenario.components["plant"].parameters == {"m": 3.0, "x0": 0.5}
    assert len(scenario.connections) == 3


def test_extends_loop_and_missing_base(tmp_path):
    write(tmp_path, 'extends = "b.toml"\n', "a.toml")
    write(tmp_path, 'extends = "a.toml"\n', "b.toml")
    with pytest.raises(ScenarioError, match="loops back on itself"):
        load_scenario(tmp_path / "a.toml")
    write(tmp_path, 'extends = "gone.toml"\n', "c.toml")
    with pytest.raises(ScenarioError, match="extends = 'gone.toml': no such file"):
        load_scenario(tmp_path / "c.toml")


def test_overrides_go_where_they_belong(fmu_dir, tmp_path):
    path = write(tmp_path, toy_toml(
        fmu_dir, components="[components.plant.start]\nbias = 0.0"))
    scenario = load_scenario(path, ["plant.m=0.7", "plant.bias=1", "experiment.stop_time=5",
                                    "experiment.scheme=jacobi",
                                    "components.controller.step_multiple=2"])
    assert scenario.components["plant"].parameters == {"m": 0.7}
    assert scenario.components["plant"].start == {"bias": 1}
    assert scenario.stop_time == 5.0 and scenario.scheme == "jacobi"
    assert scenario.components["controller"].step_multiple == 2
    with pytest.raises(ScenarioError, match=r"--set plant2\.m=1: unknown component 'plant2' "
                                            r"\(did you mean 'plant'\?\)"):
        load_scenario(path, ["plant2.m=1"])
    with pytest.raises(ScenarioError, match="'plant.m' is not of the form key=value"):
        load_scenario(path, ["plant.m"])


@pytest.mark.parametrize("text, value", [("a.b=0.7", 0.7), ("a.b=3", 3), ("a.b=true", True),
                                         ("a.b=DCMotor", "DCMotor"), ('a.b="x y"', "x y"),
                                         ("a.b=1e-3", 1e-3)])
def test_override_values_are_toml_scalars(text, value):
    assert parse_override(text) == ("a.b", value)


@pytest.mark.parametrize("text, value", [
    ("components.plant.fmu=my/x.fmu", "my/x.fmu"), ("experiment.name=2024", "2024"),
    ("experiment.description=a run, shortened", "a run, shortened"),
    ('actuator="dc_motor"', "dc_motor"), ("plant.m3=1/2", "1/2")])
def test_a_bare_string_is_the_text_as_typed(text, value):
    assert parse_override(text)[1] == value


def test_an_error_names_the_override_or_the_file_that_set_the_value(fmu_dir, tmp_path,
                                                                   no_instances):
    events = ("[[events]]\ntime = 0.08\nset = { 'plant.bias' = 2.0 }\n"
              "[[events]]\ntime = 0.02\nset = { 'plant.bias' = 1.0 }")
    path = write(tmp_path, toy_toml(fmu_dir, events=events))
    for override, message in (
            ("plant.m=abc", "--set plant.m=abc: components.plant.parameters.m = 'abc' is not "
                            "a number"),
            (("plant.m", "abc"), "override plant.m = 'abc': components.plant.parameters.m"),
            ("experiment.step=0", "--set experiment.step=0: experiment.step = 0 must be"),
            ("events.1.time=1", "--set events.1.time=1: events[1].time = 1 is outside"),
            ("experiment.stop_time=0.05", f"{path}: events[0].time = 0.08 is outside [0, "
                                          "stop_time = 0.05] (stop_time from --set "
                                          "experiment.stop_time=0.05)")):
        with pytest.raises(ScenarioError) as error:
            load_scenario(path, [override])
        assert str(error.value).startswith(message)
    # Events are sorted by time; their origins follow them.
    scenario = load_scenario(path, ["events.0.plant.bias=5.0"])
    assert scenario.at("events[1].set.plant.bias") == ("--set events.0.plant.bias=5.0: "
                                                       "events[1].set.plant.bias")
    with pytest.raises(ScenarioError, match=r"^--set plant\.biass=1: components\.plant\."
                                            r"parameters\.biass: component plant has no "
                                            r"variable 'biass' \(did you mean 'bias'\?\)"):
        run(load_scenario(path, ["plant.biass=1"]), fmu_dir)
    # A value from a base file or a fragment file names that file.
    base = write(tmp_path, toy_toml(fmu_dir, components="[components.plant.parameters]\n"
                                                        "m = 'heavy'"), "base.toml")
    child = write(tmp_path, 'extends = "base.toml"\n[experiment]\nstop_time = 0.2\n',
                  "child.toml")
    with pytest.raises(ScenarioError, match=rf"^{re.escape(str(base))}: components\.plant\."
                                            r"parameters\.m = 'heavy' is not a number"):
        load_scenario(child)
    fragment = write(tmp_path, f"[components.actuator]\nfmu = '{fmu_dir / 'ToyPD.fmu'}'\n"
                               "parameters = { kp = 'strong' }\n", "mine.toml")
    with pytest.raises(ScenarioError, match=rf"^{re.escape(str(fragment))}: components\."
                                            r"actuator\.parameters\.kp = 'strong'"):
        load_scenario(path, ["actuator=mine.toml"])


def test_actuator_fragment_appends_its_connections():
    scenario = load_scenario("paper")
    assert scenario.actuator == "direct"
    assert "controller.tau1_cmd -> plant.tau1" in [str(c) for c in scenario.connections]
    with pytest.raises(ScenarioError, match="unknown actuator 'Nope'; known: "):
        load_scenario("paper", ["actuator=Nope"])
    with pytest.raises(ScenarioError, match=r"^--set actuator=DCMotr: unknown actuator "
                                            r"'DCMotr' \(did you mean 'DCMotor'\?\)"):
        load_scenario("paper", ["actuator=DCMotr"])
    with pytest.raises(ScenarioError, match=r"scenario 'paper_afs' not found \(did you mean "
                                            r"'paper_afsc'\?\)"):
        load_scenario("paper_afs")


def test_to_dict_round_trips(fmu_dir, tmp_path):
    path = write(tmp_path, toy_toml(
        fmu_dir, events="[[events]]\ntime = 0.05\nset = { 'plant.bias' = 1.0 }"))
    scenario = load_scenario(path)
    again = Scenario.from_dict(scenario.to_dict())
    assert again.to_dict() == scenario.to_dict()
    assert again.events[0].time == 0.05 and again.order == ["controller", "plant"]


def test_every_shipped_scenario_loads():
    from passive_arm.engine.scenario import SCENARIO_DIR

    names = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
    assert names
    for name in names:
        load_scenario(name)


def test_event_overrides_address_the_events_in_file_order(fmu_dir, tmp_path):
    events = ("[[events]]\ntime = 0.08\nset = { 'plant.bias' = 2.0 }\n"
              "[[events]]\ntime = 0.02\nset = { 'plant.bias' = 1.0 }")
    path = write(tmp_path, toy_toml(fmu_dir, events=events))
    scenario = load_scenario(path, ["events.1.time=0.03", "events.0.plant.bias=5.0"])
    assert [(e.time, e.values["plant.bias"]) for e in scenario.events] == [(0.03, 1.0),
                                                                           (0.08, 5.0)]
    short = load_scenario("paper", ["experiment.stop_time=6", "events.0.time=3"])
    assert short.events[0].time == 3.0
    for override, message in (("events.2.time=0.05", "with i < 2"),
                              ("events.0.plant.m=1", "sets ['plant.bias'], not 'plant.m'"),
                              ("events.x.time=1", "expected events.<i>.time")):
        with pytest.raises(ScenarioError, match=re.escape(message)):
            load_scenario(path, [override])


def test_a_binary_file_and_a_connections_string_are_named(tmp_path):
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\x7fELF\x02\x01\x01\x00\xd0\xff garbage")
    with pytest.raises(ScenarioError, match=r"binary.toml: not a TOML file \(not UTF-8"):
        load_scenario(binary)
    string = tmp_path / "string.toml"
    string.write_text('extends = "paper_afsc"\nconnections = "a.x -> b.y"\n')
    with pytest.raises(ScenarioError, match=r"string.toml: connections = 'a.x -> b.y' must "
                                            r"be a list"):
        load_scenario(string)
