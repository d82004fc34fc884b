"""Scenario files: a co-simulated system and its experiment, as TOML.

The format is documented in ``orchestration/scenarios/README.md``. :func:`load_scenario`
reads a file (following ``extends``), applies command-line style overrides, merges the
actuator and sensor fragments and checks everything that can be checked without the FMUs;
checks against the FMUs' model descriptions (variables, causalities) are done by
:mod:`passive_arm.engine.system` before any step.

Resolution order: the ``extends`` chain (base first, each file deep-merged over it), then
the ``experiment.*``, ``actuator`` and ``sensor`` overrides, then the actuator fragment and
the sensor fragment (each: its components under the scenario's, its connections appended,
its ``overrides`` applied), then the component overrides. Every problem raises
:class:`ScenarioError` naming the file, key, component or variable at fault.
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
SENSOR_DIR = SCENARIO_DIR / "sensors"
FRAGMENT_DIRS = {"actuator": ACTUATOR_DIR, "sensor": SENSOR_DIR}
"""The kinds of fragment, in merge order: the top-level key that selects one and the folder
of the shipped ones (a fragment's component of that kind is named as the key)."""
SCHEMES = ("gauss-seidel", "jacobi")
# Relative tolerance for "a multiple of the step" (24 / 1e-3 is 23999.999999999996).
MULTIPLE_RTOL = 1e-9

TOP_KEYS = ("extends", "actuator", "sensor", "implementation", "fmi_version", "experiment",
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


def did_you_mean(word, choices) -> str:
    """`` (did you mean 'x'?)`` when one of ``choices`` is close to ``word``, else ``""``."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _at(origins: dict, address: str, where: str | None) -> str:
    """``address`` after what set it: its entry of ``origins``, else ``where`` (the
    scenario's file)."""
    prefix = origins.get(address, where)
    return f"{prefix}: {address}" if prefix else address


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
    sensor : str or None
        The sensor fragment that was merged.
    implementation : {"python", "native"}
        The build of this repository's models that model identifiers name.
    fmi_version : {"2.0", "3.0"}
        The FMI version of those FMUs (3.0: native only).
    source : str or None
        The file the scenario was read from.
    origins : dict
        Where the values that are not the source file's were written, so an error about
        one names what the user typed: address (``components.plant.parameters.m3``,
        ``experiment.stop_time``, ``events[0].time``: events in :attr:`events`' order) ->
        ``--set plant.m3=0`` for an override, or the file (a base it ``extends``, an
        actuator or sensor fragment). See :meth:`at`.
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
    sensor: str | None = None
    origins: dict = field(default_factory=dict)

    def at(self, address: str) -> str:
        """How an error names the value at ``address``: after the override or file that
        set it (:attr:`origins`), else after the scenario's file."""
        return _at(self.origins, address, self.source)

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
        if self.sensor is not None:
            data["sensor"] = self.sensor
        data["implementation"] = self.implementation
        data["fmi_version"] = self.fmi_version
        return data

    @classmethod
    def from_dict(cls, data: dict, source: str | None = None,
                  origins: dict | None = None) -> "Scenario":
        """Check and build a scenario from a resolved dict (no ``extends``, no fragment:
        ``actuator`` and ``sensor`` keys are kept as labels only); ``origins`` as in
        :attr:`origins` (a scenario's, to keep naming its overrides)."""
        data = copy.deepcopy(data)
        origin = source or "scenario"
        data.pop("extends", None)
        _check_keys(data, TOP_KEYS, origin)
        return _build(data, origin, source, dict(origins or {}))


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
    raise ScenarioError(f"scenario {str(path_or_name)!r} not found"
                        f"{did_you_mean(path.stem, known)} (not a file, and not one of the "
                        f"shipped scenarios {known})")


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


def _read_chain(path: Path, seen: tuple[Path, ...] = ()) -> tuple[dict, dict]:
    """The file merged over its ``extends`` chain, and the origins (see
    :attr:`Scenario.origins`) of the values the chain gives it."""
    if path in seen:
        chain = " -> ".join(str(p) for p in (*seen, path))
        raise ScenarioError(f"{path}: 'extends' loops back on itself ({chain})")
    data = read_toml(path)
    _check_keys(data, TOP_KEYS, str(path))
    _check_connections_list(data, str(path))
    _resolve_fmu_paths(data.get("components"), path.parent)
    base_name = data.pop("extends", None)
    if base_name is None:
        return data, {}
    if not isinstance(base_name, str):
        raise ScenarioError(f"{path}: extends = {base_name!r} must be a file name")
    base_path = path.parent / base_name
    if not base_path.is_file():
        try:
            base_path = scenario_path(base_name)
        except ScenarioError:
            raise ScenarioError(f"{path}: extends = {base_name!r}: no such file next to "
                                f"it nor in {SCENARIO_DIR}") from None
    base_path = base_path.resolve()
    base, origins = _read_chain(base_path, (*seen, path))
    inherited = {address: origins.get(address, str(base_path))
                 for address, keys in _addresses(base).items() if not _replaces(data, keys)}
    return deep_merge(base, data), inherited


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


def _addresses(table: dict, prefix: str = "", keys: tuple = ()) -> dict[str, tuple]:
    """Every value of a scenario table: its address (:attr:`Scenario.origins`) -> its keys
    in the table (an event's are ``("events",)``: a file's events replace its base's)."""
    found = {}
    for key, value in table.items():
        address, path = f"{prefix}{key}", (*keys, key)
        if isinstance(value, dict):
            found.update(_addresses(value, f"{address}.", path))
        elif path == ("events",) and isinstance(value, list):
            for i, event in enumerate(value):
                if isinstance(event, dict):
                    found.update(dict.fromkeys(_addresses(event, f"events[{i}]."), path))
        else:
            found[address] = path
    return found


def _replaces(top: dict, keys: tuple) -> bool:
    """Whether :func:`deep_merge` of ``top`` over a table replaces its value at ``keys``."""
    node = top
    for key in keys:
        if key not in node:
            return False
        node = node[key]
        if not isinstance(node, dict):
            return True
    return True


def _check_keys(table, allowed, where: str) -> None:
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: expected a table, got {table!r}")
    for key in table:
        if key not in allowed:
            raise ScenarioError(f"{where}: unknown key {key!r}{did_you_mean(key, allowed)}; "
                                f"allowed: {', '.join(allowed)}")


# -- overrides -----------------------------------------------------------------------------

STRING_KEYS = (*FRAGMENT_DIRS, "implementation", "experiment.name", "experiment.description",
               "experiment.scheme")
"""Override keys that take a string (as does ``components.<name>.fmu``): their value is the
text as typed unless it is a quoted TOML string."""


def _takes_string(key: str) -> bool:
    parts = key.split(".")
    return key in STRING_KEYS or (len(parts) == 3 and parts[0] == "components"
                                  and parts[2] == "fmu")


def parse_override(text) -> tuple[str, object]:
    """``"plant.m3=0.7"`` as ``("plant.m3", 0.7)``: the value is a TOML value, or the text as
    typed where the key takes a string (``components.plant.fmu=my/x.fmu``) or where it is
    no TOML value (the checks then name it)."""
    if isinstance(text, tuple):
        key, value = text
        return str(key), value
    key, eq, raw = str(text).partition("=")
    key, raw = key.strip(), raw.strip()
    if not (eq and key and raw):
        raise ScenarioError(f"--set {text!r} is not of the form key=value")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    if _takes_string(key) and not isinstance(value, str):
        value = raw
    return key, value


def override_label(override) -> str:
    """How errors name an override (:attr:`Scenario.origins`): ``--set plant.m3=0`` for a
    command-line string, ``override plant.m3 = 0`` for a ``(key, value)`` pair."""
    if isinstance(override, tuple):
        key, value = override
        return f"override {key} = {value!r}"
    return f"--set {str(override).strip()}"


def _apply_top_override(data: dict, key: str, value, label: str) -> str | None:
    """Apply an ``actuator=``, ``sensor=``, ``experiment.*`` or ``events.*`` override; the
    address it set (:attr:`Scenario.origins`), None if it is not one of those."""
    if key in (*FRAGMENT_DIRS, "implementation", "fmi_version"):
        data[key] = value
        return key
    head, _, rest = key.partition(".")
    if head == "events":
        return _apply_event_override(data, key, value, label)
    if head != "experiment":
        return None
    if rest not in EXPERIMENT_KEYS:
        _check_keys({rest: None}, EXPERIMENT_KEYS, label)
    data.setdefault("experiment", {})[rest] = value
    return key


def _apply_event_override(data: dict, key: str, value, label: str) -> str:
    """``events.<i>.time`` or ``events.<i>.<component>.<variable>``: the time of the i-th
    ``[[events]]`` table (file order, from 0), or a value it already sets."""
    index, _, target = key.partition(".")[2].partition(".")
    events = data.get("events", [])
    if not (index.isdigit() and int(index) < len(events) and target):
        raise ScenarioError(f"{label}: expected events.<i>.time or "
                            f"events.<i>.<component>.<variable> with i < {len(events)} "
                            "(the scenario's [[events]], from 0)")
    event = events[int(index)]
    if target == "time":
        event["time"] = value
        return f"events[{index}].time"
    sets = event.get("set", {})
    if target not in sets:
        raise ScenarioError(f"{label}: events[{index}] (time = {event.get('time')}) sets "
                            f"{sorted(sets)}, not {target!r}{did_you_mean(target, sets)}")
    sets[target] = value
    return f"events[{index}].set.{target}"


def _apply_component_override(data: dict, key: str, value, label: str) -> str:
    """Apply a component override; the address it set (:attr:`Scenario.origins`)."""
    components = data.get("components", {})
    parts = key.split(".")
    if parts[0] == "components" and len(parts) == 3 and parts[2] in ("fmu", "step_multiple"):
        name, attribute = parts[1], parts[2]
        _known_component(name, components, label)
        components[name][attribute] = value
        return key
    if parts[0] == "components" and len(parts) == 4 and parts[2] in ("parameters", "start"):
        name, table, variable = parts[1], parts[2], parts[3]
    elif len(parts) == 2:
        name, table, variable = parts[0], None, parts[1]
    else:
        raise ScenarioError(f"{label}: expected component.variable, experiment.<key>, "
                            "actuator, sensor, or components.<name>.<field>")
    _known_component(name, components, label)
    component = components[name]
    if table is None:
        table = "start" if variable in component.get("start", {}) else "parameters"
    component.setdefault(table, {})[variable] = value
    return f"components.{name}.{table}.{variable}"


def _known_component(name: str, components: dict, label: str) -> None:
    if name not in components:
        raise ScenarioError(f"{label}: unknown component {name!r}"
                            f"{did_you_mean(name, components)}; known: {sorted(components)}")


# -- the actuator and sensor fragments -------------------------------------------------------

def fragment_names(kind: str) -> list[str]:
    """Names of the shipped fragments of a kind of :data:`FRAGMENT_DIRS`."""
    return sorted(p.stem for p in FRAGMENT_DIRS[kind].glob("*.toml"))


def actuator_names() -> list[str]:
    """Names of the shipped actuator fragments."""
    return fragment_names("actuator")


def sensor_names() -> list[str]:
    """Names of the shipped sensor fragments."""
    return fragment_names("sensor")


def fragment_file(kind: str, name: str, where: str, named: str | None = None) -> Path:
    """The fragment file an ``actuator`` or ``sensor`` value (``kind``) names.

    A shipped fragment's name (``dc_motor``, ``encoder``), the model identifier of the FMU
    a shipped fragment's component of that kind uses (``DCMotor``, ``EncoderSensor``), or
    the path of a user's own fragment file (``my_motor.toml``: relative to the folder of
    the scenario file ``where``, else to the current folder). Errors are prefixed with
    ``named``, what set the value (default ``where``).
    """
    named = named or where
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{named}: {kind} = {name!r} must be a fragment name")
    if name.endswith(".toml"):
        for path in (Path(where).parent / name, Path(name)):
            if path.is_file():
                return path
        raise ScenarioError(f"{named}: {kind} fragment file {name!r} not found")
    folder = FRAGMENT_DIRS[kind]
    path = folder / f"{name}.toml"
    if path.is_file():
        return path
    identifiers = []
    for candidate in sorted(folder.glob("*.toml")):
        fmu = read_toml(candidate).get("components", {}).get(kind, {}).get("fmu")
        if fmu == name:
            return candidate
        identifiers.append(fmu)
    known = fragment_names(kind)
    raise ScenarioError(f"{named}: unknown {kind} {name!r}"
                        f"{did_you_mean(name, [*known, *filter(None, identifiers)])}; known: "
                        f"{known}, their FMUs' model identifiers, or a fragment file path "
                        "(*.toml)")


def actuator_fragment(name: str, where: str) -> Path:
    """The fragment file an ``actuator`` value names (:func:`fragment_file`)."""
    return fragment_file("actuator", name, where)


def _check_connections_list(data: dict, where: str) -> None:
    connections = data.get("connections", [])
    if not isinstance(connections, list):
        raise ScenarioError(f"{where}: connections = {connections!r} must be a list of "
                            "'a.x -> b.y' strings, e.g. connections = [\"a.x -> b.y\"]")


def _merge_fragment(data: dict, kind: str, where: str, origins: dict) -> list[tuple]:
    """Merge the ``kind`` fragment that ``data`` names into it, noting in ``origins`` the
    values it brings; returns its overrides as ``(key, value, label)``."""
    path = fragment_file(kind, data[kind], where, origins.get(kind))
    fragment = read_toml(path)
    _check_keys(fragment, FRAGMENT_KEYS, str(path))
    _check_connections_list(fragment, str(path))
    components = fragment.get("components", {})
    # The scenario's own settings win over the fragment's defaults.
    origins.update({address: str(path) for address, keys
                    in _addresses({"components": components}).items()
                    if not _replaces(data, keys)})
    data["components"] = deep_merge(components, data.get("components", {}))
    data["connections"] = [*data.get("connections", []), *fragment.get("connections", [])]
    overrides = fragment.get("overrides", {})
    _check_table(overrides, "overrides", lambda address: f"{path}: {address}")
    return [(key, value, f"{path}: overrides.{key}") for key, value in overrides.items()]


# -- checks --------------------------------------------------------------------------------

def _check_table(table, address: str, at) -> dict:
    """A table of numbers or booleans at ``address``; ``at(address)`` names a value."""
    if not isinstance(table, dict):
        raise ScenarioError(f"{at(address)}: expected a table, got {table!r}")
    for key, value in table.items():
        if isinstance(value, bool):
            continue
        if isinstance(value, (int, float)):
            if not math.isfinite(value):
                raise ScenarioError(f"{at(f'{address}.{key}')} = {value!r} is not finite")
            continue
        raise ScenarioError(f"{at(f'{address}.{key}')} = {value!r} is not a number or "
                            "boolean")
    return table


def _positive(experiment: dict, key: str, at, default=None, unit: str = "seconds") -> float:
    value = experiment.get(key, default)
    if value is None:
        raise ScenarioError(f"{at(f'experiment.{key}')} is missing")
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value <= 0:
        raise ScenarioError(f"{at(f'experiment.{key}')} = {value!r} must be a positive "
                            f"number of {unit}")
    return float(value)


def _is_multiple(value: float, step: float) -> bool:
    n = round(value / step)
    return n >= 1 and abs(n * step - value) <= MULTIPLE_RTOL * value


def _build(data: dict, where: str, source: str | None, origins: dict) -> Scenario:
    """The checked scenario of a resolved ``data`` read from ``where``; ``origins`` as in
    :attr:`Scenario.origins`, events in file order."""

    def at(address):
        return _at(origins, address, where)

    experiment = data.get("experiment")
    if experiment is None:
        raise ScenarioError(f"{where}: no [experiment] table")
    _check_keys(experiment, EXPERIMENT_KEYS, f"{where}: [experiment]")
    step = _positive(experiment, "step", at)
    stop_time = _positive(experiment, "stop_time", at)
    record_interval = _positive(experiment, "record_interval", at, default=step)
    max_record_mb = _positive(experiment, "max_record_mb", at,
                              default=DEFAULT_MAX_RECORD_MB, unit="megabytes")
    if not _is_multiple(stop_time, step):
        raise ScenarioError(f"{at('experiment.stop_time')} = {stop_time!r} is not a "
                            f"multiple of experiment.step = {step!r}")
    if not _is_multiple(record_interval, step):
        raise ScenarioError(f"{at('experiment.record_interval')} = {record_interval!r} is "
                            f"not a multiple of experiment.step = {step!r}")
    scheme = experiment.get("scheme", "gauss-seidel")
    if scheme not in SCHEMES:
        raise ScenarioError(f"{at('experiment.scheme')} = {scheme!r}; expected one of "
                            f"{SCHEMES}{did_you_mean(scheme, SCHEMES)}")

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
            raise ScenarioError(f"{at(f'components.{name}.fmu')} = {fmu!r} must be a model "
                                "identifier or a path to a .fmu")
        multiple = raw.get("step_multiple", 1)
        at_multiple = at(f"components.{name}.step_multiple")
        if isinstance(multiple, bool) or not isinstance(multiple, int) or multiple < 1:
            raise ScenarioError(f"{at_multiple} = {multiple!r} must be an integer >= 1")
        if round(stop_time / step) % multiple:
            raise ScenarioError(f"{at_multiple} = {multiple}: its step {multiple * step:g} s "
                                f"does not divide stop_time = {stop_time:g} s (its last step "
                                "would end after it)")
        parameters = _check_table(raw.get("parameters", {}), f"components.{name}.parameters",
                                  at)
        start = _check_table(raw.get("start", {}), f"components.{name}.start", at)
        both = sorted(set(parameters) & set(start))
        if both:
            raise ScenarioError(f"{cwhere}: {both} set in both parameters and start")
        components[name] = Component(fmu, multiple, dict(parameters), dict(start))

    def known(component, what):
        if component not in components:
            raise ScenarioError(f"{what}: unknown component {component!r}"
                                f"{did_you_mean(component, components)}; known: "
                                f"{list(components)}")

    raw_connections = data.get("connections", [])
    if not isinstance(raw_connections, list):
        raise ScenarioError(f"{where}: connections must be a list of 'a.x -> b.y' strings")
    connections, fed_by = [], {}
    for text in raw_connections:
        connection = parse_connection(text, f"{where}: connection")
        known(connection.source, f"{where}: connection {text!r}")
        known(connection.target, f"{where}: connection {text!r}")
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
        raise ScenarioError(f"{at('experiment.order')} = {order!r} must be a list of "
                            "component names")
    duplicates = sorted({n for n in order if order.count(n) > 1})
    if duplicates:
        raise ScenarioError(f"{at('experiment.order')} names {duplicates} twice")
    order = [n for n in order if n in components]
    order += [n for n in components if n not in order]

    record = experiment.get("record")
    if record is not None:
        at_record = at("experiment.record")
        if not isinstance(record, list):
            raise ScenarioError(f"{at_record} must be a list of 'component.variable' names")
        for name in record:
            if not isinstance(name, str):
                raise ScenarioError(f"{at_record} entry {name!r} is not a "
                                    "'component.variable' string")
            component, _ = _endpoint(name, at_record)
            known(component, f"{at_record} {name!r}")
        if len(set(record)) != len(record):
            raise ScenarioError(f"{at_record} names a signal twice")

    raw_events = data.get("events", [])
    if not isinstance(raw_events, list):
        raise ScenarioError(f"{where}: events must be an array of [[events]] tables")
    # The stop time set elsewhere than the events is named beside them.
    stop_origin = (f" (stop_time from {origins['experiment.stop_time']})"
                   if "experiment.stop_time" in origins else "")
    events = []
    for i, raw in enumerate(raw_events):
        ewhere = f"{where}: events[{i}]"
        _check_keys(raw, EVENT_KEYS, ewhere)
        time = raw.get("time")
        if isinstance(time, bool) or not isinstance(time, (int, float)) \
                or not (0.0 <= time <= stop_time):
            raise ScenarioError(f"{at(f'events[{i}].time')} = {time!r} is outside [0, "
                                f"stop_time = {stop_time!r}]{stop_origin}")
        values = raw.get("set")
        if not values:
            raise ScenarioError(f"{ewhere}: 'set' must be a table of "
                                "\"component.variable\" = value")
        _check_table(values, f"events[{i}].set", at)
        for endpoint in values:
            at_value = at(f"events[{i}].set.{endpoint}")
            component, variable = _endpoint(endpoint, at_value)
            known(component, at_value)
            if (component, variable) in fed_by:
                raise ScenarioError(f"{at_value}: sets {endpoint}, which is connected from "
                                    f"{fed_by[component, variable]} (the connection "
                                    "would overwrite it)")
        events.append(Event(float(time), dict(values)))
    order_of_events = sorted(range(len(events)), key=lambda i: events[i].time)
    events = [events[i] for i in order_of_events]
    origins = _events_renumbered(origins, order_of_events)

    name = experiment.get("name") or (Path(source).stem if source else "scenario")
    description = experiment.get("description", "")
    if not isinstance(name, str) or not isinstance(description, str):
        raise ScenarioError(f"{where}: experiment.name and description must be strings")
    if any(ch in name for ch in "/\\") or name.startswith("."):
        raise ScenarioError(f"{at('experiment.name')} = {name!r} must be usable as a "
                            "folder name")
    actuator, sensor = data.get("actuator"), data.get("sensor")
    implementation, fmi_version = _implementation(data, at)
    return Scenario(name=name, description=description, stop_time=stop_time, step=step,
                    scheme=scheme, order=order, record_interval=record_interval,
                    max_record_mb=max_record_mb,
                    record=None if record is None else list(record),
                    components=components, connections=connections, events=events,
                    actuator=actuator, source=source, implementation=implementation,
                    fmi_version=fmi_version, sensor=sensor, origins=origins)


def _events_renumbered(origins: dict, order: list[int]) -> dict:
    """``origins`` with the events' addresses moved from file order to time order
    (``order[new] = old``)."""
    position = {f"events[{old}]": f"events[{new}]" for new, old in enumerate(order)}
    renumbered = {}
    for address, origin in origins.items():
        head, dot, rest = address.partition(".")
        renumbered[f"{position.get(head, head)}{dot}{rest}"] = origin
    return renumbered


def _implementation(data: dict, at) -> tuple[str, str]:
    implementation = data.get("implementation", "python")
    if implementation not in IMPLEMENTATIONS:
        raise ScenarioError(f"{at('implementation')} = {implementation!r} must be one of "
                            f"{', '.join(IMPLEMENTATIONS)}")
    version = data.get("fmi_version", "2.0")
    # `fmi_version = 3.0` (in a file or a --set) is the float 3.0.
    if isinstance(version, (int, float)) and not isinstance(version, bool):
        version = f"{float(version):.1f}"
    if version not in FMI_VERSIONS:
        raise ScenarioError(f"{at('fmi_version')} = {data.get('fmi_version')!r} must be one "
                            f"of {', '.join(FMI_VERSIONS)}")
    if version == "3.0" and implementation != "native":
        raise ScenarioError(f"{at('fmi_version')} = 3.0 needs implementation = \"native\" "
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
        (a parameter or input start value), ``experiment.<key>``, ``actuator``, ``sensor``,
        ``components.<name>.{fmu,step_multiple}``, or ``events.<i>.time`` /
        ``events.<i>.<component>.<variable>`` (the i-th ``[[events]]``, from 0).

    Returns
    -------
    Scenario
        Its :attr:`~Scenario.origins` name each override as :func:`override_label` does.

    Raises
    ------
    ScenarioError
        Naming the override, file, key, component or variable at fault.
    """
    path = scenario_path(path_or_name)
    data, origins = _read_chain(path)
    component_overrides = []
    for override in overrides:
        key, value = parse_override(override)
        label = override_label(override)
        address = _apply_top_override(data, key, value, label)
        if address is None:
            component_overrides.append((key, value, label))
        else:
            origins[address] = label
    for kind in FRAGMENT_DIRS:
        if data.get(kind) is not None:
            for key, value, label in _merge_fragment(data, kind, str(path), origins):
                origins[_apply_component_override(data, key, value, label)] = label
    for key, value, label in component_overrides:
        origins[_apply_component_override(data, key, value, label)] = label
    return _build(data, str(path), str(path), origins)
