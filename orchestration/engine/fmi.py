"""Thin, explicit helpers over fmpy's FMI 2.0 co-simulation calls.

An FMU file is hashed, unzipped and its model description read once per process (cached
by path, size and modification time), so many runs in one process reuse them.
:class:`FmuInstance` is one instantiated FMU with its logger and the raw ctypes FMI
functions the master's loop calls directly.
"""

from __future__ import annotations

import atexit
import ctypes
import hashlib
import itertools
import shutil
import weakref
import zipfile
from ctypes import byref
from functools import lru_cache
from pathlib import Path
from xml.etree import ElementTree

import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

FMI2_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
FMI2_FATAL = 4


def status_name(status: int) -> str:
    """``"fmi2Error"`` for 3, and so on."""
    if 0 <= status < len(FMI2_STATUS):
        return "fmi2" + FMI2_STATUS[status].capitalize()
    return f"status {status}"


def _route_message(environment, instance_name, status, category, message):
    logger = _LOGGERS.get(environment or 0)
    if logger is not None:
        logger._log(environment, instance_name, status, category, message)


# fmpy's logger proxy (which formats the printf-style varargs) keeps ONE process-wide
# target, the logger of the last callbacks it was given. So every FmuLogger hands it the
# same never-freed function, which routes each message by the componentEnvironment the
# FMU passes back to the FmuLogger it belongs to: no message goes to another instance's
# logger, and the proxy never calls a freed callback.
_LOGGERS: "weakref.WeakValueDictionary[int, FmuLogger]" = weakref.WeakValueDictionary()
_LOGGER_KEYS = itertools.count(1)
_ROUTE = fmi2CallbackLoggerTYPE(_route_message)
_ALLOCATE = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)


class FmuLogger:
    """Collects an FMU instance's log messages, so errors can quote the FMU's own text.

    Pass :attr:`callbacks` to ``FMU2Slave.instantiate(loggingOn=True, callbacks=...)``;
    keep the logger alive as long as the instance.
    """

    def __init__(self):
        self.messages: list[tuple[str, str, str, str]] = []
        self._key = next(_LOGGER_KEYS)
        _LOGGERS[self._key] = self
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = _ROUTE
        self.callbacks.allocateMemory = _ALLOCATE
        self.callbacks.freeMemory = _FREE
        self.callbacks.componentEnvironment = self._key
        addLoggerProxy(byref(self.callbacks))

    def _log(self, _env, instance_name, status, category, message):
        def text(raw):
            return raw.decode("utf-8", "replace") if raw else ""

        label = FMI2_STATUS[status] if 0 <= status < len(FMI2_STATUS) else str(status)
        self.messages.append((text(instance_name), label, text(category), text(message)))

    def text(self) -> str:
        """All messages so far, one per line: ``instance [status] message``."""
        return "\n".join(f"{inst} [{status}] {msg}" for inst, status, _cat, msg in self.messages)


# -- pythonfmu's exit-time bug --------------------------------------------------------------
# pythonfmu 0.7.0's wrapper library holds its interpreter helper in a static shared_ptr that
# the C++ exit handlers destroy before the library's destructor assigns to it: a write into
# freed heap memory, and a later free aborts the process ("corrupted double-linked list").
# Python's atexit runs before the C exit handlers, so releasing the helper there, with the
# library's own finalizePythonInterpreter(), while the static is alive, avoids it.
PYTHONFMU_FINALIZER = "finalizePythonInterpreter"
_FINALIZERS: dict[str, object] = {}


def hold_finalizer(library) -> None:
    """Remember the exit-time finalizer of a loaded FMU library (a ctypes CDLL), if it is a
    pythonfmu one."""
    function = getattr(library, PYTHONFMU_FINALIZER, None)
    if function is not None:
        function.restype, function.argtypes = None, []
        _FINALIZERS.setdefault(library._name, function)


def _mapped_pythonfmu_libraries() -> list[str]:
    """FMU libraries in this process that others loaded (Linux: from /proc/self/maps)."""
    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split(maxsplit=5)[-1].strip() for line in maps if ".so" in line}
    except OSError:
        return []
    return sorted(p for p in paths if "/binaries/" in p and p.endswith(".so"))


def finalize_python_fmus() -> None:
    """Release every loaded pythonfmu library's interpreter helper (the atexit hook; also
    callable before an ``os._exit``). Never raises."""
    for path in _mapped_pythonfmu_libraries():
        if path not in _FINALIZERS:
            try:
                hold_finalizer(ctypes.CDLL(path))
            except OSError:
                pass
    for function in _FINALIZERS.values():
        function()
    _FINALIZERS.clear()


atexit.register(finalize_python_fmus)


def _file_key(path) -> tuple[str, int, int]:
    path = Path(path).resolve()
    stat = path.stat()
    return str(path), stat.st_size, stat.st_mtime_ns


@lru_cache(maxsize=None)
def _sha256(key: tuple[str, int, int]) -> str:
    return hashlib.sha256(Path(key[0]).read_bytes()).hexdigest()


def fmu_sha256(path) -> str:
    """SHA-256 of an FMU file (computed once per file version and process)."""
    return _sha256(_file_key(path))


@lru_cache(maxsize=None)
def _extracted(sha256: str, path: str) -> str:
    folder = extract(path)
    atexit.register(shutil.rmtree, folder, True)
    return folder


class FmuFailure(Exception):
    """An FMU failed during a run (raised inside the master's loop, reported as a failed
    run).

    ``status`` is the FMI status returned, or None when the call raised (``detail`` holds
    why) or returned a non-finite value (``nonfinite``). ``time`` is NaN when the failure
    happened while recording a sample (the master fills in the sample's time).
    """

    def __init__(self, component: str, call: str, status: int | None, time: float,
                 nonfinite: bool = False, detail: str = ""):
        super().__init__(component, call, status, time)
        self.component, self.call, self.status = component, call, status
        self.time, self.nonfinite, self.detail = time, nonfinite, detail
        self.rows = None
        self.steps_done = None


class FmuFileError(ValueError):
    """An FMU file that cannot be run here: not a zip archive, no readable model
    description, no co-simulation interface, no binary for this platform, or a pythonfmu
    FMU without its Python code. The message names the file and what is wrong."""


def _platform_binary(identifier: str) -> str:
    return f"binaries/{fmpy.platform}/{identifier}{fmpy.sharedLibraryExtension}"


@lru_cache(maxsize=None)
def _model_description(sha256: str, path: str):
    try:
        description = read_model_description(path, validate=False)
    except (zipfile.BadZipFile, KeyError, SyntaxError, ValueError, OSError) as exc:
        raise FmuFileError(f"FMU {path} cannot be read: {exc}") from exc
    _check_runnable(description, path)
    return description


def _check_runnable(description, path: str) -> None:
    """Raise FmuFileError naming what keeps the FMU from running in this process (checked
    before it is loaded: loading some of these crashes the process)."""
    if description.fmiVersion != "2.0":
        raise FmuFileError(f"FMU {path} is FMI {description.fmiVersion}; this master runs "
                           "FMI 2.0 co-simulation FMUs")
    if description.coSimulation is None:
        raise FmuFileError(f"FMU {path} has no co-simulation interface (model exchange "
                           "only)")
    if not description.guid:
        raise FmuFileError(f"FMU {path} has no guid in its modelDescription.xml")
    identifier = description.coSimulation.modelIdentifier
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
        binary = _platform_binary(identifier)
        if binary not in names:
            present = sorted(n for n in names if n.startswith("binaries/") and
                             not n.endswith("/"))
            raise FmuFileError(f"FMU {path} has no binary {binary} for this platform "
                               f"(model identifier {identifier!r}; binaries: "
                               f"{present or 'none'})")
        if (description.generationTool or "").startswith("PythonFMU"):
            # pythonfmu's wrapper dereferences a missing class: check its Python code is
            # there before loading it.
            if "resources/slavemodule.txt" not in names:
                raise FmuFileError(f"FMU {path} is a pythonfmu FMU without "
                                   "resources/slavemodule.txt (its Python code is missing)")
            module = archive.read("resources/slavemodule.txt").decode("utf-8",
                                                                        "replace").strip()
            if f"resources/{module}.py" not in names:
                raise FmuFileError(f"FMU {path} is a pythonfmu FMU without "
                                   f"resources/{module}.py (the module slavemodule.txt "
                                   "names)")


def model_description(path):
    """The FMU's model description (read once per file version and process)."""
    return _model_description(fmu_sha256(path), str(Path(path).resolve()))


VENDOR_TOOL = "passive-arm"
"""The tool name of passive-arm's vendor annotations in a modelDescription.xml."""


@lru_cache(maxsize=None)
def _exclusive_minima(sha256: str, path: str) -> frozenset:
    with zipfile.ZipFile(path) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    # FMI 2.0: VendorAnnotations/Tool name=...; FMI 3.0: Annotations/Annotation type=...
    return frozenset(entry.get("variable") for tool in root.iter()
                     if (tool.tag, tool.get("name") or tool.get("type"))
                     in (("Tool", VENDOR_TOOL), ("Annotation", VENDOR_TOOL))
                     for entry in tool.iter("ExclusiveMinimum"))


def exclusive_minima(path) -> frozenset:
    """Names of the variables whose ``min`` the value must stay strictly above, from the
    FMU's vendor annotation (empty for an FMU without one)."""
    model_description(path)  # a readable FMU first
    return _exclusive_minima(fmu_sha256(path), str(Path(path).resolve()))


def unit_of(variable) -> str:
    """A variable's unit string ("" when it has none)."""
    if variable.unit:
        return variable.unit
    declared = getattr(variable, "declaredType", None)
    return (declared.unit or "") if declared is not None else ""


class FmuInstance:
    """One instantiated co-simulation FMU, logging on.

    Parameters
    ----------
    path : path
        The ``.fmu`` file (unzipped once per process and reused).
    name : str
        Instance name (the scenario's component name).

    Attributes
    ----------
    variables : dict
        Name -> fmpy ``ScalarVariable``.
    component : c_void_p
        The FMI instance pointer, argument of the raw functions below.
    set_real, get_real, do_step, set_integer, get_integer, set_boolean
        The raw ctypes FMI functions; they return the FMI status as an int.
    """

    def __init__(self, path, name: str):
        self.path = Path(path).resolve()
        self.name = name
        self.sha256 = fmu_sha256(self.path)
        self.description = _model_description(self.sha256, str(self.path))
        self.variables = {v.name: v for v in self.description.modelVariables}
        unzipped = _extracted(self.sha256, str(self.path))
        self.logger = FmuLogger()
        self.slave = FMU2Slave(guid=self.description.guid, unzipDirectory=unzipped,
                               modelIdentifier=self.description.coSimulation.modelIdentifier,
                               instanceName=name)
        hold_finalizer(self.slave.dll)
        functions = self.slave._functions  # the raw ctypes functions, no Python wrapper
        self.set_real = functions["fmi2SetReal"]
        self.get_real = functions["fmi2GetReal"]
        self.do_step = functions["fmi2DoStep"]
        self.set_integer = functions["fmi2SetInteger"]
        self.get_integer = functions["fmi2GetInteger"]
        self.set_boolean = functions["fmi2SetBoolean"]
        self.get_boolean = functions["fmi2GetBoolean"]
        self.component = None
        self.initialized = False
        self.fatal = False

    def instantiate(self) -> None:
        """``fmi2Instantiate`` with logging on."""
        self.slave.instantiate(loggingOn=True, callbacks=self.logger.callbacks)
        self.component = self.slave.component

    def set_values(self, values: dict) -> None:
        """Set variables by name (Real, Integer or Boolean), converting the values."""
        groups = {"Real": ([], []), "Integer": ([], []), "Boolean": ([], [])}
        for name, value in values.items():
            variable = self.variables[name]
            refs, vals = groups[variable.type]
            refs.append(variable.valueReference)
            # A whole number written 3.0 (TOML) is the Integer 3 (checked by the system).
            vals.append(int(value) if variable.type == "Integer" else value)
        if groups["Real"][0]:
            self.slave.setReal(*groups["Real"])
        if groups["Integer"][0]:
            self.slave.setInteger(*groups["Integer"])
        if groups["Boolean"][0]:
            self.slave.setBoolean(*groups["Boolean"])

    def log_text(self) -> str:
        """The FMU's own log messages so far."""
        return self.logger.text()

    def close(self) -> None:
        """Terminate (unless the FMU reported fmi2Fatal) and free the instance; never
        raises, so every instance of a failed run gets freed."""
        if self.component is None:
            return
        if self.initialized and not self.fatal:
            try:
                self.slave.terminate()
            except Exception:  # noqa: BLE001 - an FMU failing to terminate is still freed
                pass
        try:
            # fmi2FreeInstance only: fmpy's freeInstance also unloads the shared library,
            # and a pythonfmu library unloaded while Python still holds objects it created
            # (the traceback of an exception raised in the model, collected later) crashes
            # the process. The library stays loaded, once per FMU file, for the next run.
            self.slave.fmi2FreeInstance(self.component)
        except Exception:  # noqa: BLE001
            pass
        self.component = None
