"""Property tests: no scenario file, sweep file or ``--set`` text makes the loaders raise
anything but their named errors (ScenarioError, SweepFileError), and values that load
are checked against the FMUs with a ScenarioError too."""

import json
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from passive_arm.engine.scenario import ScenarioError, load_scenario, parse_override
from passive_arm.engine.system import check_against_fmus, resolve_fmus
from passive_arm.studies.sweep_file import SweepFileError, load_sweep

PAPER = Path(load_scenario("paper").source)
# The words the loaders know, so that generated files reach past the first unknown key.
WORDS = ["experiment", "components", "connections", "events", "actuator", "extends",
         "name", "description", "stop_time", "step", "scheme", "order", "record_interval",
         "max_record_mb", "plant", "controller", "fmu", "step_multiple", "parameters",
         "time", "set", "PassiveArm", "gauss-seidel", "jacobi", "m3", "q3", "tau1",
         "plant.q3 -> controller.q3", "dc_motor", "direct", "base", "axes", "range",
         "values", "repetitions", "count", "parameter", "metrics", "sweep", "scenario",
         "distribution", "normal", "timeout_s", "max_runs", "keep"]
SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])

scalars = st.one_of(
    st.integers(min_value=-2**70, max_value=2**70), st.floats(allow_nan=True),
    st.booleans(), st.sampled_from(WORDS),
    st.text(st.characters(exclude_categories=("Cs",)), max_size=12))
keys = st.one_of(st.sampled_from(WORDS), st.text(min_size=1, max_size=8))
values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(keys, inner, max_size=4)),
    max_leaves=20)
documents = st.dictionaries(keys, values, max_size=6)
# Shaped like a scenario, so that the checks past the tables' structure are reached too.
scenario_documents = st.fixed_dictionaries({}, optional={
    "experiment": st.fixed_dictionaries({}, optional={
        k: values for k in ("name", "stop_time", "step", "scheme", "order",
                            "record_interval", "max_record_mb")}),
    "components": st.dictionaries(st.sampled_from(["plant", "controller", "x"]),
                                  st.fixed_dictionaries({}, optional={
                                      "fmu": st.sampled_from(["PassiveArm", "nope", ""]),
                                      "step_multiple": scalars,
                                      "parameters": st.dictionaries(keys, scalars)}),
                                  max_size=3),
    "connections": st.one_of(st.lists(st.sampled_from(WORDS[-30:]) | st.text(max_size=20),
                                      max_size=3), scalars),
    "events": st.lists(st.fixed_dictionaries({}, optional={
        "time": scalars, "set": st.dictionaries(keys, scalars, max_size=2)}), max_size=2),
    "actuator": scalars})
sweep_documents = st.fixed_dictionaries({}, optional={
    "sweep": st.fixed_dictionaries({}, optional={
        k: values for k in ("name", "scenario", "metrics", "timeout_s", "max_runs",
                            "keep")}),
    "axes": st.dictionaries(st.sampled_from(["plant.m3", "controller.gamma", "x"]), values,
                            max_size=2),
    "repetitions": st.dictionaries(st.sampled_from(["count", "parameter", "first"]),
                                   scalars, max_size=3)})


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return {"nan": "nan", "inf": "inf", "-inf": "-inf"}.get(repr(value), repr(value))
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # TOML basic strings take JSON's escapes
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{_toml_value(k)} = {_toml_value(v)}"
                           for k, v in value.items()) + "}"


def _toml(document: dict) -> str:
    return "".join(f"{_toml_value(k)} = {_toml_value(v)}\n" for k, v in document.items())


def _loads_or_named(load, path, text, errors):
    path.write_text(text, encoding="utf-8", errors="surrogatepass") \
        if isinstance(text, str) else path.write_bytes(text)
    try:
        load(path)
    except errors:
        pass


@SETTINGS
@given(documents | scenario_documents)
def test_generated_scenario_files(tmp_path, document):
    _loads_or_named(load_scenario, tmp_path / "generated.toml", _toml(document),
                    ScenarioError)


@SETTINGS
@given(st.one_of(st.binary(max_size=200), st.text(max_size=200)))
def test_arbitrary_bytes_and_text_as_a_scenario_file(tmp_path, content):
    if isinstance(content, str) and "\x00" in content:
        content = content.encode("utf-8", "surrogatepass")
    _loads_or_named(load_scenario, tmp_path / "noise.toml", content, ScenarioError)


@SETTINGS
@given(st.lists(st.integers(min_value=0, max_value=10_000), min_size=1, max_size=4),
       st.text(max_size=6))
def test_the_paper_file_cut_and_spliced(tmp_path, cuts, insert):
    text = PAPER.read_text()
    for cut in cuts:
        at = cut % max(len(text), 1)
        text = text[:at] + insert + text[at + len(insert) + 1:]
    (tmp_path / "paper.toml").write_text(text)
    _loads_or_named(load_scenario, tmp_path / "cut.toml",
                    f'extends = "{(tmp_path / "paper.toml").as_posix()}"\n', ScenarioError)


overrides = st.one_of(
    st.text(max_size=40),
    st.builds(lambda k, v: f"{k}={v}",
              st.sampled_from(["plant.m3", "plant.disturbance_seed", "controller.law",
                               "experiment.stop_time", "experiment.step", "actuator",
                               "events.0.time", "events.0.plant.payload_mass",
                               "components.plant.step_multiple", "plant.nope",
                               "experiment.scheme", "controller.lambda_s"]),
              st.one_of(scalars.map(_toml_value), st.text(max_size=10))))


@SETTINGS
@given(st.text(max_size=60))
def test_parse_override_of_any_text(text):
    try:
        key, _value = parse_override(text)
    except ScenarioError:
        return
    assert key and "=" in text


@SETTINGS
@given(st.lists(overrides, max_size=4))
def test_overrides_on_the_paper_scenario_are_checked_against_the_fmus(fmu_dir, texts):
    try:
        scenario = load_scenario("paper", texts)
        check_against_fmus(scenario, resolve_fmus(scenario, fmu_dir, build=False))
    except ScenarioError:
        pass


@SETTINGS
@given(documents | sweep_documents)
def test_generated_sweep_files(tmp_path, document):
    _loads_or_named(load_sweep, tmp_path / "generated_sweep.toml", _toml(document),
                    SweepFileError)
