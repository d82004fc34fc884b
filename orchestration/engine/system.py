"""A scenario's system checked against its FMUs: where each FMU is, and whether every
name and causality the scenario uses exists in the FMU's model description.

Everything here runs before any FMU is instantiated, so a bad scenario costs no step.
"""

from __future__ import annotations

from pathlib import Path

from passive_arm.engine.fmi import exclusive_minima, model_description, unit_of
from passive_arm.engine.scenario import Scenario, ScenarioError, did_you_mean

SETTABLE = ("parameter", "input")
VALUE_TYPES = ("Real", "Integer", "Boolean")


def model_fmu_dir(scenario: Scenario, fmu_dir) -> Path:
    """The folder where the scenario's model identifiers are looked up: the build folder
    for the Python FMUs, its ``native-fmi2``/``native-fmi3`` for the native ones."""
    if scenario.implementation == "native":
        from passive_arm.fmus.native_build import native_dir

        return native_dir(fmu_dir, scenario.fmi_version)
    return Path(fmu_dir)


def resolve_fmus(scenario: Scenario, fmu_dir, build: bool = True) -> dict[str, Path]:
    """Component name -> FMU file.

    A component's ``fmu`` is a path to a ``.fmu`` or a model identifier looked up in
    :func:`model_fmu_dir` (the scenario's ``implementation`` and ``fmi_version``). With
    ``build``, the identifiers that are models of this repository are (re)built there first
    when missing or outdated (fast when nothing changed).
    """
    fmu_dir = Path(fmu_dir)
    folder = model_fmu_dir(scenario, fmu_dir)
    identifiers = sorted({c.fmu for c in scenario.components.values()
                          if not c.fmu.endswith(".fmu")})
    if build and identifiers:
        from passive_arm.fmus.build import build_all, discover_models

        known = {m.model_identifier for m in discover_models()}
        wanted = [name for name in identifiers if name in known]
        if wanted and scenario.implementation == "native":
            from passive_arm.fmus.native_build import build_all_native

            build_all_native(fmu_dir, scenario.fmi_version, names=wanted)
        elif wanted:
            build_all(fmu_dir, names=wanted)
    paths = {}
    for name, component in scenario.components.items():
        path = (Path(component.fmu) if component.fmu.endswith(".fmu")
                else folder / f"{component.fmu}.fmu")
        if not path.is_file():
            available = sorted(p.stem for p in folder.glob("*.fmu")) \
                if folder.is_dir() else []
            raise ScenarioError(f"{scenario.at(f'components.{name}.fmu')}: FMU "
                                f"{component.fmu!r} not found ({path})"
                                f"{did_you_mean(component.fmu, available)}; FMUs in "
                                f"{folder}: {available}")
        paths[name] = path
    return paths


def _variable(variables: dict, component: str, name: str, what: str):
    if name not in variables[component]:
        raise ScenarioError(f"{what}: component {component} has no variable {name!r}"
                            f"{did_you_mean(name, variables[component])}")
    return variables[component][name]


FMI_INTEGER_RANGE = (-2**31, 2**31 - 1)


def _check_value(variable, value, where: str, exclusive_minima=frozenset()) -> None:
    """Raise ScenarioError when ``value`` does not fit the variable: its type, FMI's Integer
    range, and the range its model description declares (``min``/``max``, and the minima
    the FMU's vendor annotation says are exclusive)."""
    if variable.type not in VALUE_TYPES:
        raise ScenarioError(f"{where}: {variable.name} is a {variable.type} variable; only "
                            f"{VALUE_TYPES} can be set")
    if variable.type == "Boolean":
        if not isinstance(value, bool) and value not in (0, 1):
            raise ScenarioError(f"{where} = {value!r}: {variable.name} is a Boolean variable")
        return
    if variable.type == "Integer":
        if isinstance(value, bool) or not float(value).is_integer():
            raise ScenarioError(f"{where} = {value!r}: {variable.name} is an Integer "
                                "variable (a whole number)")
        low, high = FMI_INTEGER_RANGE
        if not low <= value <= high:
            raise ScenarioError(f"{where} = {value!r} does not fit an FMI Integer "
                                f"[{low}, {high}]")
    minimum = None if variable.min is None else float(variable.min)
    maximum = None if variable.max is None else float(variable.max)
    exclusive = variable.name in exclusive_minima
    below = minimum is not None and (value <= minimum if exclusive else value < minimum)
    above = maximum is not None and value > maximum
    if below or above:
        number = (lambda x: f"{int(x)}") if variable.type == "Integer" else (
            lambda x: f"{x:g}")
        bounds = []
        if minimum is not None:
            bounds.append(f"{'>' if exclusive else '>='} {number(minimum)}")
        if maximum is not None:
            bounds.append(f"<= {number(maximum)}")
        unit = f" {unit_of(variable)}" if unit_of(variable) else ""
        meaning = f" ({variable.description})" if variable.type == "Integer" \
            and variable.description else ""
        raise ScenarioError(f"{where} = {value!r} is outside the range of {variable.name}: "
                            f"{' and '.join(bounds)}{unit}{meaning}")


def check_against_fmus(scenario: Scenario, paths: dict[str, Path]) -> dict[str, dict]:
    """Check every variable the scenario names against the FMUs.

    Returns
    -------
    dict
        Component name -> {variable name -> fmpy ScalarVariable}.

    Raises
    ------
    ScenarioError
        Unknown variable, a connection from a non-output or into a non-input, a
        non-Real connection, a value set on an output, an event on a non-input.
    """
    variables = {name: {v.name: v for v in model_description(path).modelVariables}
                 for name, path in paths.items()}
    exclusive = {name: exclusive_minima(path) for name, path in paths.items()}
    connected = {(c.target, c.target_variable): c for c in scenario.connections}
    for name, component in scenario.components.items():
        for table in ("parameters", "start"):
            for var_name, value in getattr(component, table).items():
                where = scenario.at(f"components.{name}.{table}.{var_name}")
                variable = _variable(variables, name, var_name, where)
                if variable.causality not in SETTABLE:
                    raise ScenarioError(f"{where}: {var_name} is an {variable.causality}, "
                                        "not a parameter or input")
                if (name, var_name) in connected:
                    raise ScenarioError(f"{where}: input {name}.{var_name} is connected "
                                        f"({connected[name, var_name]}), a start value "
                                        "would be overwritten")
                _check_value(variable, value, where, exclusive[name])
    for connection in scenario.connections:
        where = f"connection {connection}"
        source = _variable(variables, connection.source, connection.source_variable, where)
        target = _variable(variables, connection.target, connection.target_variable, where)
        if source.causality != "output":
            raise ScenarioError(f"{where}: source {connection.source}."
                                f"{connection.source_variable} is an {source.causality}, "
                                "not an output")
        if target.causality != "input":
            raise ScenarioError(f"{where}: target {connection.target}."
                                f"{connection.target_variable} is an {target.causality}, "
                                "not an input")
        if source.type != "Real" or target.type != "Real":
            raise ScenarioError(f"{where}: only Real variables can be connected "
                                f"({source.type} -> {target.type})")
    for i, event in enumerate(scenario.events):
        for endpoint, value in event.values.items():
            component, _, var_name = endpoint.partition(".")
            where = (f"{scenario.at(f'events[{i}].set.{endpoint}')} "
                     f"(event at t = {event.time:g} s)")
            variable = _variable(variables, component, var_name, where)
            if variable.causality != "input":
                raise ScenarioError(f"{where}: {var_name} is an {variable.causality}; events "
                                    "set inputs only")
            _check_value(variable, value, where, exclusive[component])
    for endpoint in scenario.record or ():
        component, _, var_name = endpoint.partition(".")
        where = f"{scenario.at('experiment.record')} {endpoint!r}"
        variable = _variable(variables, component, var_name, where)
        if variable.type not in VALUE_TYPES:
            raise ScenarioError(f"{where}: a {variable.type} variable cannot be recorded")
    return variables


def recorded_signals(scenario: Scenario, variables: dict[str, dict]) -> list[str]:
    """The signals a run records: ``experiment.record`` or every output of every
    component (declaration order, then model-description order)."""
    if scenario.record is not None:
        return list(scenario.record)
    return [f"{name}.{v.name}" for name in scenario.components
            for v in variables[name].values()
            if v.causality == "output" and v.type in VALUE_TYPES]
