"""Parameter sweeps and Monte Carlo robustness studies, one co-simulation per Dask task.

A sweep file (TOML, see ``orchestration/sweeps/README.md``) names a base scenario, the
parameters to vary (a cartesian ``[grid]``, a zipped ``[list]``, ``[random]`` draws from
distributions), the metrics to collect, repetitions with a seed parameter varied per
repetition, and the parameter whose values are the figure lines (``group``).

:func:`run_sweep` builds the FMUs once, submits every run to a Dask cluster (an embedded
``LocalCluster`` of single-threaded worker processes, or an existing scheduler), and appends
one row per finished run to ``sweep.csv`` as runs complete, so an interrupted sweep loses
nothing and ``resume=True`` runs only what is missing. A run's id is a hash of what defines
it (base scenario, fixed and varied overrides, repetition), not of its position in the file.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
import sys
import time
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

SWEEPS_DIR = Path(__file__).parents[1] / "sweeps"
CSV_NAME = "sweep.csv"
JSON_NAME = "sweep.json"
FIGURES_DIR = "figures"
DEFAULT_RETRIES = 2
# sweep.csv columns that are not parameters or metrics.
RESERVED_COLUMNS = ("run_id", "group", "repetition", "status", "error", "wall_time_s")
# Varied like a parameter, it changes the base scenario instead of overriding a variable.
SCENARIO_PARAMETER = "scenario"
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "loguniform": ("low", "high"),
    "choice": ("values",),
}
TOP_LEVEL_KEYS = {"name", "description", "scenario", "set", "metrics", "group", "seed",
                  "retries", "repetitions", "grid", "list", "random"}
REPETITION_KEYS = {"count", "parameter", "first"}
RANGE_KEYS = {"start", "stop", "num", "scale"}
# Error text goes into one CSV line; long FMU logs are cut to keep the file readable.
MAX_ERROR_CHARS = 2000
VERSION_PACKAGES = ("passive-arm", "numpy", "dask", "distributed", "fmpy", "pythonfmu",
                    "matplotlib", "control", "scipy")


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


@dataclass
class SweepSummary:
    """What a sweep did.

    Attributes
    ----------
    runs : int
        Runs of the sweep with a row in ``sweep.csv`` (resumed ones included).
    failed : int
        Of those, rows with status ``failed``.
    executed : int
        Runs executed by this call (the others were resumed from ``sweep.csv``).
    wall_time_s : float
        Wall time of this call, FMU build and cluster start-up included.
    runs_per_minute : float
        Runs submitted to the cluster per minute of the time from first submission to
        last result (after the workers loaded every FMU once, see
        :func:`passive_arm.studies.sweep_worker.warm_up`), NaN when nothing ran.
    out_dir : Path
    table : str
        The summary table (per group: runs, failures, mean/min/max of each metric).
    """

    runs: int
    failed: int
    executed: int
    wall_time_s: float
    runs_per_minute: float
    out_dir: Path
    table: str


# --------------------------------------------------------------------------- sweep files

def load_sweep(path_or_name: str | Path) -> Sweep:
    """Read and validate a sweep file.

    Parameters
    ----------
    path_or_name : str or Path
        A TOML file, or the stem of one in ``orchestration/sweeps/``.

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
        raise SweepFileError(f"sweep file {str(path_or_name)!r} not found (shipped sweeps: "
                             f"{known})")
    try:
        table = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise SweepFileError(f"{path}: TOML syntax error: {exc}") from None
    try:
        return sweep_from_table(table, name=path.stem, base_dir=path.parent,
                                source=str(path.resolve()))
    except SweepFileError as exc:
        raise SweepFileError(f"{path}: {exc}") from None


def sweep_from_table(table: dict, name: str = "sweep", base_dir: Path | None = None,
                     source: str | None = None) -> Sweep:
    """Validate a parsed sweep table (the content of a sweep file) into a :class:`Sweep`.

    A ``scenario`` ending in ``.toml`` is a path, relative to ``base_dir``; anything else is
    a scenario name. ``scenario`` may also be varied like a parameter (e.g. one base per
    controller), and is then not required at the top.
    """
    unknown = sorted(set(table) - TOP_LEVEL_KEYS)
    if unknown:
        raise SweepFileError(f"unknown key(s) {unknown}; allowed: {sorted(TOP_LEVEL_KEYS)}")
    scenario = table.get("scenario")
    metrics = _string_list(table, "metrics", required=True)
    if not metrics:
        raise SweepFileError("'metrics' is empty; name at least one metric")
    fixed = _string_list(table, "set")
    for item in fixed:
        if "=" not in item or not item.split("=", 1)[0].strip():
            raise SweepFileError(f"'set' entry {item!r} is not 'component.variable=value'")
    grid = {k: _values(f"grid.{k}", v) for k, v in _flatten(_table(table, "grid"),
                                                          leaf=_is_range).items()}
    zipped = {k: _values(f"list.{k}", v) for k, v in _flatten(_table(table, "list")).items()}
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
    group = table.get("group")
    if group is not None and group not in names:
        raise SweepFileError(f"'group' = {group!r} is not a varied parameter; varied: {names}")
    return Sweep(name=str(table.get("name", name)), scenario=scenario,
                 metrics=tuple(metrics), fixed=tuple(fixed), grid=grid, zipped=zipped,
                 random=random, draws=draws or 0, seed=seed, repetitions=repetitions,
                 repetition_parameter=repetition_parameter, first_repetition_value=first,
                 group=group, retries=retries, description=str(table.get("description", "")),
                 source=source, base_dir=str(Path(base_dir or ".").resolve()))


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


def _values(key: str, value) -> tuple:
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
        raise SweepFileError(f"{key}.distribution = {kind!r} is unknown; known: "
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


def _one_line(text: str) -> str:
    text = " | ".join(line.strip() for line in str(text).splitlines() if line.strip())
    return text if len(text) <= MAX_ERROR_CHARS else text[:MAX_ERROR_CHARS - 3] + "..."


# --------------------------------------------------------------------------- results file

def csv_columns(sweep: Sweep) -> list[str]:
    """Columns of ``sweep.csv``."""
    return ["run_id", "group", "repetition", *sweep.parameters, *sweep.metrics, "status",
            "error", "wall_time_s"]


def _row(sweep: Sweep, spec: RunSpec, outcome: dict) -> dict:
    row = {"run_id": spec.run_id, "group": spec.group, "repetition": spec.repetition}
    row.update({k: format_value(v) for k, v in spec.parameters.items()})
    for metric in sweep.metrics:
        row[metric] = _metric_text(outcome["metrics"].get(metric))
    row["status"] = outcome["status"]
    row["error"] = _one_line(outcome["error"])
    row["wall_time_s"] = f"{outcome['wall_time_s']:.6f}"
    return row


def _metric_text(value) -> str:
    if value is None:
        return ""
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        return repr(float(value))
    return str(value)


def _open_results(path: Path, columns: list[str], resume: bool):
    """Open ``sweep.csv`` for appending; the run ids already in it (when resuming)."""
    if path.exists() and not resume:
        raise FileExistsError(f"{path} exists; pass resume=True (--resume) to complete it, "
                              "or choose another output folder")
    done = set()
    data = path.read_bytes() if path.exists() else b""
    if not data.endswith(b"\n"):
        # Killed while writing a row: drop the partial row, keep the whole ones.
        data = data[:data.rfind(b"\n") + 1]
        path.write_bytes(data)
    if data:
        reader = csv.DictReader(io.StringIO(data.decode()))
        if reader.fieldnames != columns:
            raise ValueError(f"{path} has columns {reader.fieldnames}, this sweep writes "
                             f"{columns}; choose another output folder")
        done = {row["run_id"] for row in reader}
    handle = path.open("a", newline="")
    writer = csv.DictWriter(handle, fieldnames=columns, lineterminator="\n")
    if not data:
        writer.writeheader()
        handle.flush()
    return handle, writer, done


def read_rows(sweep_csv: str | Path) -> list[dict]:
    """The rows of a ``sweep.csv``, as strings."""
    with Path(sweep_csv).open(newline="") as handle:
        return list(csv.DictReader(handle))


def parse_number(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def best_point(sweep_csv: str | Path, metric: str, minimise: bool = True) -> dict:
    """The point of a sweep with the best mean ``metric`` over its repetitions.

    Parameters
    ----------
    sweep_csv : str or Path
        A ``sweep.csv`` written by :func:`run_sweep` (its ``sweep.json`` beside it says
        which columns are parameters).
    metric : str
        A metric of the sweep.
    minimise : bool
        Best is smallest (default) or largest.

    Returns
    -------
    dict
        ``parameters`` (the point's varied values as written in the CSV, the repetition
        parameter left out), ``metric``, ``value`` (mean over the point's ok runs with a
        finite value), ``runs`` (how many were averaged) and ``run_ids``.

    Raises
    ------
    ValueError
        If ``metric`` is not a metric of the sweep, or no run has a finite value of it.
    """
    path = Path(sweep_csv)
    resolved = json.loads(path.with_name(JSON_NAME).read_text())["sweep"]
    if metric not in resolved["metrics"]:
        raise ValueError(f"metric {metric!r} is not a metric of {path}; metrics: "
                         f"{resolved['metrics']}")
    names = [p for p in resolved["parameters"] if p != resolved["repetition_parameter"]]
    points: dict[tuple, list] = {}
    for row in read_rows(path):
        value = parse_number(row[metric])
        if row["status"] == "ok" and math.isfinite(value):
            key = tuple((name, row[name]) for name in names)
            points.setdefault(key, []).append((value, row["run_id"]))
    if not points:
        raise ValueError(f"no ok run in {path} has a finite {metric!r}")
    means = {key: sum(v for v, _ in runs) / len(runs) for key, runs in points.items()}
    best = (min if minimise else max)(means, key=means.get)
    return {"parameters": dict(best), "metric": metric, "value": means[best],
            "runs": len(points[best]), "run_ids": [rid for _, rid in points[best]]}


# --------------------------------------------------------------------------- summary

def summarise(sweep: Sweep, rows: list[dict]) -> dict:
    """Per group: ``runs``, ``failed`` and, per metric, ``n``/``mean``/``min``/``max`` over
    the ok runs with a finite value (``None`` when there is none)."""
    groups: dict[str, list[dict]] = {}
    for row in rows:
        groups.setdefault(row["group"], []).append(row)
    summary = {}
    for name in group_order(sweep, groups):
        members = groups[name]
        stats = {}
        for metric in sweep.metrics:
            values = [v for v in (parse_number(r[metric]) for r in members if r["status"] == "ok")
                      if math.isfinite(v)]
            stats[metric] = ({"n": len(values), "mean": sum(values) / len(values),
                              "min": min(values), "max": max(values)} if values
                             else {"n": 0, "mean": None, "min": None, "max": None})
        summary[name] = {"runs": len(members),
                         "failed": sum(r["status"] != "ok" for r in members),
                         "metrics": stats}
    return summary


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


def format_summary(sweep: Sweep, summary: dict) -> str:
    """The summary as a text table, one line per group and metric."""
    title = sweep.group or "group"
    header = (f"{title:<24} {'runs':>5} {'failed':>6}  {'metric':<32} {'n':>4} "
              f"{'mean':>11} {'min':>11} {'max':>11}")
    lines = [header, "-" * len(header)]

    def number(v):
        return f"{'-':>11}" if v is None else f"{v:>11.4g}"

    for name, entry in summary.items():
        for i, metric in enumerate(sweep.metrics):
            s = entry["metrics"][metric]
            lead = (f"{name:<24} {entry['runs']:>5} {entry['failed']:>6}" if i == 0
                    else " " * 37)
            lines.append(f"{lead}  {metric:<32} {s['n']:>4} {number(s['mean'])} "
                         f"{number(s['min'])} {number(s['max'])}")
    return "\n".join(lines)


# --------------------------------------------------------------------------- running

class ProgressLine:
    """Runs done / failed, throughput and ETA on one stderr line (a new line per update
    when stderr is not a terminal, at most about twenty of them)."""

    def __init__(self, name: str, total: int, resumed: int, enabled: bool, stream=None):
        self.name, self.total, self.resumed, self.enabled = name, total, resumed, enabled
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = time.perf_counter()
        self.every = 1 if self.tty else max(1, total // 20)

    def update(self, done: int, failed: int) -> None:
        if not self.enabled or (done % self.every and done != self.total):
            return
        elapsed = time.perf_counter() - self.start
        rate = done / elapsed * 60.0 if elapsed > 0 else 0.0
        eta = (self.total - done) * elapsed / done if done else math.nan
        eta_text = (time.strftime("%H:%M:%S", time.gmtime(eta)) if math.isfinite(eta)
                    else "--:--:--")
        resumed = f" (+{self.resumed} resumed)" if self.resumed else ""
        text = (f"sweep {self.name}: {done}/{self.total} runs{resumed}, {failed} failed, "
                f"{rate:.1f} runs/min, ETA {eta_text}")
        self.stream.write(f"\r{text}" if self.tty else f"{text}\n")
        if self.tty and done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def _client(workers: int, scheduler: str | None, retries: int):
    """A Dask client on ``scheduler``, or on an embedded LocalCluster of ``workers``
    single-threaded processes (Python FMUs hold the GIL, so threads would not overlap)."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        return Client(scheduler), None
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers = {workers!r} must be a positive integer")
    # A task whose worker dies is retried on another worker `retries` times, then fails.
    # One task at a time per worker (no prefetch: runs are long) also keeps a crashing run
    # from taking queued innocent runs down with its worker.
    with dask.config.set({"distributed.scheduler.allowed-failures": retries,
                          "distributed.scheduler.worker-saturation": 1.0}):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
    return Client(cluster), cluster


def _failed_outcome(spec: RunSpec, error: str) -> dict:
    return {"run_id": spec.run_id, "status": "failed", "error": error, "metrics": {},
            "wall_time_s": math.nan}


def _resolve(sweep: Sweep, spec: RunSpec):
    from passive_arm.engine.scenario import load_scenario

    return load_scenario(sweep.base_scenario(spec.parameters), spec.overrides(sweep))


def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    found = {"python": sys.version.split()[0]}
    for name in VERSION_PACKAGES:
        try:
            found[name] = version(name)
        except PackageNotFoundError:
            found[name] = None
    return found


def _write_json(path: Path, content: dict) -> None:
    partial = path.with_name(f".{path.name}.partial")
    partial.write_text(json.dumps(content, indent=1, default=str))
    partial.replace(path)


def resolved_sweep(sweep: Sweep) -> dict:
    """The sweep as a JSON-ready dict, with its list of varied parameters."""
    return {**asdict(sweep), "parameters": sweep.parameters}


def run_sweep(sweep: Sweep | str | Path, out_dir: str | Path, workers: int = 2,
              scheduler: str | None = None, resume: bool = False, progress: bool = False,
              fmu_dir: str | Path | None = None, task=None) -> SweepSummary:
    """Run a sweep on Dask and write ``sweep.csv``, ``sweep.json`` and figures.

    Parameters
    ----------
    sweep : Sweep, str or Path
        A sweep, or a sweep file / shipped sweep name for :func:`load_sweep`.
    out_dir : str or Path
        Output folder.
    workers : int
        Worker processes of the embedded LocalCluster (ignored with ``scheduler``).
    scheduler : str, optional
        Address of an existing Dask scheduler; the FMUs are then sent to the workers as
        bytes (a :class:`FmuBundle` worker plugin), since they may not see this machine's
        files.
    resume : bool
        Complete an existing ``sweep.csv`` in ``out_dir``: runs whose id is in it are
        skipped. Without it an existing ``sweep.csv`` is an error.
    progress : bool
        Show the progress line on stderr.
    fmu_dir : str or Path, optional
        Where the FMUs are built (once, skipped when up to date); default
        ``out_dir/fmus``.
    task : callable, optional
        The function each Dask task runs, ``task(RunRequest, FmuFolder) -> outcome dict``;
        default :func:`passive_arm.studies.sweep_worker.execute_run`. Must be importable on the
        workers.

    Returns
    -------
    SweepSummary
    """
    from distributed import as_completed

    from passive_arm.fmus.build import build_all
    from passive_arm.studies.sweep_worker import (FmuBundle, FmuFolder, RunRequest, execute_run,
                                            warm_up)

    started = time.perf_counter()
    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    task = task or execute_run
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = expand_runs(sweep)
    csv_path, json_path = out_dir / CSV_NAME, out_dir / JSON_NAME
    fmu_dir = Path(fmu_dir) if fmu_dir is not None else out_dir / "fmus"
    fmu_paths = build_all(fmu_dir)
    handle, writer, done = _open_results(csv_path, csv_columns(sweep), resume)
    pending = [spec for spec in runs if spec.run_id not in done]
    record = {"sweep": resolved_sweep(sweep), "runs": len(runs), "status": "running",
              "versions": _versions(), "workers": None if scheduler else workers,
              "scheduler": scheduler,
              "fmus": {name: hashlib.sha256(Path(p).read_bytes()).hexdigest()
                       for name, p in fmu_paths.items()}}
    _write_json(json_path, record)
    line = ProgressLine(sweep.name, len(pending), len(runs) - len(pending), progress)
    executed = failed = 0
    compute_s, warm_up_s = 0.0, None

    def write(spec: RunSpec, outcome: dict) -> None:
        nonlocal executed, failed
        writer.writerow(_row(sweep, spec, outcome))
        handle.flush()
        executed += 1
        failed += outcome["status"] != "ok"
        line.update(executed, failed)

    with handle:
        requests = []
        for spec in pending:
            try:
                requests.append((spec, RunRequest(spec.run_id, _resolve(sweep, spec),
                                                  sweep.metrics)))
            except ValueError as exc:  # a bad override value is this run's failure
                write(spec, _failed_outcome(spec, f"{type(exc).__name__}: {exc}"))
        if requests:
            client, cluster = _client(workers, scheduler, sweep.retries)
            try:
                if scheduler is None:
                    fmu_source = FmuFolder(path=str(fmu_dir.resolve()))
                else:
                    bundle = FmuBundle.from_dir(fmu_dir)
                    client.register_plugin(bundle, name=bundle.name)
                    fmu_source = FmuFolder(digest=bundle.digest)
                try:
                    warm_up_s = max(client.run(warm_up, fmu_source).values())
                except Exception as exc:  # noqa: BLE001 - the runs will report it
                    warm_up_s = f"failed: {type(exc).__name__}: {exc}"
                submitted = line.start = time.perf_counter()
                futures = {client.submit(task, request, fmu_source, pure=False,
                                         retries=sweep.retries): spec
                           for spec, request in requests}
                # Runs are written as they finish, whatever the order they were submitted in.
                for future in as_completed(futures):
                    spec = futures.pop(future)
                    try:
                        outcome = future.result()
                    except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker
                        outcome = _failed_outcome(spec, f"{type(exc).__name__}: {exc}")
                    write(spec, outcome)
                    future.release()
                compute_s = time.perf_counter() - submitted
                if scheduler is not None:
                    client.unregister_worker_plugin(bundle.name)
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    ids = {spec.run_id for spec in runs}
    rows = list({row["run_id"]: row for row in read_rows(csv_path)
                 if row["run_id"] in ids}.values())
    summary = summarise(sweep, rows)
    from passive_arm.reporting.sweep_plots import plot_sweep

    figures = plot_sweep(sweep, rows, out_dir / FIGURES_DIR)
    wall_s = time.perf_counter() - started
    rate = len(requests) / compute_s * 60.0 if compute_s > 0 else math.nan
    n_failed = sum(row["status"] != "ok" for row in rows)
    record.update({"status": "complete" if len(rows) == len(runs) else "incomplete",
                   "executed": executed, "resumed": len(runs) - len(pending),
                   "failed": n_failed, "wall_time_s": wall_s, "worker_warm_up_s": warm_up_s,
                   "compute_time_s": compute_s,
                   "runs_per_minute": rate, "summary": summary,
                   "figures": [str(p.relative_to(out_dir)) for p in figures]})
    _write_json(json_path, record)
    return SweepSummary(runs=len(rows), failed=n_failed, executed=executed,
                        wall_time_s=wall_s, runs_per_minute=rate, out_dir=out_dir,
                        table=format_summary(sweep, summary))


# --------------------------------------------------------------------------- command line

def add_parser(subparsers) -> None:
    """Register ``passive-arm sweep`` on an argparse subparsers object."""
    from passive_arm.cli import DEFAULT_FMU_DIR, DEFAULT_OUT

    parser = subparsers.add_parser(
        "sweep", help="run a parameter sweep / Monte Carlo study on Dask",
        description="Run every co-simulation of a sweep file as a Dask task; write "
                    "sweep.csv (a row per run, as runs finish), sweep.json and figures.")
    parser.add_argument("sweep_file", help="sweep TOML file, or the name of a shipped sweep")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                       help="worker processes of the embedded local cluster "
                            "(default: one per core)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="submit to an existing Dask scheduler instead")
    parser.add_argument("--out", type=Path, default=None,
                        help=f"output folder (default {DEFAULT_OUT}/sweeps/<sweep name>)")
    parser.add_argument("--fmu-dir", type=Path, default=DEFAULT_FMU_DIR,
                        help=f"FMU build folder, built once if stale (default "
                             f"{DEFAULT_FMU_DIR})")
    parser.add_argument("--resume", action="store_true",
                        help="complete an existing sweep.csv, skipping its runs")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    parser.set_defaults(func=command)


def command(args) -> int:
    """``passive-arm sweep``: run it, print the summary table; 1 if every run failed."""
    from passive_arm.cli import DEFAULT_OUT, EXIT_FAILED_RUN

    sweep = load_sweep(args.sweep_file)
    out_dir = args.out if args.out is not None else DEFAULT_OUT / "sweeps" / sweep.name
    summary = run_sweep(sweep, out_dir, workers=args.workers, scheduler=args.scheduler,
                        resume=args.resume, progress=not args.quiet, fmu_dir=args.fmu_dir)
    print(summary.table)
    print(f"{summary.runs} runs ({summary.executed} executed, {summary.failed} failed) in "
          f"{summary.wall_time_s:.1f} s, {summary.runs_per_minute:.1f} runs/min; results in "
          f"{out_dir}")
    if summary.runs and summary.failed == summary.runs:
        first = next(row["error"] for row in read_rows(out_dir / CSV_NAME))
        print(f"error: all {summary.runs} runs failed; first error: {first}",
              file=sys.stderr)
        return EXIT_FAILED_RUN
    return 0
