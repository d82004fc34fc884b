"""Parameter sweeps and Monte Carlo robustness studies, one co-simulation per Dask task.

:func:`run_sweep` builds the FMUs once, submits every run of a sweep
(:mod:`passive_arm.studies.sweep_file`) to a Dask cluster (an embedded ``LocalCluster`` of
single-threaded worker processes, or an existing scheduler), and appends one row per
finished run to ``sweep.csv`` as runs complete, so an interrupted sweep loses nothing and
``resume=True`` runs only what is missing.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import os
import re
import shutil
import signal
import sys
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from passive_arm.engine.progress import ProgressLine
from passive_arm.studies.sweep_file import (CSV_NAME, JSON_NAME, SCENARIO_PARAMETER,
                                            RunSpec, Sweep, SweepFileError, expand_runs, csv_columns,
                                            format_value, group_order, group_values,
                                            load_sweep, parse_number)

FIGURES_DIR = "figures"
RUNS_DIR = "runs"
# Error text goes into one CSV line; long FMU logs are cut to keep the file readable.
MAX_ERROR_CHARS = 2000
VERSION_PACKAGES = ("passive-arm", "numpy", "dask", "distributed", "fmpy", "pythonfmu",
                    "matplotlib", "control", "scipy")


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


def _one_line(text: str) -> str:
    text = " | ".join(line.strip() for line in str(text).splitlines() if line.strip())
    return text if len(text) <= MAX_ERROR_CHARS else text[:MAX_ERROR_CHARS - 3] + "..."


# --------------------------------------------------------------------------- results file

def _row(sweep: Sweep, spec: RunSpec, outcome: dict) -> dict:
    row = {"run_id": spec.run_id, "group": spec.group, "repetition": spec.repetition}
    row.update({k: format_value(v) for k, v in spec.parameters.items()})
    for metric in sweep.metrics:
        row[metric] = _metric_text(outcome["metrics"].get(metric))
    row["status"] = outcome["status"]
    row["verdict"] = outcome.get("verdict", "")
    row["error"] = _one_line(outcome["error"])
    row["wall_time_s"] = f"{outcome['wall_time_s']:.6f}"
    return row


def _metric_text(value) -> str:
    if value is None:
        return ""
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        return repr(float(value))
    return str(value)


class SweepExists(FileExistsError):
    """The output folder holds a ``sweep.csv`` and the sweep is not resumed."""

    def __init__(self, path: Path):
        super().__init__(f"{path} exists; pass resume=True to complete it, or choose another "
                         "output folder")
        self.path = path


def _open_results(path: Path, columns: list[str], resume: bool):
    """Open ``sweep.csv`` for appending; the run ids already in it (when resuming)."""
    if path.exists() and not resume:
        raise SweepExists(path)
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
    """Per group: ``runs``, ``failed``, ``control_lost`` (completed runs whose verdict is
    :data:`~passive_arm.reporting.metrics.VERDICT_CONTROL_LOST`, counted in the statistics)
    and, per metric, ``n``/``mean``/``min``/``max`` over the ok runs with a finite value
    (``None`` when there is none)."""
    from passive_arm.reporting.metrics import VERDICT_CONTROL_LOST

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
                         "control_lost": sum(r.get("verdict") == VERDICT_CONTROL_LOST
                                             for r in members),
                         "metrics": stats}
    return summary


def format_summary(sweep: Sweep, summary: dict, scenario=None) -> str:
    """The summary as a text table, one line per group and metric (``lost``: runs that
    lost control), and the verdict rule under it; a group of an enumerated parameter by
    its meaning (:func:`value_label`, with a resolved ``scenario`` of the sweep)."""
    from passive_arm.reporting.metrics import VERDICT_CONTROL_LOST, VERDICT_RULE

    title = sweep.group or "group"
    header = (f"{title:<24} {'runs':>5} {'failed':>6} {'lost':>5}  {'metric':<32} {'n':>4} "
              f"{'mean':>11} {'min':>11} {'max':>11}")
    lines = [header, "-" * len(header)]

    def number(v):
        return f"{'-':>11}" if v is None else f"{v:>11.4g}"

    for name, entry in summary.items():
        for i, metric in enumerate(sweep.metrics):
            s = entry["metrics"][metric]
            shown = value_label(sweep.group, name, scenario) if sweep.group else name
            lead = (f"{shown:<24} {entry['runs']:>5} {entry['failed']:>6} "
                    f"{entry['control_lost']:>5}" if i == 0 else " " * 43)
            lines.append(f"{lead}  {metric:<32} {s['n']:>4} {number(s['mean'])} "
                         f"{number(s['min'])} {number(s['max'])}")
    lines.append(f"lost: completed runs with the verdict {VERDICT_CONTROL_LOST!r} (verdict "
                 f"rule: {VERDICT_RULE})")
    return "\n".join(lines)


# --------------------------------------------------------------------------- figures

def _file_stem(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "_", name).strip("_")


def plotted_parameters(sweep: Sweep) -> list[str]:
    """Parameters figures are drawn against: every varied one but the group, the
    repetition seed and the [list] parameters after the first (they move in lockstep with
    it); the group itself when nothing else varies."""
    lockstep = list(sweep.zipped)[1:]
    names = [p for p in sweep.parameters
             if p not in (sweep.group, sweep.repetition_parameter, *lockstep)]
    return names or ([sweep.group] if sweep.group else [])


def _categories(sweep: Sweep, parameter: str, rows: list[dict]) -> list[str] | None:
    """Tick labels of a parameter whose values are not all numbers (None if they are)."""
    texts = [row[parameter] for row in rows]
    if all(math.isfinite(parse_number(t)) for t in texts):
        return None
    order = group_values(sweep, parameter)
    return order + sorted(set(texts) - set(order))


EXPERIMENT_LABELS = {"stop_time": "run length", "step": "communication step",
                     "record_interval": "recording interval"}
"""``experiment.<key>`` parameters a figure axis names for people (all in seconds)."""
FRAGMENT_LABELS = {SCENARIO_PARAMETER: "base scenario", "actuator": "actuator model",
                   "sensor": "sensor model"}


def _with_unit(text: str, unit: str) -> str:
    return f"{text} ({unit})" if unit else text


def parameter_label(parameter: str, scenario=None, fmu_files: dict | None = None) -> str:
    """A swept parameter's name for people, from the model description of the FMU it sets
    (description and unit) and the scenario (the time of the event it changes).

    ``plant.m3`` -> "end-effector mass at the tip, without payload, plant.m3 (kg)";
    ``events.0.plant.payload_mass`` -> "payload added to the end-effector mass m3,
    plant.payload_mass from t = 12 s (kg)"; ``experiment.step`` -> "communication step,
    experiment.step (s)". A parameter the metadata does not describe stays as given.

    Parameters
    ----------
    parameter : str
        As a sweep file names it (a ``load_scenario`` override key, or ``scenario``).
    scenario : Scenario, optional
        A resolved scenario of the sweep.
    fmu_files : dict, optional
        Component -> ``.fmu`` path of that scenario.
    """
    from passive_arm.engine.fmi import variable_metadata

    if parameter in FRAGMENT_LABELS:
        return FRAGMENT_LABELS[parameter]
    parts = parameter.split(".")
    if parts[0] == "experiment" and len(parts) == 2 and parts[1] in EXPERIMENT_LABELS:
        return f"{EXPERIMENT_LABELS[parts[1]]}, {parameter} (s)"
    if parts[0] == "events" and len(parts) == 3 and parts[2] == "time":
        return f"time of event {parts[1]}, {parameter} (s)"
    when = ""
    if parts[0] == "events" and len(parts) == 4:
        endpoint = ".".join(parts[2:])
        times = sorted({e.time for e in getattr(scenario, "events", ())
                        if endpoint in e.values})
        when = f" from t = {times[0]:g} s" if len(times) == 1 else f" (event {parts[1]})"
        parts = parts[2:]
    if len(parts) != 2 or parts[0] in ("experiment", "components", "events"):
        return parameter
    unit, description = variable_metadata(fmu_files or {}, ".".join(parts))
    name = ".".join(parts) + when
    return _with_unit(f"{description}, {name}" if description else name, unit)


def value_label(parameter: str, text: str, scenario=None) -> str:
    """A swept value for people: an enumerated parameter's code by its meaning
    (``controller.law`` "2" -> "AFSC (2)", :data:`~passive_arm.reporting.report.CHOICE_NAMES`),
    anything else as written."""
    from passive_arm.reporting.report import CHOICE_NAMES

    component, _, name = parameter.partition(".")
    fmu = getattr(getattr(scenario, "components", {}).get(component), "fmu", None)
    enumeration = CHOICE_NAMES.get(fmu, {}).get(name)
    number = parse_number(text)
    if enumeration is None or not number.is_integer():
        return text
    declared, meanings = enumeration
    code = int(number)
    return f"{meanings[declared.allowed.index(code)]} ({code})" \
        if code in declared.allowed else text


def _first_scenario(sweep: Sweep):
    """The scenario of the first run that loads (None if none does)."""
    for spec in expand_runs(sweep):
        resolved = _resolve(sweep, spec)
        if not isinstance(resolved, ValueError):
            return resolved
    return None


def _axis_labels(sweep: Sweep, parameters: list[str], scenario, fmu_dir: Path | None
                 ) -> dict:
    """:func:`parameter_label` of each parameter, by ``scenario`` and its FMUs in
    ``fmu_dir`` (when they are there)."""
    from passive_arm.engine.system import resolve_fmus

    fmu_files = None
    if scenario is not None and fmu_dir is not None:
        try:
            fmu_files = resolve_fmus(scenario, fmu_dir, build=False)
        except ValueError:
            pass  # a file not there: the bare names are still true
    return {p: parameter_label(p, scenario, fmu_files) for p in parameters}


def write_figures(sweep: Sweep, rows: list[dict], out_dir: Path,
                  fmu_dir: Path | None = None) -> list[Path]:
    """Every metric against every plotted parameter, one line per group, into
    ``out_dir``; the PNG paths. Axes and titles name metrics by
    :func:`~passive_arm.reporting.metrics.metric_label` and parameters by
    :func:`parameter_label` (with the FMUs of ``fmu_dir``, when given)."""
    from passive_arm.reporting.metrics import metric_label
    from passive_arm.reporting.sweep_plots import plot_metric

    ok = {metric: [row for row in rows if row["status"] == "ok"
                   and math.isfinite(parse_number(row[metric]))] for metric in sweep.metrics}
    failed = sum(row["status"] != "ok" for row in rows)
    figures = []
    parameters = plotted_parameters(sweep)
    scenario = _first_scenario(sweep)
    labels = _axis_labels(sweep, [*parameters, *([sweep.group] if sweep.group else [])],
                          scenario, fmu_dir)
    for metric in sweep.metrics:
        groups: dict[str, list[dict]] = {}
        for row in ok[metric]:
            groups.setdefault(row["group"], []).append(row)
        for parameter in parameters:
            categories = _categories(sweep, parameter, ok[metric])
            series = {name: [(row[parameter] if categories is not None
                              else parse_number(row[parameter]), parse_number(row[metric]))
                             for row in groups[name]]
                      for name in group_order(sweep, groups)}
            if sweep.group:
                series = {value_label(sweep.group, name, scenario): points
                          for name, points in series.items()}
            y_label = metric_label(metric)
            title = (f"{sweep.name}: {y_label} against {labels[parameter]}"
                     + (f" ({failed} failed runs not shown)" if failed else ""))
            figures.append(plot_metric(
                series, Path(out_dir) / f"{_file_stem(metric)}__vs__{_file_stem(parameter)}.png",
                title=title, x_label=labels[parameter], y_label=y_label,
                legend_title=labels.get(sweep.group),
                categories=categories))
    return figures


# --------------------------------------------------------------------------- running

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
                          "distributed.scheduler.worker-saturation": 1.0}), \
            _children_ignore_ctrl_c():
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
    return Client(cluster), cluster


@contextlib.contextmanager
def _children_ignore_ctrl_c():
    """Start processes that ignore SIGINT (an ignored signal stays ignored across exec and
    Python then installs no KeyboardInterrupt handler): a terminal's Ctrl-C reaches the
    whole process group, and the workers are to be shut down by the sweep, which writes
    what they finished, not interrupted mid-task with a traceback each."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _failed_outcome(spec: RunSpec, error: str) -> dict:
    from passive_arm.reporting.metrics import VERDICT_FAILED

    return {"run_id": spec.run_id, "status": "failed", "verdict": VERDICT_FAILED,
            "error": error, "metrics": {}, "wall_time_s": math.nan}


def _build_native(fmu_dir: Path, scenarios) -> dict[str, Path]:
    """Build the native FMUs the runs' scenarios use (workers only read FMUs); their
    paths, keyed ``native-fmi2/PassiveArm`` and so on."""
    from passive_arm.fmus.native_build import build_all_native, native_dir

    paths = {}
    versions = sorted({s.fmi_version for s in scenarios
                       if not isinstance(s, ValueError) and s.implementation == "native"})
    for version in versions:
        folder = native_dir(fmu_dir, version).name
        for name, path in build_all_native(fmu_dir, version).items():
            paths[f"{folder}/{name}"] = path
    return paths


def _resolve(sweep: Sweep, spec: RunSpec):
    """The run's scenario, or the ValueError a bad override value raises (that run's
    failure, not the sweep's)."""
    from passive_arm.engine.scenario import load_scenario

    try:
        return load_scenario(sweep.base_scenario(spec.parameters), spec.overrides(sweep))
    except ValueError as exc:
        return exc


def check_metrics(sweep: Sweep, runs: list[RunSpec], scenarios: dict) -> None:
    """Refuse a metric that runs of the sweep do not compute (a typo, a window their events
    do not cut), before anything runs; ``scenarios``: run id -> scenario or the ValueError
    of a run that cannot load (:func:`_resolve`, skipped).

    Raises
    ------
    SweepFileError
        Naming the metric, a close name, the runs lacking it and what they compute.
    """
    from passive_arm.engine.scenario import did_you_mean
    from passive_arm.reporting.metrics import metric_names

    names = {spec.run_id: metric_names(scenarios[spec.run_id]) for spec in runs
             if not isinstance(scenarios[spec.run_id], ValueError)}
    for metric in sweep.metrics:
        lacking = [spec for spec in runs if metric not in names.get(spec.run_id, (metric,))]
        if not lacking:
            continue
        computed = names[lacking[0].run_id]
        which = ("any run of the sweep" if len(lacking) == len(names) else
                 "the run with " + ", ".join(f"{k} = {format_value(v)}"
                                             for k, v in lacking[0].parameters.items()))
        raise SweepFileError(f"metric {metric!r} is not computed by {which}"
                             f"{did_you_mean(metric, computed)}; computed: "
                             f"{', '.join(computed)}")


def _write_run_folder(folder: Path, files: dict) -> None:
    """A run's folder from the bytes its worker sent, written as one set (a resumed run's
    previous folder is replaced)."""
    staging = folder.with_name(f".{folder.name}.partial")
    shutil.rmtree(staging, ignore_errors=True)
    for name, data in files.items():
        target = staging / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
    shutil.rmtree(folder, ignore_errors=True)
    staging.rename(folder)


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

    Raises
    ------
    FileExistsError
        Another process is writing a sweep into ``out_dir`` (an OS-level lock on the
        folder), or ``sweep.csv`` exists and ``resume`` is not given.
    """
    started = time.perf_counter()
    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with FolderLock(out_dir):
        return _run_sweep(sweep, out_dir, workers, scheduler, resume, progress, fmu_dir,
                          task, started)


class FolderLock:
    """An exclusive OS-level lock on an output folder (``.lock`` in it), so two commands
    never write one sweep at once; released with the process whatever ends it."""

    def __init__(self, folder: Path):
        self.path = Path(folder) / ".lock"
        self.handle = None

    def __enter__(self):
        self.handle = open(self.path, "a+")
        try:
            if os.name == "nt":
                import msvcrt
                msvcrt.locking(self.handle.fileno(), msvcrt.LK_NBLCK, 1)
            else:
                import fcntl
                fcntl.flock(self.handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.handle.close()
            raise FileExistsError(f"another command is writing into {self.path.parent} "
                                  "(its lock is held); wait for it, or choose another "
                                  "output folder") from None
        return self

    def __exit__(self, *exc):
        self.handle.close()  # closing releases the lock


def _run_sweep(sweep, out_dir, workers, scheduler, resume, progress, fmu_dir, task,
               started) -> SweepSummary:
    from distributed import as_completed

    from passive_arm.fmus.build import build_all
    from passive_arm.studies.sweep_worker import (FmuBundle, FmuFolder, RunRequest,
                                                  execute_run, warm_up)

    task = task or execute_run
    runs = expand_runs(sweep)
    csv_path, json_path = out_dir / CSV_NAME, out_dir / JSON_NAME
    resolved = {spec.run_id: _resolve(sweep, spec) for spec in runs}
    # Before any file is written and any FMU built or cluster started.
    check_metrics(sweep, runs, resolved)
    fmu_dir = Path(fmu_dir) if fmu_dir is not None else out_dir / "fmus"
    fmu_paths = build_all(fmu_dir)
    handle, writer, done = _open_results(csv_path, csv_columns(sweep), resume)
    pending = [spec for spec in runs if spec.run_id not in done]
    fmu_paths.update(_build_native(fmu_dir, [resolved[spec.run_id] for spec in pending]))
    record = {"sweep": resolved_sweep(sweep), "runs": len(runs), "status": "running",
              "versions": _versions(), "workers": None if scheduler else workers,
              "scheduler": scheduler,
              "fmus": {name: hashlib.sha256(Path(p).read_bytes()).hexdigest()
                       for name, p in fmu_paths.items()}}
    _write_json(json_path, record)
    line = ProgressLine(f"sweep {sweep.name}", len(pending), "runs", enabled=progress)
    resumed = f", +{len(runs) - len(pending)} resumed" if len(pending) < len(runs) else ""
    executed = failed = 0
    compute_s, warm_up_s = 0.0, None

    def write(spec: RunSpec, outcome: dict) -> None:
        nonlocal executed, failed
        if outcome.get("files"):
            _write_run_folder(out_dir / RUNS_DIR / spec.run_id, outcome["files"])
        writer.writerow(_row(sweep, spec, outcome))
        handle.flush()
        executed += 1
        failed += outcome["status"] != "ok"
        rate = executed / line.elapsed_s * 60.0 if line.elapsed_s > 0 else 0.0
        line.update(executed, f", {failed} failed, {rate:.1f} runs/min{resumed}")

    try:
        with handle:
            requests = []
            for spec in pending:
                scenario = resolved[spec.run_id]
                if isinstance(scenario, ValueError):
                    write(spec, _failed_outcome(spec, f"{type(scenario).__name__}: "
                                                      f"{scenario}"))
                else:
                    requests.append((spec, RunRequest(spec.run_id, scenario, sweep.metrics,
                                                      sweep.keep, sweep.timeout_s)))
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
                    line.start()
                    submitted = time.perf_counter()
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
    except KeyboardInterrupt as interruption:
        # Every finished run is already a row; what was running is lost, and --resume
        # runs it again.
        record.update({"status": "interrupted", "executed": executed,
                       "resumed": len(runs) - len(pending)})
        _write_json(json_path, record)
        line.finish()
        interruption.folder = out_dir
        interruption.detail = (f"{len(runs) - len(pending) + executed} of {len(runs)} runs "
                               "in sweep.csv; --resume finishes it")
        raise
    ids = {spec.run_id for spec in runs}
    rows = list({row["run_id"]: row for row in read_rows(csv_path)
                 if row["run_id"] in ids}.values())
    summary = summarise(sweep, rows)
    figures = write_figures(sweep, rows, out_dir / FIGURES_DIR, fmu_dir)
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
                        table=format_summary(sweep, summary, _first_scenario(sweep)))
