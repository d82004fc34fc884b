"""The result of a co-simulation run, and writing it to an output folder.

A run folder holds ``results.csv`` (time and every recorded signal) and ``run.json`` (the
resolved scenario, units, FMU checksums, package versions, wall time, status, error);
:mod:`passive_arm.studies.pipeline` adds the metrics and figures. Every file is written whole to a
temporary name and renamed, so a reader never sees half a file. A failed run writes the
samples it has, and ``run.json`` says ``"status": "failed"`` and until when they go.
"""

from __future__ import annotations

import json
import os
from contextlib import contextmanager
import platform
import sys
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import numpy as np

RESULTS_FILE = "results.csv"
RUN_FILE = "run.json"
PACKAGES = ("passive-arm", "numpy", "fmpy", "pythonfmu", "control", "scipy", "matplotlib")


@dataclass
class RunResult:
    """What a run gives.

    Attributes
    ----------
    time : ndarray
        Sample times (s).
    signals : dict
        "component.variable" -> ndarray of samples, in record order.
    units : dict
        Signal name -> unit string from the model description ("" when none).
    status : {"ok", "failed", "interrupted"}
    error : str or None
        Why a failed run failed: component, FMI call, status and the FMU's own log text;
        which signal stopped an interrupted one.
    wall_time_s : float
        Wall time of the co-simulation (instantiation to termination).
    scenario : dict
        The resolved scenario (``Scenario.to_dict()``).
    fmu_checksums : dict
        FMU model identifier -> SHA-256 of the ``.fmu`` file.
    steps_done : int
        Base communication steps completed.
    timing : dict or None
        ``steps`` and ``loop_s`` (wall time of the stepping loop) of a run that finished;
        with ``run(..., profile=True)`` also ``fmu_calls_s``, the seconds spent in each
        component's FMI calls.
    failed_at : float or None
        Simulated time (s) of the failure of a failed run (its last sample may be earlier
        with decimated recording).
    warnings : dict
        Component -> number of FMI calls that returned fmi2Warning (none: empty).
    fmus : dict
        Component -> what ran (:func:`passive_arm.engine.fmi.fmu_summary`: file, SHA-256,
        FMI version, model identifier, generation tool).
    """

    time: np.ndarray
    signals: dict
    units: dict
    status: str
    error: str | None
    wall_time_s: float
    scenario: dict
    fmu_checksums: dict
    steps_done: int = 0
    timing: dict | None = field(default=None)
    failed_at: float | None = None
    warnings: dict = field(default_factory=dict)
    fmus: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def end_time_s(self) -> float:
        """Time of the last sample (0 without samples)."""
        return float(self.time[-1]) if len(self.time) else 0.0


def package_versions() -> dict:
    """Versions of Python and of the packages a run depends on."""
    versions = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


@contextmanager
def whole_file(path: Path):
    """Yield a temporary name next to ``path`` to write the file under; renamed into place
    when the block ends, removed if it raises (nothing half-written is left either way).

    Raises
    ------
    IsADirectoryError
        ``path`` is a folder (name the file to write).
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"{path} is a folder; give the path of the file to write")
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.partial")
    try:
        yield partial
        partial.replace(path)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise


def write_whole(path: Path, data: bytes | str) -> Path:
    """Write ``data`` to a temporary name next to ``path`` and rename it into place."""
    with whole_file(path) as partial, open(partial, "wb") as stream:
        stream.write(data.encode() if isinstance(data, str) else data)
        stream.flush()
        os.fsync(stream.fileno())
    return Path(path)


def results_csv(result: RunResult) -> str:
    """``results.csv`` text: a header ``time,<signals>`` and one row per sample, each
    value in Python's shortest round-trip form (exact when read back)."""
    names = list(result.signals)
    columns = [np.asarray(result.time, float)] + [np.asarray(result.signals[n], float)
                                                  for n in names]
    rows = np.column_stack(columns).tolist() if columns[0].size else []
    lines = [",".join(["time", *names])]
    lines.extend(",".join(map(repr, row)) for row in rows)
    return "\n".join(lines) + "\n"


def read_results_csv(path) -> tuple[np.ndarray, dict]:
    """Read a ``results.csv`` back: ``(time, signals)``."""
    path = Path(path)
    with open(path) as stream:
        names = stream.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        data = np.empty((0, len(names)))
    return data[:, 0], {n: data[:, i] for i, n in enumerate(names) if i > 0}


def run_record(result: RunResult) -> dict:
    """The content of ``run.json``."""
    end = float(result.time[-1]) if len(result.time) else None
    record = {"status": result.status, "error": result.error,
              "failed_at_s": result.failed_at, "fmi_warnings": result.warnings,
              "wall_time_s": result.wall_time_s, "steps_done": result.steps_done,
              "samples": int(len(result.time)), "end_time_s": end,
              "scenario": result.scenario, "units": result.units,
              "fmu_checksums": result.fmu_checksums, "fmus": result.fmus,
              "packages": package_versions(),
              "platform": f"{platform.system()} {platform.machine()}",
              "command": " ".join(sys.argv)}
    if result.status != "ok":
        what, event = (("failed", "failure") if result.status == "failed"
                       else ("was interrupted", "interruption"))
        record["partial_results"] = (
            f"the run {what}: {RESULTS_FILE} holds only the samples recorded before the "
            f"{event} ({len(result.time)} samples, up to t = {end} s)"
            if end is not None else f"the run {what} before the first sample; "
            f"{RESULTS_FILE} has no rows")
    if result.timing is not None:
        record["timing"] = result.timing
    return record


def write_run(result: RunResult, out_dir, results: bool = True) -> Path:
    """Write ``run.json`` and (with ``results``) ``results.csv`` into ``out_dir`` (created
    if needed); returns ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if results:
        write_whole(out_dir / RESULTS_FILE, results_csv(result))
    write_whole(out_dir / RUN_FILE, json.dumps(run_record(result), indent=1, default=str))
    return out_dir
