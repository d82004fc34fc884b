"""Thin, explicit helpers over fmpy's FMI 2.0 and 3.0 co-simulation calls.

An FMU file is hashed, unzipped and its model description read once per process (cached
by path, size and modification time), so many runs in one process reuse them.
:class:`FmuInstance` is one instantiated FMI 2.0 FMU with its logger and the raw ctypes FMI
functions the master's loop calls directly; :class:`Fmu3Instance` is an FMI 3.0 one behind
the same interface (:func:`open_instance` picks).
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
from fmpy.fmi3 import FMU3Slave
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


FMI_VERSIONS = ("2.0", "3.0")
FMI3_TYPES = {"Float64": "Real", "Int32": "Integer"}


def _platform_binary(identifier: str, fmi_version: str = "2.0") -> str:
    folder = fmpy.platform if fmi_version == "2.0" else fmpy.platform_tuple
    return f"binaries/{folder}/{identifier}{fmpy.sharedLibraryExtension}"


@lru_cache(maxsize=None)
def _model_description(sha256: str, path: str):
    try:
        description = read_model_description(path, validate=False)
    except (zipfile.BadZipFile, KeyError, SyntaxError, ValueError, OSError) as exc:
        raise FmuFileError(f"FMU {path} cannot be read: {exc}") from exc
    _check_runnable(description, path)
    if description.fmiVersion == "3.0":
        # The engine speaks FMI 2.0's type names; FMI 3.0's other types (Float32, UInt8,
        # ...) stay as they are and the system check refuses them.
        for variable in description.modelVariables:
            variable.type = FMI3_TYPES.get(variable.type, variable.type)
    return description


def _check_runnable(description, path: str) -> None:
    """Raise FmuFileError naming what keeps the FMU from running in this process (checked
    before it is loaded: loading some of these crashes the process)."""
    if description.fmiVersion not in FMI_VERSIONS:
        raise FmuFileError(f"FMU {path} is FMI {description.fmiVersion}; this master runs "
                           f"FMI {' and '.join(FMI_VERSIONS)} co-simulation FMUs")
    if description.coSimulation is None:
        raise FmuFileError(f"FMU {path} has no co-simulation interface (model exchange "
                           "only)")
    if not description.guid:
        raise FmuFileError(f"FMU {path} has no "
                           f"{'guid' if description.fmiVersion == '2.0' else 'instantiationToken'}"
                           " in its modelDescription.xml")
    identifier = description.coSimulation.modelIdentifier
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
        binary = _platform_binary(identifier, description.fmiVersion)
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


def fmu_summary(path) -> dict:
    """What ran, for run.json: the file, its SHA-256, FMI version, model identifier and
    the tool that generated it (pythonfmu for the Python FMUs, passive-arm's native build
    for the C ones)."""
    description = model_description(path)
    return {"file": str(Path(path).resolve()), "sha256": fmu_sha256(path),
            "fmi_version": description.fmiVersion,
            "model_identifier": description.coSimulation.modelIdentifier,
            "generation_tool": description.generationTool}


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


def variable_metadata(fmu_files: dict, name: str) -> tuple[str, str]:
    """Unit and description of the variable ``"component.variable"``, from the model
    description of the component's FMU.

    Parameters
    ----------
    fmu_files : dict
        Component -> ``.fmu`` path.
    name : str

    Returns
    -------
    tuple of str
        ``(unit, description)``; empty strings where the component, its file or the
        variable is not there (figures then show the bare name).
    """
    component, _, variable = name.partition(".")
    path = fmu_files.get(component)
    if path is None or not Path(path).is_file():
        return "", ""
    for v in model_description(path).modelVariables:
        if v.name == variable:
            return unit_of(v), v.description or ""
    return "", ""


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

    def _load(self, path, name: str, slave_class):
        """Read the FMU once (checksum, model description, unzipped copy, all cached by
        checksum) and return its fmpy slave object, not yet instantiated."""
        self.path = Path(path).resolve()
        self.name = name
        self.sha256 = fmu_sha256(self.path)
        self.description = _model_description(self.sha256, str(self.path))
        self.variables = {v.name: v for v in self.description.modelVariables}
        unzipped = _extracted(self.sha256, str(self.path))
        self.logger = FmuLogger()
        return slave_class(guid=self.description.guid, unzipDirectory=unzipped,
                           modelIdentifier=self.description.coSimulation.modelIdentifier,
                           instanceName=name)

    def __init__(self, path, name: str):
        self.slave = self._load(path, name, FMU2Slave)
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

    fmi_version = "2.0"

    def instantiate(self) -> None:
        """``fmi2Instantiate`` with logging on."""
        self.slave.instantiate(loggingOn=True, callbacks=self.logger.callbacks)
        self.component = self.slave.component

    def setup_experiment(self, start_time: float, stop_time: float) -> None:
        self.slave.setupExperiment(None, start_time, stop_time)

    def enter_initialization_mode(self) -> None:
        self.slave.enterInitializationMode()

    def exit_initialization_mode(self) -> None:
        self.slave.exitInitializationMode()

    def integer_reader(self, kind: str):
        """A raw ``get(component, refs, n, address)`` of Integer (or Boolean) values into
        int32 memory at a plain address."""
        getter = self.slave.dll["fmi2GetInteger" if kind == "Integer" else "fmi2GetBoolean"]
        getter.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                           ctypes.c_void_p]
        getter.restype = ctypes.c_int
        return getter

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
            self._free_instance(self.component)
        except Exception:  # noqa: BLE001
            pass
        self.component = None

    def _free_instance(self, component) -> None:
        self.slave.fmi2FreeInstance(component)


# The raw FMI 2.0 signatures the master's loop calls (see coupling.py), and FMI 3.0's.
_VALUES2 = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                            ctypes.c_void_p)
_STEP2 = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                          ctypes.c_int)
_VALUES3 = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                            ctypes.c_void_p, ctypes.c_size_t)
_STEP3 = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                          ctypes.c_bool, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
                          ctypes.c_void_p)


def _raw(function, prototype):
    return prototype(ctypes.cast(function, ctypes.c_void_p).value)


class Fmu3Instance(FmuInstance):
    """One instantiated FMI 3.0 co-simulation FMU behind :class:`FmuInstance`'s interface.

    The master's loop calls FMI 2.0-shaped raw functions; here they are C-callable adapters
    onto ``fmi3SetFloat64``, ``fmi3GetFloat64`` and ``fmi3DoStep`` (about a microsecond more
    per call than a direct one).
    """

    fmi_version = "3.0"

    def __init__(self, path, name: str):
        self.slave = self._load(path, name, FMU3Slave)
        functions = self.slave._functions
        set64 = _raw(functions["fmi3SetFloat64"], _VALUES3)
        get64 = _raw(functions["fmi3GetFloat64"], _VALUES3)
        step3 = _raw(functions["fmi3DoStep"], _STEP3)
        flags = (ctypes.c_bool * 3)()
        last = ctypes.c_double()
        flag_addresses = [ctypes.addressof(flags) + i for i in range(3)]
        last_address = ctypes.addressof(last)
        self._adapters = (
            _VALUES2(lambda c, refs, n, values: set64(c, refs, n, values, n)),
            _VALUES2(lambda c, refs, n, values: get64(c, refs, n, values, n)),
            _STEP2(lambda c, t, dt, no_set: step3(c, t, dt, bool(no_set), *flag_addresses,
                                                  last_address)),
            flags, last)
        self.set_real, self.get_real, self.do_step = self._adapters[:3]
        self._start_stop = (0.0, None)
        self.component = None
        self.initialized = False
        self.fatal = False

    def instantiate(self) -> None:
        """``fmi3InstantiateCoSimulation`` with logging on."""
        logger, name = self.logger, self.name.encode()
        self.slave.instantiate(loggingOn=True, logMessage=lambda _env, status, category,
                               message: logger._log(None, name, status, category, message))
        self.component = self.slave.component

    def set_values(self, values: dict) -> None:
        groups = {"Real": ([], []), "Integer": ([], [])}
        for name, value in values.items():
            variable = self.variables[name]
            if variable.type not in groups:
                raise ValueError(f"{name} is a {variable.type} variable; this master sets "
                                 "Float64 and Int32 variables of FMI 3.0 FMUs")
            refs, vals = groups[variable.type]
            refs.append(variable.valueReference)
            vals.append(int(value) if variable.type == "Integer" else value)
        if groups["Real"][0]:
            self.slave.setFloat64(*groups["Real"])
        if groups["Integer"][0]:
            self.slave.setInt32(*groups["Integer"])

    def setup_experiment(self, start_time: float, stop_time: float) -> None:
        self._start_stop = (start_time, stop_time)

    def enter_initialization_mode(self) -> None:
        start, stop = self._start_stop
        self.slave.enterInitializationMode(startTime=start, stopTime=stop)

    def integer_reader(self, kind: str):
        if kind != "Integer":
            raise ValueError(f"this master records Int32 signals of FMI 3.0 FMUs, not {kind}")
        get32 = _raw(self.slave._functions["fmi3GetInt32"], _VALUES3)
        reader = _VALUES2(lambda c, refs, n, values: get32(c, refs, n, values, n))
        self._adapters += (reader,)
        return reader

    def _free_instance(self, component) -> None:
        self.slave.fmi3FreeInstance(component)


def open_instance(path, name: str) -> FmuInstance:
    """An instance of the FMU at ``path`` for its FMI version (not yet instantiated)."""
    if model_description(path).fmiVersion == "3.0":
        return Fmu3Instance(path, name)
    return FmuInstance(path, name)
