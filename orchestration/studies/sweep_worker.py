"""The worker side of a sweep: the Dask task running one co-simulation, and how the FMUs
reach the workers (a shared folder, or bytes uploaded once as a worker plugin).

Kept apart from :mod:`passive_arm.studies.sweep` so that reading a sweep file does not import
``distributed``.
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shutil
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from distributed.diagnostics.plugin import WorkerPlugin


@dataclass(frozen=True)
class RunRequest:
    """What a worker needs for one run: the resolved scenario, the metrics to return and
    what of the run folder to send back besides ``run.json`` and ``metrics.json``
    (:data:`passive_arm.studies.pipeline.RESULTS`, ``FIGURES``)."""

    run_id: str
    scenario: object
    metrics: tuple[str, ...]
    keep: tuple[str, ...] = ()
    timeout_s: float = 600.0


GRACE_S = 30.0
"""Seconds a run over its limit has to stop before its worker process is ended (a run hung
in compiled code never returns to Python, where the timeout is raised)."""
EXIT_HUNG_RUN = 70


class RunTimeout(Exception):
    """A sweep run over its wall-clock limit."""


class _Watchdog:
    """Raises :class:`RunTimeout` in the thread that made it, ``seconds`` later, unless it
    was left before; ends the process if the run still has not stopped ``GRACE_S`` after."""

    def __init__(self, seconds: float):
        self.seconds = seconds
        self.thread = threading.get_ident()
        self.lock = threading.Lock()
        self.done = self.fired = False
        self.timer = threading.Timer(seconds, self._fire)
        self.timer.daemon = True

    def _fire(self):
        with self.lock:
            if self.done:
                return
            self.fired = True
            ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(self.thread),
                                                       ctypes.py_object(RunTimeout))
        last_resort = threading.Timer(GRACE_S, self._end_process)
        last_resort.daemon = True
        last_resort.start()

    def _end_process(self):
        with self.lock:
            if not self.done:
                os._exit(EXIT_HUNG_RUN)

    def __enter__(self):
        self.timer.start()
        return self

    def __exit__(self, *exc):
        with self.lock:
            self.done = True
            self.timer.cancel()


@dataclass(frozen=True)
class FmuFolder:
    """Where a worker finds the FMUs: a folder it can see, or the unpacked
    :class:`FmuBundle` of the given digest in its host's temp directory."""

    path: str | None = None
    digest: str | None = None

    def resolve(self) -> Path:
        if self.path is not None:
            return Path(self.path)
        folder = FmuBundle.folder(self.digest)
        if not folder.is_dir():
            raise FileNotFoundError(f"FMU bundle {self.digest[:16]} is not unpacked on this "
                                    f"worker ({folder} missing)")
        return folder


class FmuBundle(WorkerPlugin):
    """The built FMUs as bytes, uploaded once to workers that cannot see the client's files.

    A Dask worker plugin: the scheduler keeps it and runs :meth:`setup` once in every worker
    process, also in workers that join or restart later (scattered data would be lost with
    a worker that dies). It unpacks the FMUs into the host's temp directory, in a folder
    named by their content digest, so tasks and other worker processes on the host reuse it.
    """

    def __init__(self, files: dict[str, bytes]):
        self.files = dict(sorted(files.items()))
        digest = hashlib.sha256()
        for name, data in self.files.items():
            digest.update(name.encode())
            digest.update(data)
        self.digest = digest.hexdigest()
        self.name = f"passive-arm-fmus-{self.digest[:16]}"

    @classmethod
    def from_dir(cls, fmu_dir: Path) -> "FmuBundle":
        """Every FMU of a build folder, the native ones in their subfolders included."""
        root = Path(fmu_dir)
        return cls({p.relative_to(root).as_posix(): p.read_bytes()
                    for p in root.rglob("*.fmu")})

    @staticmethod
    def folder(digest: str) -> Path:
        return Path(tempfile.gettempdir()) / f"passive-arm-fmus-{digest[:16]}"

    def setup(self, worker=None) -> Path:
        """Unpack (once per host); the folder."""
        target = self.folder(self.digest)
        if target.is_dir():
            return target
        staging = Path(tempfile.mkdtemp(prefix=".passive-arm-fmus-",
                                        dir=tempfile.gettempdir()))
        for name, data in self.files.items():
            (staging / name).parent.mkdir(parents=True, exist_ok=True)
            (staging / name).write_bytes(data)
        try:
            staging.rename(target)
        except OSError:
            # Another worker process on this host unpacked the same bundle first.
            shutil.rmtree(staging, ignore_errors=True)
        return target

    def teardown(self, worker=None) -> None:
        """Nothing: the unpacked folder stays for the host's other workers."""


def flatten_metrics(metrics: dict, prefix: str = "") -> dict:
    """Nested metric dicts (per window) to dotted keys: ``{"after": {"iae": 1}}`` ->
    ``{"after.iae": 1}``."""
    flat = {}
    for key, value in metrics.items():
        if isinstance(value, dict):
            flat.update(flatten_metrics(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def execute_run(request: RunRequest, fmu_source) -> dict:
    """Run one co-simulation through the run pipeline (the Dask task).

    The run folder is written into a temporary folder of the worker and sent back as
    bytes, so the client can store it whether or not it sees the worker's files.

    Parameters
    ----------
    request : RunRequest
    fmu_source : FmuFolder
        Where this worker finds the FMUs.

    Returns
    -------
    dict
        ``run_id``, ``status`` ("ok"/"failed"), ``error``, ``wall_time_s``, ``metrics``
        (the requested ones, of a run that completed) and ``files`` (run folder file name
        -> bytes). Exceptions are returned as a failed outcome, not raised, so a
        deterministic failure costs one run, not ``retries`` of them.
    """
    from passive_arm.engine.scenario import Scenario
    from passive_arm.studies.pipeline import METRICS, run_to_folder

    # A sweep cancels the runs in flight when it is interrupted; the worker's warning for
    # each cancelled task would only repeat that on the user's terminal.
    logging.getLogger("distributed.worker.state_machine").setLevel(logging.ERROR)
    start = time.perf_counter()
    outcome = {"run_id": request.run_id, "status": "failed", "error": "", "metrics": {},
               "files": {}}
    try:
        scenario = request.scenario
        if isinstance(scenario, dict):
            scenario = Scenario.from_dict(scenario)
        with tempfile.TemporaryDirectory(prefix="passive-arm-run-") as scratch:
            # The client built the FMUs once; a worker only reads them.
            with _Watchdog(request.timeout_s) as watchdog:
                run = run_to_folder(scenario, Path(scratch) / request.run_id,
                                    fmu_source.resolve(), outputs=(METRICS, *request.keep),
                                    build=False)
            if watchdog.fired:
                raise RunTimeout
            outcome["files"] = {p.relative_to(run.folder).as_posix(): p.read_bytes()
                                for p in sorted(run.folder.rglob("*")) if p.is_file()}
        outcome["status"] = run.result.status
        outcome["error"] = run.result.error or ""
        if run.result.ok:
            if run.metrics is None:
                raise ValueError(f"no metrics: {run.metrics_error}")
            computed = flatten_metrics(run.metrics)
            missing = [m for m in request.metrics if m not in computed]
            if missing:
                numeric = sorted(k for k, v in computed.items()
                                 if isinstance(v, (int, float)) or v is None)
                raise ValueError(f"metric(s) {missing} not computed; available: {numeric}")
            outcome["metrics"] = {m: computed[m] for m in request.metrics}
    except RunTimeout:
        outcome["status"] = "failed"
        outcome["error"] = (f"timed out: the run took more than its {request.timeout_s:g} s "
                            "(the sweep's timeout_s)")
    except Exception as exc:  # noqa: BLE001 - any failure of a run is that run's result
        outcome["status"] = "failed"
        outcome["error"] = f"{type(exc).__name__}: {exc}"
    outcome["wall_time_s"] = time.perf_counter() - start
    return outcome


def warm_up(fmu_source: FmuFolder) -> float:
    """Load every FMU once in this worker process (instantiate, free), so the one-off cost
    of importing the FMUs' Python code (seconds for a model importing scipy) is paid before
    the sweep is timed, on every worker at once; returns the seconds it took."""
    from passive_arm.engine.fmi import FmuInstance

    start = time.perf_counter()
    for path in sorted(fmu_source.resolve().glob("*.fmu")):
        instance = FmuInstance(path, "warm_up")
        try:
            instance.instantiate()
        finally:
            instance.close()
    return time.perf_counter() - start
