"""Scenario files: a co-simulated system and its experiment, as TOML.

The format is documented in ``orchestration/scenarios/README.md``. :func:`load_scenario`
reads a file (following ``extends``), applies command-line style overrides, merges the
actuator fragment and checks everything that can be checked without the FMUs; checks
against the FMUs' model descriptions (variables, causalities) are done by
:mod:`passive_arm.engine.system` before any step.

Resolution order: the ``extends`` chain (base first, each file deep-merged over it), then
the ``experiment.*`` and ``actuator`` overrides, then the actuator fragment (its components
under the scenario's, its connections appended, its ``overrides`` applied), then the
component overrides. Every problem raises :class:`ScenarioError` naming the file, key,
component or variable at fault.
"""

from __future__ import annotations

import copy
import difflib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

SCENARIO_DIR = Path(__file__).parents[1] / "scenarios"
ACTUATOR_DIR = SCENARIO_DIR / "actuators"
SCHEMES = ("gauss-seidel", "jacobi")
# Relative tolerance for "a multiple of the step" (24 / 1e-3 is 23999.999999999996).
MULTIPLE_RTOL = 1e-9

TOP_KEYS = ("extends", "actuator", "implementation", "fmi_version", "experiment",
            "components", "connections", "events")
IMPLEMENTATIONS = ("python", "native")
"""Which build of this repository's models a model identifier names: the pythonfmu FMUs
(FMI 2.0) or the native C ones (FMI 2.0 or 3.0)."""
FMI_VERSIONS = ("2.0", "3.0")
EXPERIMENT_KEYS = ("name", "description", "stop_time", "step", "scheme", "order",
                   "record_interval", "record", "max_record_mb")
DEFAULT_MAX_RECORD_MB = 2048.0
COMPONENT_KEYS = ("fmu", "step_multiple", "parameters", "start")
EVENT_KEYS = ("time", "set")
FRAGMENT_KEYS = ("description", "components", "connections", "overrides")


class ScenarioError(ValueError):
    """A scenario that cannot be run: the message names the offending thing."""


@dataclass(frozen=True)
class Connection:
    """``source_component.source_variable -> target_component.target_variable``."""

    source: str
    source_variable: str
    target: str
    target_variable: str

    def __str__(self):
        return (f"{self.source}.{self.source_variable} -> "
                f"{self.target}.{self.target_variable}")


@dataclass
class Component:
    """One FMU instance of the system.

    Attributes
    ----------
    fmu : str
        Model identifier (an FMU of the build folder) or a path to a ``.fmu``.
    step_multiple : int
        The component steps every ``step_multiple`` base steps.
    parameters, start : dict
        Values set before initialisation: parameters and start values of unconnected
        inputs (either table accepts either causality; the split is for the reader).
    """

    fmu: str
    step_multiple: int = 1
    parameters: dict = field(default_factory=dict)
    start: dict = field(default_factory=dict)


@dataclass
class Event:
    """At ``time`` (s), set inputs: ``values`` maps "component.variable" -> value."""

    time: float
    values: dict


@dataclass
class Scenario:
    """A resolved scenario (see the module docstring).

    Attributes
    ----------
    name, description : str
    stop_time, step, record_interval : float
        Seconds; ``step`` is the base communication step.
    scheme : {"gauss-seidel", "jacobi"}
    order : list of str
        Gauss-Seidel order of every component (declared order first, the components it
        leaves out appended in declaration order).
    record : list of str or None
        "component.variable" names to record; ``None`` records every output.
    components : dict
        Name -> :class:`Component`, in declaration order.
    connections : list of Connection
    events : list of Event
        Sorted by time.
    actuator : str or None
        The actuator fragment that was merged.
    implementation : {"python", "native"}
        The build of this repository's models that model identifiers name.
    fmi_version : {"2.0", "3.0"}
        The FMI version of those FMUs (3.0: native only).
    source : str or None
        The file the scenario was read from.
    """

    name: str
    description: str
    stop_time: float
    step: float
    scheme: str
    order: list
    record_interval: float
    record: list | None
    components: dict
    connections: list
    events: list
    actuator: str | None = None
    source: str | None = None
    max_record_mb: float = DEFAULT_MAX_RECORD_MB
    implementation: str = "python"
    fmi_version: str = "2.0"

    @property
    def n_steps(self) -> int:
        """Number of base communication steps."""
        return round(self.stop_time / self.step)

    @property
    def record_multiple(self) -> int:
        """Base steps per recorded sample."""
        return round(self.record_interval / self.step)

    def to_dict(self) -> dict:
        """The resolved scenario as a TOML-like dict (loadable by :meth:`from_dict`)."""
        experiment = {"name": self.name, "description": self.description,
                      "stop_time": self.stop_time, "step": self.step,
                      "scheme": self.scheme, "order": list(self.order),
                      "record_interval": self.record_interval}
        if self.max_record_mb != DEFAULT_MAX_RECORD_MB:
            experiment["max_record_mb"] = self.max_record_mb
        if self.record is not None:
            experiment["record"] = list(self.record)
        data = {"experiment": experiment,
                "components": {
                    name: {"fmu": c.fmu, "step_multiple": c.step_multiple,
                           "parameters": dict(c.parameters), "start": dict(c.start)}
                    for name, c in self.components.items()},
                "connections": [str(c) for c in self.connections],
                "events": [{"time": e.time, "set": dict(e.values)} for e in self.events]}
        if self.actuator is not None:
            data["actuator"] = self.actuator
        data["implementation"] = self.implementation
        data["fmi_version"] = self.fmi_version
        return data

    @classmethod
    def from_dict(cls, data: dict, source: str | None = None) -> "Scenario":
        """Check and build a scenario from a resolved dict (no ``extends``, no fragment:
        an ``actuator`` key is kept as a label only)."""
        data = copy.deepcopy(data)
        origin = source or "scenario"
        data.pop("extends", None)
        _check_keys(data, TOP_KEYS, origin)
        return _build(data, origin, source)


def parse_connection(text: str, where: str = "connection") -> Connection:
    """``"a.x -> b.y"`` as a :class:`Connection`."""
    if not isinstance(text, str):
        raise ScenarioError(f"{where}: {text!r} is not a string 'a.x -> b.y'")
    source, arrow, target = text.partition("->")
    if not arrow:
        raise ScenarioError(f"{where}: {text!r} is not of the form 'a.x -> b.y'")
    (sc, sv), (tc, tv) = (_endpoint(source, where), _endpoint(target, where))
    return Connection(sc, sv, tc, tv)


def _endpoint(text: str, where: str) -> tuple[str, str]:
    component, dot, variable = text.strip().partition(".")
    if not (dot and component and variable) or " " in text.strip():
        raise ScenarioError(f"{where}: {text.strip()!r} is not of the form "
                            "component.variable")
    return component, variable


# -- reading files -------------------------------------------------------------------------

def scenario_path(path_or_name) -> Path:
    """The file of a scenario given as a path or as a name in ``orchestration/scenarios``."""
    path = Path(path_or_name)
    if path.is_file():
        return path.resolve()
    for candidate in (SCENARIO_DIR / path, SCENARIO_DIR / f"{path}.toml"):
        if candidate.is_file():
            return candidate.resolve()
    known = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
    raise ScenarioError(f"scenario {str(path_or_name)!r} not found (not a file, and not "
                        f"one of the shipped scenarios {known})")


def read_toml(path: Path) -> dict:
    """Parse a TOML file; a syntax error names the file and line."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not a TOML file (not UTF-8 text: byte "
                            f"{exc.object[exc.start]:#04x} at offset {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: malformed TOML: {exc}") from None


def _read_chain(path: Path, seen: tuple[Path, ...] = ()) -> dict:
    if path in seen:
        chain = " -> ".join(str(p) for p in (*seen, path))
        raise ScenarioError(f"{path}: 'extends' loops back on itself ({chain})")
    data = read_toml(path)
    _check_keys(data, TOP_KEYS, str(path))
    _check_connections_list(data, str(path))
    _resolve_fmu_paths(data.get("components"), path.parent)
    base_name = data.pop("extends", None)
    if base_name is None:
        return data
    if not isinstance(base_name, str):
        raise ScenarioError(f"{path}: extends = {base_name!r} must be a file name")
    base_path = path.parent / base_name
    if not base_path.is_file():
        try:
            base_path = scenario_path(base_name)
        except ScenarioError:
            raise ScenarioError(f"{path}: extends = {base_name!r}: no such file next to "
                                f"it nor in {SCENARIO_DIR}") from None
    return deep_merge(_read_chain(base_path.resolve(), (*seen, path)), data)


def _resolve_fmu_paths(components, folder: Path) -> None:
    """Make relative ``.fmu`` paths relative to the file that names them."""
    if not isinstance(components, dict):
        return
    for component in components.values():
        fmu = component.get("fmu") if isinstance(component, dict) else None
        if isinstance(fmu, str) and fmu.endswith(".fmu") and not Path(fmu).is_absolute():
            component["fmu"] = str((folder / fmu).resolve())


def deep_merge(base: dict, top: dict) -> dict:
    """``top`` merged over ``base``: tables merge recursively, anything else in ``top``
    (lists included) replaces ``base``'s."""
    merged = copy.deepcopy(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = deep_merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def _check_keys(table, allowed, where: str) -> None:
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: expected a table, got {table!r}")
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ScenarioError(f"{where}: unknown key {key!r}{hint}; allowed: "
                                f"{', '.join(allowed)}")


# -- overrides -----------------------------------------------------------------------------

def parse_override(text) -> tuple[str, object]:
    """``"plant.m3=0.7"`` as ``("plant.m3", 0.7)``; the value is a TOML scalar (an
    unquoted word that is not one is taken as a string, so ``actuator=DCMotor`` works)."""
    if isinstance(text, tuple):
        key, value = text
        return str(key), value
    key, eq, raw = str(text).partition("=")
    key, raw = key.strip(), raw.strip()
    if not (eq and key and raw):
        raise ScenarioError(f"override {text!r} is not of the form key=value")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        if not all(ch.isalnum() or ch in "_-." for ch in raw):
            raise ScenarioError(f"override {text!r}: value {raw!r} is not a TOML value "
                                "(quote strings)") from None
        value = raw
    return key, value


def _apply_top_override(data: dict, key: str, value) -> bool:
    """Apply an ``actuator=``, ``experiment.*`` or ``events.*`` override; False if it is
    not one."""
    if key in ("actuator", "implementation", "fmi_version"):
        data[key] = value
        return True
    head, _, rest = key.partition(".")
    if head == "events":
        _apply_event_override(data, key, value)
        return True
    if head != "experiment":
        return False
    if rest not in EXPERIMENT_KEYS:
        _check_keys({rest: None}, EXPERIMENT_KEYS, f"override {key}")
    data.setdefault("experiment", {})[rest] = value
    return True


def _apply_event_override(data: dict, key: str, value) -> None:
    """``events.<i>.time`` or ``events.<i>.<component>.<variable>``: the time of the i-th
    ``[[events]]`` table (file order, from 0), or a value it already sets."""
    index, _, target = key.partition(".")[2].partition(".")
    events = data.get("events", [])
    if not (index.isdigit() and int(index) < len(events) and target):
        raise ScenarioError(f"override {key}: expected events.<i>.time or "
                            f"events.<i>.<component>.<variable> with i < {len(events)} "
                            "(the scenario's [[events]], from 0)")
    event = events[int(index)]
    if target == "time":
        event["time"] = value
    elif target in event.get("set", {}):
        event["set"][target] = value
    else:
        raise ScenarioError(f"override {key}: events[{index}] (time = {event.get('time')}) "
                            f"sets {sorted(event.get('set', {}))}, not {target!r}")


def _apply_component_override(data: dict, key: str, value, where: str) -> None:
    components = data.get("components", {})
    parts = key.split(".")
    if parts[0] == "components" and len(parts) == 3 and parts[2] in ("fmu", "step_multiple"):
        name, attribute = parts[1], parts[2]
        if name not in components:
            raise ScenarioError(f"{where} {key}: unknown component {name!r}; known: "
                                f"{sorted(components)}")
        components[name][attribute] = value
        return
    if parts[0] == "components" and len(parts) == 4 and parts[2] in ("parameters", "start"):
        name, table, variable = parts[1], parts[2], parts[3]
    elif len(parts) == 2:
        name, table, variable = parts[0], None, parts[1]
    else:
        raise ScenarioError(f"{where} {key}: expected component.variable, "
                            "experiment.<key>, actuator, or components.<name>.<field>")
    if name not in components:
        raise ScenarioError(f"{where} {key}: unknown component {name!r}; known: "
                            f"{sorted(components)}")
    component = components[name]
    if table is None:
        table = "start" if variable in component.get("start", {}) else "parameters"
    component.setdefault(table, {})[variable] = value


# -- the actuator fragment -------------------------------------------------------------------

def actuator_names() -> list[str]:
    """Names of the shipped actuator fragments."""
    return sorted(p.stem for p in ACTUATOR_DIR.glob("*.toml"))


def actuator_fragment(name: str, where: str) -> Path:
    """The fragment file an ``actuator`` value names.

    A shipped fragment's name (``dc_motor``), the model identifier of the actuator FMU a
    shipped fragment uses (``DCMotor``), or the path of a user's own fragment file
    (``my_motor.toml``: relative to the scenario file's folder, else to the current folder).
    """
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{where}: actuator = {name!r} must be a fragment name")
    if name.endswith(".toml"):
        for path in (Path(where).parent / name, Path(name)):
            if path.is_file():
                return path
        raise ScenarioError(f"{where}: actuator fragment file {name!r} not found")
    path = ACTUATOR_DIR / f"{name}.toml"
    if path.is_file():
        return path
    for candidate in sorted(ACTUATOR_DIR.glob("*.toml")):
        fmu = read_toml(candidate).get("components", {}).get("actuator", {}).get("fmu")
        if fmu == name:
            return candidate
    raise ScenarioError(f"{where}: unknown actuator {name!r}; known: {actuator_names()}, "
                        "their FMUs' model identifiers, or a fragment file path (*.toml)")


def _check_connections_list(data: dict, where: str) -> None:
    connections = data.get("connections", [])
    if not isinstance(connections, list):
        raise ScenarioError(f"{where}: connections = {connections!r} must be a list of "
                            "'a.x -> b.y' strings, e.g. connections = [\"a.x -> b.y\"]")


def _merge_actuator(data: dict, name, where: str) -> list[tuple[str, object]]:
    """Merge the fragment ``name`` into ``data``; returns its overrides."""
    path = actuator_fragment(name, where)
    fragment = read_toml(path)
    _check_keys(fragment, FRAGMENT_KEYS, str(path))
    _check_connections_list(fragment, str(path))
    # The scenario's own settings win over the fragment's defaults.
    data["components"] = deep_merge(fragment.get("components", {}),
                                    data.get("components", {}))
    data["connections"] = [*data.get("connections", []), *fragment.get("connections", [])]
    overrides = fragment.get("overrides", {})
    _check_table(overrides, f"{path}: overrides")
    return list(overrides.items())


# -- checks --------------------------------------------------------------------------------

def _check_table(table, where: str) -> dict:
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: expected a table, got {table!r}")
    for key, value in table.items():
        if isinstance(value, bool):
            continue
        if isinstance(value, (int, float)):
            if not math.isfinite(value):
                raise ScenarioError(f"{where}.{key} = {value!r} is not finite")
            continue
        raise ScenarioError(f"{where}.{key} = {value!r} is not a number or boolean")
    return table


def _positive(experiment: dict, key: str, where: str, default=None,
              unit: str = "seconds") -> float:
    value = experiment.get(key, default)
    if value is None:
        raise ScenarioError(f"{where}: experiment.{key} is missing")
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value <= 0:
        raise ScenarioError(f"{where}: experiment.{key} = {value!r} must be a positive "
                            f"number of {unit}")
    return float(value)


def _is_multiple(value: float, step: float) -> bool:
    n = round(value / step)
    return n >= 1 and abs(n * step - value) <= MULTIPLE_RTOL * value


def _build(data: dict, where: str, source: str | None) -> Scenario:
    experiment = data.get("experiment")
    if experiment is None:
        raise ScenarioError(f"{where}: no [experiment] table")
    _check_keys(experiment, EXPERIMENT_KEYS, f"{where}: [experiment]")
    step = _positive(experiment, "step", where)
    stop_time = _positive(experiment, "stop_time", where)
    record_interval = _positive(experiment, "record_interval", where, default=step)
    max_record_mb = _positive(experiment, "max_record_mb", where,
                              default=DEFAULT_MAX_RECORD_MB, unit="megabytes")
    if not _is_multiple(stop_time, step):
        raise ScenarioError(f"{where}: experiment.stop_time = {stop_time!r} is not a "
                            f"multiple of experiment.step = {step!r}")
    if not _is_multiple(record_interval, step):
        raise ScenarioError(f"{where}: experiment.record_interval = {record_interval!r} is "
                            f"not a multiple of experiment.step = {step!r}")
    scheme = experiment.get("scheme", "gauss-seidel")
    if scheme not in SCHEMES:
        raise ScenarioError(f"{where}: experiment.scheme = {scheme!r}; expected one of "
                            f"{SCHEMES}")

    raw_components = data.get("components")
    if not raw_components:
        raise ScenarioError(f"{where}: no [components.<name>] tables")
    _check_table_of_tables(raw_components, f"{where}: components")
    components = {}
    for name, raw in raw_components.items():
        cwhere = f"{where}: [components.{name}]"
        if "." in name or not name:
            raise ScenarioError(f"{cwhere}: a component name cannot contain '.'")
        _check_keys(raw, COMPONENT_KEYS, cwhere)
        fmu = raw.get("fmu")
        if not isinstance(fmu, str) or not fmu:
            raise ScenarioError(f"{cwhere}: fmu = {fmu!r} must be a model identifier or "
                                "a path to a .fmu")
        multiple = raw.get("step_multiple", 1)
        if isinstance(multiple, bool) or not isinstance(multiple, int) or multiple < 1:
            raise ScenarioError(f"{cwhere}: step_multiple = {multiple!r} must be an "
                                "integer >= 1")
        if round(stop_time / step) % multiple:
            raise ScenarioError(f"{cwhere}: step_multiple = {multiple}: its step "
                                f"{multiple * step:g} s does not divide stop_time = "
                                f"{stop_time:g} s (its last step would end after it)")
        parameters = _check_table(raw.get("parameters", {}),
                                  f"{where}: components.{name}.parameters")
        start = _check_table(raw.get("start", {}), f"{where}: components.{name}.start")
        both = sorted(set(parameters) & set(start))
        if both:
            raise ScenarioError(f"{cwhere}: {both} set in both parameters and start")
        components[name] = Component(fmu, multiple, dict(parameters), dict(start))

    def known(component, what):
        if component not in components:
            raise ScenarioError(f"{where}: {what}: unknown component {component!r}; "
                                f"known: {list(components)}")

    raw_connections = data.get("connections", [])
    if not isinstance(raw_connections, list):
        raise ScenarioError(f"{where}: connections must be a list of 'a.x -> b.y' strings")
    connections, fed_by = [], {}
    for text in raw_connections:
        connection = parse_connection(text, f"{where}: connection")
        known(connection.source, f"connection {text!r}")
        known(connection.target, f"connection {text!r}")
        target = (connection.target, connection.target_variable)
        if target in fed_by:
            raise ScenarioError(f"{where}: input {connection.target}."
                                f"{connection.target_variable} is connected twice (from "
                                f"{fed_by[target]} and from {connection.source}."
                                f"{connection.source_variable})")
        fed_by[target] = f"{connection.source}.{connection.source_variable}"
        connections.append(connection)

    order = experiment.get("order", list(components))
    if not isinstance(order, list) or not all(isinstance(n, str) for n in order):
        raise ScenarioError(f"{where}: experiment.order = {order!r} must be a list of "
                            "component names")
    duplicates = sorted({n for n in order if order.count(n) > 1})
    if duplicates:
        raise ScenarioError(f"{where}: experiment.order names {duplicates} twice")
    order = [n for n in order if n in components]
    order += [n for n in components if n not in order]

    record = experiment.get("record")
    if record is not None:
        if not isinstance(record, list):
            raise ScenarioError(f"{where}: experiment.record must be a list of "
                                "'component.variable' names")
        for name in record:
            if not isinstance(name, str):
                raise ScenarioError(f"{where}: experiment.record entry {name!r} is not a "
                                    "'component.variable' string")
            component, _ = _endpoint(name, f"{where}: experiment.record")
            known(component, f"experiment.record {name!r}")
        if len(set(record)) != len(record):
            raise ScenarioError(f"{where}: experiment.record names a signal twice")

    raw_events = data.get("events", [])
    if not isinstance(raw_events, list):
        raise ScenarioError(f"{where}: events must be an array of [[events]] tables")
    events = []
    for i, raw in enumerate(raw_events):
        ewhere = f"{where}: events[{i}]"
        _check_keys(raw, EVENT_KEYS, ewhere)
        time = raw.get("time")
        if isinstance(time, bool) or not isinstance(time, (int, float)) \
                or not (0.0 <= time <= stop_time):
            raise ScenarioError(f"{ewhere}: time = {time!r} is outside [0, stop_time = "
                                f"{stop_time!r}]")
        values = raw.get("set")
        if not values:
            raise ScenarioError(f"{ewhere}: 'set' must be a table of "
                                "\"component.variable\" = value")
        _check_table(values, f"{ewhere}.set")
        for endpoint in values:
            component, variable = _endpoint(endpoint, f"{ewhere}.set")
            known(component, f"events[{i}] {endpoint!r}")
            if (component, variable) in fed_by:
                raise ScenarioError(f"{ewhere}: sets {endpoint}, which is connected from "
                                    f"{fed_by[component, variable]} (the connection "
                                    "would overwrite it)")
        events.append(Event(float(time), dict(values)))
    events.sort(key=lambda e: e.time)

    name = experiment.get("name") or (Path(source).stem if source else "scenario")
    description = experiment.get("description", "")
    if not isinstance(name, str) or not isinstance(description, str):
        raise ScenarioError(f"{where}: experiment.name and description must be strings")
    if any(ch in name for ch in "/\\") or name.startswith("."):
        raise ScenarioError(f"{where}: experiment.name = {name!r} must be usable as a "
                            "folder name")
    actuator = data.get("actuator")
    implementation, fmi_version = _implementation(data, where)
    return Scenario(name=name, description=description, stop_time=stop_time, step=step,
                    scheme=scheme, order=order, record_interval=record_interval,
                    max_record_mb=max_record_mb,
                    record=None if record is None else list(record),
                    components=components, connections=connections, events=events,
                    actuator=actuator, source=source, implementation=implementation,
                    fmi_version=fmi_version)


def _implementation(data: dict, where: str) -> tuple[str, str]:
    implementation = data.get("implementation", "python")
    if implementation not in IMPLEMENTATIONS:
        raise ScenarioError(f"{where}: implementation = {implementation!r} must be one of "
                            f"{', '.join(IMPLEMENTATIONS)}")
    version = data.get("fmi_version", "2.0")
    # `--set fmi_version=3.0` arrives as the float 3.0.
    if isinstance(version, (int, float)) and not isinstance(version, bool):
        version = f"{float(version):.1f}"
    if version not in FMI_VERSIONS:
        raise ScenarioError(f"{where}: fmi_version = {data.get('fmi_version')!r} must be one "
                            f"of {', '.join(FMI_VERSIONS)}")
    if version == "3.0" and implementation != "native":
        raise ScenarioError(f"{where}: fmi_version = 3.0 needs implementation = \"native\" "
                            "(the Python FMUs are FMI 2.0)")
    return implementation, version


def _check_table_of_tables(table, where):
    if not isinstance(table, dict) or not all(isinstance(v, dict) for v in table.values()):
        raise ScenarioError(f"{where}: expected [components.<name>] tables")


# -- entry point ---------------------------------------------------------------------------

def load_scenario(path_or_name, overrides=()) -> Scenario:
    """Read, resolve and check a scenario.

    Parameters
    ----------
    path_or_name : str or Path
        A TOML file, or the name of a scenario in ``orchestration/scenarios/``.
    overrides : iterable
        ``"key=value"`` strings (or ``(key, value)`` pairs): ``component.variable``
        (a parameter or input start value), ``experiment.<key>``, ``actuator``,
        ``components.<name>.{fmu,step_multiple}``, or ``events.<i>.time`` /
        ``events.<i>.<component>.<variable>`` (the i-th ``[[events]]``, from 0).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Naming the file, key, component or variable at fault.
    """
    path = scenario_path(path_or_name)
    data = _read_chain(path)
    parsed = [parse_override(o) for o in overrides]
    component_overrides = []
    for key, value in parsed:
        if not _apply_top_override(data, key, value):
            component_overrides.append((key, value))
    actuator = data.get("actuator")
    if actuator is not None:
        for key, value in _merge_actuator(data, actuator, str(path)):
            _apply_component_override(data, key, value, f"actuator {actuator!r} override")
    for key, value in component_overrides:
        _apply_component_override(data, key, value, "override")
    return _build(data, str(path), str(path))
