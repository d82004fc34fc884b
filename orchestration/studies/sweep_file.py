"""Sweep files: the parameters of a sweep or Monte Carlo study, and its runs.

A sweep file (TOML, see ``orchestration/sweeps/README.md``) names a base scenario, the
parameters to vary (a cartesian ``[grid]``, a zipped ``[list]``, ``[random]`` draws from
distributions), the metrics to collect, repetitions with a seed parameter varied per
repetition, and the parameter whose values are the figure lines (``group``).
:func:`load_sweep` reads and checks one; :func:`expand_runs` lists its runs. A run's id is
a hash of what defines it (base scenario, fixed and varied overrides, repetition), not of
its position in the file. Nothing here runs anything.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from passive_arm.engine.scenario import did_you_mean

SWEEPS_DIR = Path(__file__).parents[1] / "sweeps"
CSV_NAME = "sweep.csv"
JSON_NAME = "sweep.json"
DEFAULT_RETRIES = 2
# sweep.csv columns that are not parameters or metrics.
RESERVED_COLUMNS = ("run_id", "group", "repetition", "status", "verdict", "error",
                    "wall_time_s")
# Varied like a parameter, it changes the base scenario instead of overriding a variable.
SCENARIO_PARAMETER = "scenario"
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "loguniform": ("low", "high"),
    "choice": ("values",),
}
TOP_LEVEL_KEYS = {"name", "description", "scenario", "set", "metrics", "group", "seed",
                  "retries", "repetitions", "grid", "list", "random", "keep", "max_runs",
                  "timeout_s"}
DEFAULT_MAX_RUNS = 10_000
"""Most runs a sweep may have unless its ``max_runs`` (or ``--max-runs``) says more; the
count is checked before any run is listed."""
DEFAULT_TIMEOUT_S = 600.0
"""Wall-clock limit of one run of a sweep unless its ``timeout_s`` says otherwise: a run
that exceeds it is a failed row (the paper scenario takes about 2 s)."""
# What a sweep may keep of each run folder besides run.json and metrics.json.
KEEPABLE = ("results", "figures")
REPETITION_KEYS = {"count", "parameter", "first"}
RANGE_KEYS = {"start", "stop", "num", "scale"}


class SweepFileError(ValueError):
    """A sweep file (or sweep table) that cannot be run; the message names the bad key."""


@dataclass
class Sweep:
    """A resolved sweep: everything needed to list its runs.

    Attributes
    ----------
    name : str
        Sweep name (file stem unless given).
    scenario : str or None
        Base scenario as written: a name known to ``load_scenario``, or a path ending in
        ``.toml`` relative to ``base_dir``. ``None`` when ``scenario`` is itself a varied
        parameter (each run names its base).
    metrics : tuple of str
        Metric names (dotted for nested windows, e.g. ``after.rms_error``).
    fixed : tuple of str
        Overrides ``"component.variable=value"`` applied to every run.
    grid : dict
        Parameter -> values, combined as a cartesian product.
    zipped : dict
        Parameter -> values, all of one length, taken together row by row.
    random : dict
        Parameter -> distribution table, ``draws`` values each.
    draws : int
        Number of random draws (0 without a ``[random]`` table).
    seed : int
        Seed of the random draws.
    repetitions : int
        Runs per point.
    repetition_parameter : str or None
        Override varied per repetition (``first``, ``first + 1``, ...).
    first_repetition_value : int
        Value of ``repetition_parameter`` in repetition 0.
    group : str or None
        Varied parameter whose values are the lines of the figures and the summary groups.
    retries : int
        Times a task is retried after an exception escaping it or its worker dying.
    description : str
    source : str or None
        The sweep file, when it came from one.
    base_dir : str
        Folder that relative scenario paths are relative to (the sweep file's).
    keep : tuple of str
        What each run's folder (``runs/<run_id>/``) keeps besides ``run.json`` and
        ``metrics.json``: ``"results"`` (results.csv), ``"figures"``.
    max_runs : int
        The sweep is refused with more runs than this.
    timeout_s : float
        Wall-clock limit of one run (s).
    """

    name: str
    scenario: str | None
    metrics: tuple[str, ...]
    fixed: tuple[str, ...] = ()
    grid: dict = field(default_factory=dict)
    zipped: dict = field(default_factory=dict)
    random: dict = field(default_factory=dict)
    draws: int = 0
    seed: int = 0
    repetitions: int = 1
    repetition_parameter: str | None = None
    first_repetition_value: int = 0
    group: str | None = None
    retries: int = DEFAULT_RETRIES
    description: str = ""
    source: str | None = None
    base_dir: str = "."
    keep: tuple[str, ...] = ()
    max_runs: int = DEFAULT_MAX_RUNS
    timeout_s: float = DEFAULT_TIMEOUT_S

    @property
    def run_count(self) -> int:
        """How many runs the sweep lists (before coinciding points are merged), counted
        without listing them."""
        count = self.repetitions * (self.draws if self.random else 1)
        for values in self.grid.values():
            count *= len(values)
        if self.zipped:
            count *= len(next(iter(self.zipped.values())))
        return count

    def base_scenario(self, parameters: dict) -> str:
        """The base scenario of a run, as ``load_scenario`` takes it."""
        base = str(parameters.get(SCENARIO_PARAMETER, self.scenario))
        return str(Path(self.base_dir) / base) if base.endswith(".toml") else base

    @property
    def parameters(self) -> list[str]:
        """Every varied parameter, in file order (grid, list, random, repetition)."""
        names = [*self.grid, *self.zipped, *self.random]
        if self.repetition_parameter is not None:
            names.append(self.repetition_parameter)
        return names


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep.

    Attributes
    ----------
    run_id : str
        Hash of the base scenario, the fixed and varied overrides and the repetition.
    repetition : int
    parameters : dict
        Varied parameter -> value, in :attr:`Sweep.parameters` order.
    group : str
        Value of the group parameter (``"all"`` without one).
    """

    run_id: str
    repetition: int
    parameters: dict
    group: str

    def overrides(self, sweep: Sweep) -> list:
        """The fixed overrides (strings), then this run's ``(key, value)`` pairs (the base
        scenario left out)."""
        return [*sweep.fixed, *((k, v) for k, v in self.parameters.items()
                                if k != SCENARIO_PARAMETER)]


# --------------------------------------------------------------------------- sweep files

def load_sweep(path_or_name: str | Path, max_runs: int | None = None) -> Sweep:
    """Read and validate a sweep file.

    Parameters
    ----------
    path_or_name : str or Path
        A TOML file, or the stem of one in ``orchestration/sweeps/``.
    max_runs : int, optional
        Most runs allowed (default: the file's ``max_runs``, else
        :data:`DEFAULT_MAX_RUNS`).

    Raises
    ------
    SweepFileError
        On a missing file, a TOML syntax error or an invalid key; the message names the
        file and the key.
    """
    path = Path(path_or_name)
    if not path.is_file() and (SWEEPS_DIR / f"{path_or_name}.toml").is_file():
        path = SWEEPS_DIR / f"{path_or_name}.toml"
    if not path.is_file():
        known = sorted(p.stem for p in SWEEPS_DIR.glob("*.toml"))
        raise SweepFileError(f"sweep file {str(path_or_name)!r} not found"
                             f"{did_you_mean(path.stem, known)} (shipped sweeps: {known})")
    try:
        table = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SweepFileError(f"{path}: TOML syntax error: {exc}") from None
    except UnicodeDecodeError as exc:
        raise SweepFileError(f"{path}: not a TOML file (not UTF-8 text: byte "
                             f"{exc.object[exc.start]:#04x} at offset {exc.start})") from None
    try:
        return sweep_from_table(table, name=path.stem, base_dir=path.parent,
                                source=str(path.resolve()), max_runs=max_runs)
    except SweepFileError as exc:
        raise SweepFileError(f"{path}: {exc}") from None


def sweep_from_table(table: dict, name: str = "sweep", base_dir: Path | None = None,
                     source: str | None = None, max_runs: int | None = None) -> Sweep:
    """Validate a parsed sweep table (the content of a sweep file) into a :class:`Sweep`.

    A ``scenario`` ending in ``.toml`` is a path, relative to ``base_dir``; anything else is
    a scenario name. ``scenario`` may also be varied like a parameter (e.g. one base per
    controller), and is then not required at the top.
    """
    unknown = sorted(set(table) - TOP_LEVEL_KEYS)
    if unknown:
        raise SweepFileError(f"unknown key(s) {unknown}"
                             f"{did_you_mean(unknown[0], TOP_LEVEL_KEYS)}; allowed: "
                             f"{sorted(TOP_LEVEL_KEYS)}")
    scenario = table.get("scenario")
    metrics = _string_list(table, "metrics", required=True)
    if not metrics:
        raise SweepFileError("'metrics' is empty; name at least one metric")
    fixed = _string_list(table, "set")
    for item in fixed:
        if "=" not in item or not item.split("=", 1)[0].strip():
            raise SweepFileError(f"'set' entry {item!r} is not 'component.variable=value'")
    if max_runs is None:
        max_runs = _integer(table, "max_runs", DEFAULT_MAX_RUNS, minimum=1)
    timeout_s = table.get("timeout_s", DEFAULT_TIMEOUT_S)
    if isinstance(timeout_s, bool) or not isinstance(timeout_s, (int, float)) \
            or not (0 < timeout_s < math.inf):
        raise SweepFileError(f"'timeout_s' must be a positive number of seconds, got "
                             f"{timeout_s!r}")
    grid = {k: _values(f"grid.{k}", v, max_runs)
            for k, v in _flatten(_table(table, "grid"), leaf=_is_range).items()}
    zipped = {k: _values(f"list.{k}", v, max_runs)
              for k, v in _flatten(_table(table, "list")).items()}
    lengths = {k: len(v) for k, v in zipped.items()}
    if len(set(lengths.values())) > 1:
        raise SweepFileError(f"[list] parameters must have equal lengths, got {lengths}")
    random_table = dict(_table(table, "random"))
    draws = random_table.pop("draws", None)
    random = {k: _distribution(f"random.{k}", v)
              for k, v in _flatten(random_table, leaf=_is_distribution).items()}
    if random:
        if not isinstance(draws, int) or isinstance(draws, bool) or draws < 1:
            raise SweepFileError(f"'random.draws' must be a positive integer, got {draws!r}")
    elif draws is not None:
        raise SweepFileError("'random.draws' given but [random] names no parameter")
    seed = _integer(table, "seed", 0)
    retries = _integer(table, "retries", DEFAULT_RETRIES, minimum=0)
    repetitions, repetition_parameter, first = _repetitions(table.get("repetitions"))
    names = [*grid, *zipped, *random]
    if scenario is None and SCENARIO_PARAMETER not in names:
        raise SweepFileError("missing required key 'scenario' (the base scenario: a name "
                             "or a .toml path), and 'scenario' is not a varied parameter")
    if scenario is not None and not isinstance(scenario, str):
        raise SweepFileError(f"'scenario' must be a string, got {scenario!r}")
    if scenario is not None and SCENARIO_PARAMETER in names:
        raise SweepFileError("'scenario' is both given at the top and varied")
    if repetition_parameter is not None:
        names.append(repetition_parameter)
    for key in names:
        if names.count(key) > 1:
            raise SweepFileError(f"parameter {key!r} is varied in more than one place")
        if key in RESERVED_COLUMNS:
            raise SweepFileError(f"parameter {key!r} clashes with a sweep.csv column")
        if key in metrics:
            raise SweepFileError(f"{key!r} is both a parameter and a metric")
    keep = _string_list(table, "keep")
    unknown_keep = sorted(set(keep) - set(KEEPABLE))
    if unknown_keep:
        raise SweepFileError(f"'keep' = {unknown_keep} is unknown; each run keeps run.json "
                             f"and metrics.json, and may keep {list(KEEPABLE)}")
    group = table.get("group")
    if group is not None and group not in names:
        raise SweepFileError(f"'group' = {group!r} is not a varied parameter"
                             f"{did_you_mean(group, names)}; varied: {names}")
    sweep = Sweep(name=str(table.get("name", name)), scenario=scenario,
                  metrics=tuple(metrics), fixed=tuple(fixed), grid=grid, zipped=zipped,
                  random=random, draws=draws or 0, seed=seed, repetitions=repetitions,
                  repetition_parameter=repetition_parameter, first_repetition_value=first,
                  group=group, retries=retries,
                  description=str(table.get("description", "")), source=source,
                  base_dir=str(Path(base_dir or ".").resolve()),
                  keep=tuple(dict.fromkeys(keep)), max_runs=max_runs,
                  timeout_s=float(timeout_s))
    if sweep.run_count > max_runs:
        raise SweepFileError(f"the sweep has {sweep.run_count} runs, more than max_runs = "
                             f"{max_runs}; vary fewer values, or raise max_runs (the sweep "
                             "file's key, or --max-runs)")
    return sweep


def _string_list(table, key, required=False):
    if key not in table:
        if required:
            raise SweepFileError(f"missing required key {key!r}")
        return []
    value = table[key]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise SweepFileError(f"{key!r} must be a list of strings, got {value!r}")
    return value


def _table(table, key):
    value = table.get(key, {})
    if not isinstance(value, dict):
        raise SweepFileError(f"{key!r} must be a table ([{key}]), got {value!r}")
    return value


def _integer(table, key, default, minimum=None):
    value = table.get(key, default)
    if not isinstance(value, int) or isinstance(value, bool) or (
            minimum is not None and value < minimum):
        bound = f" >= {minimum}" if minimum is not None else ""
        raise SweepFileError(f"{key!r} must be an integer{bound}, got {value!r}")
    return value


def _is_range(value) -> bool:
    return isinstance(value, dict) and "start" in value


def _is_distribution(value) -> bool:
    return isinstance(value, dict) and "distribution" in value


def _flatten(table: dict, prefix: str = "", leaf=lambda value: False) -> dict:
    """Nested tables to dotted keys, so ``controller.gamma = [...]`` and the quoted
    ``"controller.gamma" = [...]`` mean the same parameter."""
    flat = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and not leaf(value):
            flat.update(_flatten(value, f"{name}.", leaf))
        else:
            flat[name] = value
    return flat


def _scalar_ok(value) -> bool:
    if isinstance(value, float):
        return True  # NaN is allowed on purpose: it is the scenario's to reject, per run.
    return isinstance(value, (int, str, bool))


def _values(key: str, value, max_runs: int = DEFAULT_MAX_RUNS) -> tuple:
    if _is_range(value):
        unknown = sorted(set(value) - RANGE_KEYS)
        if unknown:
            raise SweepFileError(f"{key!r}: unknown range key(s) {unknown}; allowed: "
                                 f"{sorted(RANGE_KEYS)}")
        try:
            start, stop, num = float(value["start"]), float(value["stop"]), int(value["num"])
        except (KeyError, TypeError, ValueError):
            raise SweepFileError(f"{key!r}: a range needs numeric 'start', 'stop' and an "
                                 f"integer 'num', got {value!r}") from None
        scale = value.get("scale", "linear")
        if num < 1:
            raise SweepFileError(f"{key!r}: 'num' must be >= 1, got {num}")
        if num > max_runs:
            raise SweepFileError(f"{key!r}: a range of {num} points is more than the "
                                 f"sweep's max_runs = {max_runs} runs")
        if scale == "linear":
            return tuple(float(v) for v in np.linspace(start, stop, num))
        if scale == "log":
            if start <= 0 or stop <= 0:
                raise SweepFileError(f"{key!r}: a log range needs start, stop > 0, got "
                                     f"{start}, {stop}")
            return tuple(float(v) for v in np.geomspace(start, stop, num))
        raise SweepFileError(f"{key!r}: 'scale' must be 'linear' or 'log', got {scale!r}")
    if not isinstance(value, list) or not value:
        raise SweepFileError(f"{key!r} must be a non-empty list of values or a range table "
                             f"{{start, stop, num}}, got {value!r}")
    bad = [v for v in value if not _scalar_ok(v)]
    if bad:
        raise SweepFileError(f"{key!r}: values must be numbers, strings or booleans, got "
                             f"{bad[0]!r}")
    return tuple(value)


def _distribution(key: str, spec) -> dict:
    if not _is_distribution(spec):
        raise SweepFileError(f"{key!r} must be a table with a 'distribution' key "
                             f"({sorted(DISTRIBUTIONS)}), got {spec!r}")
    kind = spec["distribution"]
    if kind not in DISTRIBUTIONS:
        raise SweepFileError(f"{key}.distribution = {kind!r} is unknown"
                             f"{did_you_mean(kind, DISTRIBUTIONS)}; known: "
                             f"{sorted(DISTRIBUTIONS)}")
    needed = set(DISTRIBUTIONS[kind])
    given = set(spec) - {"distribution"}
    if given != needed:
        raise SweepFileError(f"{key!r}: a {kind} distribution takes exactly "
                             f"{sorted(needed)}, got {sorted(given)}")
    if kind == "choice":
        _values(f"{key}.values", spec["values"])
        return dict(spec)
    a, b = DISTRIBUTIONS[kind]
    for p in (a, b):
        v = spec[p]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise SweepFileError(f"{key}.{p} must be a finite number, got {v!r}")
    if kind == "normal" and not spec["std"] > 0:
        raise SweepFileError(f"{key}.std must be > 0, got {spec['std']!r}")
    if kind in ("uniform", "loguniform") and not spec["high"] > spec["low"]:
        raise SweepFileError(f"{key}: high ({spec['high']!r}) must be > low "
                             f"({spec['low']!r})")
    if kind == "loguniform" and not spec["low"] > 0:
        raise SweepFileError(f"{key}.low must be > 0 for a loguniform, got {spec['low']!r}")
    return dict(spec)


def _repetitions(value) -> tuple[int, str | None, int]:
    if value is None:
        return 1, None, 0
    if not isinstance(value, dict):
        raise SweepFileError(f"'repetitions' must be a table ([repetitions]), got {value!r}")
    unknown = sorted(set(value) - REPETITION_KEYS)
    if unknown:
        raise SweepFileError(f"unknown key(s) repetitions.{unknown}; allowed: "
                             f"{sorted(REPETITION_KEYS)}")
    count = _integer(value, "count", 1, minimum=1)
    parameter = value.get("parameter")
    if parameter is not None and not isinstance(parameter, str):
        raise SweepFileError(f"'repetitions.parameter' must be a string, got {parameter!r}")
    if count > 1 and parameter is None:
        raise SweepFileError("'repetitions.parameter' is required when repetitions.count > 1 "
                             "(a deterministic run repeated with the same seed repeats its "
                             "result)")
    first = _integer(value, "first", 0)
    return count, parameter, first


# --------------------------------------------------------------------------- runs

def format_value(value) -> str:
    """A parameter value as written in an override and in ``sweep.csv``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def run_id(sweep: Sweep, parameters: dict, repetition: int) -> str:
    """Deterministic id of a run: a hash of what defines it, independent of file order."""
    key = json.dumps({"scenario": sweep.scenario, "set": list(sweep.fixed),
                      "parameters": {k: format_value(v) for k, v in parameters.items()},
                      "repetition": repetition}, sort_keys=True)
    return hashlib.sha256(key.encode()).hexdigest()[:16]


def _draw(spec: dict, rng: np.random.Generator, n: int) -> list:
    kind = spec["distribution"]
    if kind == "uniform":
        return [float(v) for v in rng.uniform(spec["low"], spec["high"], n)]
    if kind == "normal":
        return [float(v) for v in rng.normal(spec["mean"], spec["std"], n)]
    if kind == "loguniform":
        return [float(v) for v in np.exp(rng.uniform(math.log(spec["low"]),
                                                     math.log(spec["high"]), n))]
    values = spec["values"]
    return [values[int(i)] for i in rng.integers(0, len(values), n)]


def expand_runs(sweep: Sweep) -> list[RunSpec]:
    """Every run of the sweep: grid product x zipped rows x random draws x repetitions.

    Points that coincide (e.g. repeated ``choice`` draws) are run once.
    """
    grid_points = [dict(zip(sweep.grid, combo))
                   for combo in itertools.product(*sweep.grid.values())]
    zipped_points = ([dict(zip(sweep.zipped, row)) for row in zip(*sweep.zipped.values())]
                     if sweep.zipped else [{}])
    rng = np.random.default_rng(sweep.seed)
    drawn = {name: _draw(spec, rng, sweep.draws) for name, spec in sweep.random.items()}
    random_points = ([{name: drawn[name][i] for name in drawn} for i in range(sweep.draws)]
                     if drawn else [{}])
    runs, seen = [], set()
    for g, z, r in itertools.product(grid_points, zipped_points, random_points):
        for repetition in range(sweep.repetitions):
            parameters = {**g, **z, **r}
            if sweep.repetition_parameter is not None:
                parameters[sweep.repetition_parameter] = (sweep.first_repetition_value
                                                          + repetition)
            rid = run_id(sweep, parameters, repetition)
            if rid in seen:
                continue
            seen.add(rid)
            group = (format_value(parameters[sweep.group]) if sweep.group is not None
                     else "all")
            runs.append(RunSpec(rid, repetition, parameters, group))
    return runs


def csv_columns(sweep: Sweep) -> list[str]:
    """Columns of ``sweep.csv``."""
    return ["run_id", "group", "repetition", *sweep.parameters, *sweep.metrics, "status",
            "verdict", "error", "wall_time_s"]


def parse_number(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def group_values(sweep: Sweep, parameter: str) -> list[str]:
    """The values a parameter takes, as CSV text, in the order the sweep file lists them
    (empty for continuous random draws and the repetition parameter)."""
    if parameter in sweep.grid:
        values = sweep.grid[parameter]
    elif parameter in sweep.zipped:
        values = sweep.zipped[parameter]
    elif parameter in sweep.random and sweep.random[parameter]["distribution"] == "choice":
        values = sweep.random[parameter]["values"]
    else:
        return []
    return list(dict.fromkeys(format_value(v) for v in values))


def group_order(sweep: Sweep, groups) -> list[str]:
    declared = group_values(sweep, sweep.group) if sweep.group else []
    return ([g for g in declared if g in groups]
            + sorted(g for g in groups if g not in declared))
