"""The one small framework every passive-arm FMU is built on.

A model declares its FMI variables as data (:class:`Variable`, with unit and description)
and implements four hooks that map them onto a physics or control core from ``plant/`` or
``controller/``:

``create_core()``
    build the core from the parameter values (raise ``ValueError`` naming a bad one);
``step_core(t, dt)``
    read the input attributes, advance the core over ``[t, t + dt]``, write the outputs;
``update_outputs()``
    copy the core's current outputs onto the output attributes;
``core_state()`` / ``restore_core_state(state)``
    the core's hidden state as a JSON-serialisable dict, for FMU state get/set.

Every variable is a plain attribute of the slave, so the cores never see FMI.

Error policy: an exception raised by a hook reaches the importer as ``fmi2Fatal`` and its
text (which names the offending variable) is passed to the importer's logger when the
instance was created with logging on; the instance can still be terminated and freed.
"""

from __future__ import annotations

import atexit
import ctypes
import json
import math
import operator
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Initial

PARAMETER = "parameter"
# The instance's FMI 2.0 states, for the checks of the calls' order.
INSTANTIATED = "instantiated"
INITIALIZATION = "initialization mode"
STEPPING = "step mode"
TERMINATED = "terminated"
FAILED = "error"
# A doStep may start this fraction of its step away from where the last one ended (hosts
# that pass times as integer nanoseconds, or sums of steps, differ in the last bits).
TIME_TOLERANCE = 1e-6
# Keys of an FMU state beside the variables.
STATE_CORE = "core"
STATE_HEADER = "fmu"
STATE_INVALID = "unreadable"
# The tool name of this project's vendor annotations in a modelDescription.xml.
VENDOR_TOOL = "passive-arm"
INITIALIZING_GETTERS = ("get_real", "get_integer", "get_boolean")
INPUT = "input"
OUTPUT = "output"
# Distinct value-reference lists whose checked getters/setters are kept per instance (a
# master uses a few, the same every step); beyond it the cache starts over.
MAX_CACHED_REFERENCE_LISTS = 64

# SI base-unit exponents (FMI 2.0 <BaseUnit>) of every unit the models use.
UNIT_DEFINITIONS: dict[str, dict[str, float]] = {
    "1": {},
    "m": {"m": 1},
    "kg": {"kg": 1},
    "s": {"s": 1},
    "Hz": {"s": -1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "m/s2": {"m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m/A": {"kg": 1, "m": 2, "s": -2, "A": -1},
    "V.s/rad": {"kg": 1, "m": 2, "s": -2, "A": -1, "rad": -1},
    "kg.m2": {"kg": 1, "m": 2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "A": {"A": 1},
    "Ohm": {"kg": 1, "m": 2, "s": -3, "A": -2},
    "H": {"kg": 1, "m": 2, "s": -2, "A": -2},
    "1/s": {"s": -1},
    "1/s2": {"s": -2},
}


_FINALIZING: set[str] = set()


def _forget_repeated_path(resources: str | None) -> None:
    """Keep one entry of this FMU's resources folder in ``sys.path``.

    pythonfmu 0.7.0's library inserts the folder at the front of the host's ``sys.path`` at
    every instantiation and never removes it: a host that instantiates FMUs for hours (a
    sweep worker) would scan an ever longer path on every import. Only later copies are
    dropped; the first one, which the imports use, stays where it is."""
    if not resources:
        return
    first = next((i for i, entry in enumerate(sys.path) if entry == resources), None)
    if first is not None:
        sys.path[first + 1:] = [entry for entry in sys.path[first + 1:] if entry != resources]


def _finalize_at_exit(resources: str | None, identifier: str) -> None:
    """Have the host's interpreter release this FMU library's interpreter helper at exit.

    pythonfmu 0.7.0's library keeps that helper in a static shared_ptr which the C++ exit
    handlers destroy before the library's destructor assigns to it: a write into freed heap
    memory, and the host aborts at exit ("corrupted double-linked list"). The host's atexit
    runs before those handlers; the library's own finalizePythonInterpreter() called there,
    while the static is alive, avoids it. Done once per library, for any Python host.
    """
    if not resources:
        return
    binaries = Path(resources).parent / "binaries"
    for library in sorted(binaries.glob(f"*/{identifier}.*")):
        if str(library) in _FINALIZING:
            return
        try:
            finalize = ctypes.CDLL(str(library)).finalizePythonInterpreter
        except (OSError, AttributeError):
            continue  # another platform's binary, or not a pythonfmu one
        finalize.restype, finalize.argtypes = None, []
        _FINALIZING.add(str(library))
        atexit.register(finalize)
        return


def hold_entry_namespace(namespace: dict) -> None:
    """Take one reference to the namespace of an FMU's entry module; its last line calls this.

    pythonfmu 0.7.0's wrapper, on every fmi2Instantiate, reads the entry module's file, runs
    it again in the module's namespace to find the model class, and then releases that
    namespace once (a reference it borrowed, never took). Run by the same code, this call
    takes the reference the wrapper will drop, so the namespace stays alive however many
    instances are made (without it the second instantiation of an FMU crashes the host).
    """
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))


@dataclass(frozen=True)
class Variable:
    """One FMI scalar variable of a model.

    Parameters
    ----------
    name : str
        FMI name; also the slave attribute that holds the value.
    causality : {"parameter", "input", "output"}
    start : float or int
        Start value (parameters and inputs) or initial value (outputs).
    unit : str, optional
        A key of :data:`UNIT_DEFINITIONS`; ``None`` for Integer variables.
    description : str
    integer : bool
        Integer variable (e.g. a mode switch) instead of Real.
    declared : Parameter, optional
        The core's declaration of a parameter (its allowed range or values).
    """

    name: str
    causality: str
    start: float | int
    unit: str | None = None
    description: str = ""
    integer: bool = False
    declared: Any = None

    def __post_init__(self):
        if self.causality not in (PARAMETER, INPUT, OUTPUT):
            raise ValueError(f"variable {self.name}: unknown causality {self.causality!r}")
        if self.unit is not None and self.unit not in UNIT_DEFINITIONS:
            raise ValueError(f"variable {self.name}: unit {self.unit!r} has no definition")


def parameter(name, start, unit=None, description="", integer=False):
    """Declare a fixed parameter."""
    return Variable(name, PARAMETER, start, unit, description, integer)


def input(name, start, unit=None, description="", integer=False):  # noqa: A001 (FMI word)
    """Declare an input."""
    return Variable(name, INPUT, start, unit, description, integer)


def output(name, unit=None, description="", start=0.0, integer=False):
    """Declare an output."""
    return Variable(name, OUTPUT, start, unit, description, integer)


def parameter_variables(parameters) -> tuple[Variable, ...]:
    """The FMU parameters of a core's declared parameters
    (:class:`passive_arm.plant.parameters.Parameter`)."""
    return tuple(Variable(p.name, PARAMETER, p.default, p.unit, p.description, p.integer, p)
                 for p in parameters)


def input_variables(parameters) -> tuple[Variable, ...]:
    """FMU inputs declared as :class:`passive_arm.plant.parameters.Parameter` (start value,
    unit, meaning and allowed range)."""
    return tuple(Variable(p.name, INPUT, p.default, p.unit, p.description, p.integer, p)
                 for p in parameters)


def actuator_variables(core_class, starts: dict) -> tuple[Variable, ...]:
    """Every variable of an actuator FMU: the core's declared parameters, the actuator
    interface's inputs (start values from ``starts``, else 0) and outputs."""
    return (*parameter_variables(core_class.parameters),
            *(input(s.name, starts.get(s.name, 0.0), s.unit, s.description)
              for s in core_class.inputs()),
            *(output(s.name, s.unit, s.description) for s in core_class.outputs()))


def sensor_variables(core_class, starts: dict) -> tuple[Variable, ...]:
    """Every variable of a sensor FMU: the core's declared parameters, the sensor
    interface's inputs (start values from ``starts``, else 0) and outputs."""
    return (*parameter_variables(core_class.parameters),
            *(input(s.name, starts.get(s.name, 0.0), s.unit, s.description)
              for s in core_class.inputs()),
            *(output(s.name, s.unit, s.description) for s in core_class.outputs()))


class CoreSlave(Fmi2Slave):
    """Base class of every passive-arm FMU: declared variables mapped onto a core.

    Subclasses set :attr:`variables` (and usually ``description``, ``default_experiment``
    and :attr:`runtime_requirements`) and implement the hooks of the module docstring.
    """

    variables: ClassVar[tuple[Variable, ...]] = ()
    # Every FMU carries all of plant/ and controller/; plant.actuators imports scipy and
    # python-control (which also pulls matplotlib), so an FMU that imports it needs them.
    runtime_requirements: ClassVar[tuple[str, ...]] = ("numpy>=1.26", "scipy>=1.10",
                                                       "control>=0.10")
    author = "passive-arm developers"
    license = "MIT"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        _finalize_at_exit(kwargs.get("resources"), type(self).__name__)
        _forget_repeated_path(kwargs.get("resources"))
        self.core = None
        self.start_time = 0.0
        self._state = INSTANTIATED
        self._time = 0.0
        # value reference -> attribute name of the declared variables (fast get/set).
        self._declared = {}
        self._real_reads, self._integer_reads, self._real_writes = {}, {}, {}
        self._causality = {var.name: var.causality for var in self.variables}
        for var in self.variables:
            setattr(self, var.name, var.start)
            fmi_variable = self._fmi_variable(var)
            self.register_variable(fmi_variable)
            self._declared[fmi_variable.value_reference] = var.name
        self._fixed = {vr for vr, name in self._declared.items()
                       if self._causality[name] == PARAMETER}

    @staticmethod
    def _fmi_variable(var: Variable):
        kind = Integer if var.integer else Real
        if var.causality == PARAMETER:
            return kind(var.name, causality=Fmi2Causality.parameter,
                        variability=Fmi2Variability.fixed, description=var.description)
        variability = Fmi2Variability.discrete if var.integer else Fmi2Variability.continuous
        if var.causality == INPUT:
            return kind(var.name, causality=Fmi2Causality.input,
                        variability=variability, description=var.description)
        # Outputs are exact at initialisation: exit_initialization_mode computes them.
        return kind(var.name, causality=Fmi2Causality.output, variability=variability,
                    initial=Fmi2Initial.exact, description=var.description)

    # -- hooks ---------------------------------------------------------------------------
    def create_core(self) -> None:
        raise NotImplementedError

    def step_core(self, current_time: float, step_size: float) -> None:
        raise NotImplementedError

    def update_outputs(self) -> None:
        raise NotImplementedError

    def core_state(self) -> dict[str, Any]:
        """The core's hidden state; every core of this project has ``get_state()``."""
        return self.core.get_state()

    def restore_core_state(self, state: dict[str, Any]) -> None:
        self.core.set_state(state)

    # -- helpers for the hooks -----------------------------------------------------------
    def values(self, causality: str) -> dict[str, float | int]:
        """Current values of the variables of one causality, by name."""
        return {v.name: getattr(self, v.name) for v in self.variables
                if v.causality == causality}

    def check_declared(self) -> None:
        """Raise ``ValueError`` naming the first variable outside its declared range (the
        FMU's own check, for hosts that do not honour min/max)."""
        for var in self.variables:
            if var.declared is not None:
                var.declared.check(getattr(self, var.name), self.modelName)

    def check_finite(self, causality: str) -> None:
        """Raise ``ValueError`` naming the first non-finite variable of a causality."""
        for var in self.variables:
            if var.causality == causality:
                value = getattr(self, var.name)
                if not math.isfinite(value):
                    raise ValueError(f"{self.modelName}: {var.causality} {var.name} = "
                                     f"{value!r} is not finite")

    # -- FMI value access ----------------------------------------------------------------
    # pythonfmu looks every value reference up and calls a lambda per value, on every call
    # (about 0.4 us a value). A master reads and writes the same references every step, so
    # the first call with a list of references goes through pythonfmu's own checks (same
    # errors for an unknown reference or a wrong type); once it succeeded, the list maps to
    # one attribute getter (or the names to set), used from then on.
    #
    # Every method the wrapper calls catches what it raises to balance the wrapper's extra
    # release (:meth:`_fail`); the try blocks cost nothing while nothing is raised.
    def get_real(self, vrs):
        try:
            read = self._real_reads.get(tuple(vrs))
            if read is None:
                return self._checked_read(self._real_reads, Fmi2Slave.get_real, vrs)
            return list(map(float, read(self)))
        except BaseException as error:
            raise self._fail("fmi2GetReal", error) from None

    def get_integer(self, vrs):
        try:
            read = self._integer_reads.get(tuple(vrs))
            if read is None:
                return self._checked_read(self._integer_reads, Fmi2Slave.get_integer, vrs)
            return list(map(int, read(self)))
        except BaseException as error:
            raise self._fail("fmi2GetInteger", error) from None

    def set_real(self, vrs, values):
        try:
            names = self._real_writes.get(tuple(vrs))
            if names is None:
                self._check_settable(vrs)
                Fmi2Slave.set_real(self, vrs, values)
                # Only lists of inputs are cached: a fixed parameter is checked every time.
                if self._fixed.isdisjoint(vrs):
                    self._remember(self._real_writes, vrs, self._declared_names(vrs))
                return
            for name, value in zip(names, values):
                setattr(self, name, value)
        except BaseException as error:
            raise self._fail("fmi2SetReal", error) from None

    def set_integer(self, vrs, values):
        try:
            self._check_settable(vrs)
            for vr, value in zip(vrs, values):
                if isinstance(value, float) or not -2**31 <= value < 2**31:
                    raise ValueError(f"value {value!r} for {self._name_of(vr)} is not an "
                                     "FMI Integer")
            Fmi2Slave.set_integer(self, vrs, values)
        except BaseException as error:
            raise self._fail("fmi2SetInteger", error) from None

    def get_boolean(self, vrs):
        try:
            self._check_known(vrs)
            return Fmi2Slave.get_boolean(self, vrs)
        except BaseException as error:
            raise self._fail("fmi2GetBoolean", error) from None

    def set_boolean(self, vrs, values):
        try:
            self._check_settable(vrs)
            Fmi2Slave.set_boolean(self, vrs, values)
        except BaseException as error:
            raise self._fail("fmi2SetBoolean", error) from None

    def get_string(self, vrs):
        try:
            self._check_known(vrs)
            return Fmi2Slave.get_string(self, vrs)
        except BaseException as error:
            raise self._fail("fmi2GetString", error) from None

    def set_string(self, vrs, values):
        try:
            self._check_settable(vrs)
            Fmi2Slave.set_string(self, vrs, values)
        except BaseException as error:
            raise self._fail("fmi2SetString", error) from None

    def _name_of(self, vr) -> str:
        name = self._declared.get(vr)
        return name if name is not None else f"value reference {vr!r}"

    def _check_known(self, vrs):
        for vr in vrs:
            if vr not in self.vars:
                raise KeyError(f"{self.modelName}: no variable has value reference {vr!r}")

    def _check_settable(self, vrs):
        """Raise naming the first reference that is unknown, or a fixed parameter once
        initialisation is over (FMI 2.0 allows setting it only before), or anything after
        terminate."""
        self._check_known(vrs)
        state = self._state
        for vr in vrs:
            if state is TERMINATED or state is FAILED:
                raise RuntimeError(f"{self.modelName}: {self._name_of(vr)} cannot be set "
                                   f"after {state}")
            if state is STEPPING and vr in self._fixed:
                raise RuntimeError(f"{self.modelName}: parameter {self._name_of(vr)} is "
                                   "fixed: it can be set only before "
                                   "fmi2ExitInitializationMode")

    def _declared_names(self, vrs):
        """Attribute names of the references, or None if one is not a declared variable
        (e.g. registered by a subclass with its own getter)."""
        names = tuple(self._declared.get(vr) for vr in vrs)
        return None if None in names else names

    def _checked_read(self, cache, get, vrs):
        self._check_known(vrs)
        values = get(self, vrs)
        names = self._declared_names(vrs)
        if names is not None:
            if len(names) == 1:
                one = operator.attrgetter(names[0])
                self._remember(cache, vrs, lambda slave: (one(slave),))
            else:
                self._remember(cache, vrs, operator.attrgetter(*names) if names
                               else lambda slave: ())
        return values

    @staticmethod
    def _remember(cache, vrs, value):
        if value is None:
            return
        if len(cache) >= MAX_CACHED_REFERENCE_LISTS:
            cache.clear()
        cache[tuple(vrs)] = value

    # -- FMI -----------------------------------------------------------------------------
    def _require(self, call: str, *states) -> None:
        if self._state not in states:
            raise RuntimeError(f"{self.modelName}: {call} is not allowed in state "
                               f"{self._state} (allowed in: {', '.join(states)})")

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        try:
            self._require("fmi2SetupExperiment", INSTANTIATED)
            if not math.isfinite(start_time):
                raise ValueError(f"{self.modelName}: start time {start_time!r} is not "
                                 "finite")
            self.start_time = self._time = float(start_time)
        except BaseException as error:
            raise self._fail("fmi2SetupExperiment", error) from None

    def enter_initialization_mode(self):
        try:
            self._require("fmi2EnterInitializationMode", INSTANTIATED)
        except BaseException as error:
            raise self._fail("fmi2EnterInitializationMode", error) from None
        self._state = INITIALIZATION
        # FMI 2.0 lets an importer read outputs in initialization mode, and libcosim and
        # fmpy's container FMU do, to pass initial values along connections before
        # exitInitializationMode. pythonfmu computes nothing on a get, so until
        # initialization ends a get first rebuilds the core from the parameters and inputs
        # set so far. The getters are bound on the instance, so step-mode gets cost nothing.
        for name in INITIALIZING_GETTERS:
            setattr(self, name, self._initializing_getter(getattr(type(self), name)))

    def _initializing_getter(self, get):
        def initializing_get(vrs):
            try:
                self.check_finite(PARAMETER)
                self.check_finite(INPUT)
                self.create_core()
                self.update_outputs()
            except ValueError:
                # Values may be half set while initializing; exitInitializationMode
                # raises the definitive error naming the bad one.
                pass
            return get(self, vrs)

        return initializing_get

    def exit_initialization_mode(self):
        for name in INITIALIZING_GETTERS:
            self.__dict__.pop(name, None)
        try:
            self._require("fmi2ExitInitializationMode", INITIALIZATION)
            self.check_finite(PARAMETER)
            self.check_finite(INPUT)
            self.check_declared()
            self.create_core()
            self.update_outputs()
        except BaseException as error:
            raise self._fail("fmi2ExitInitializationMode", error) from None
        self._state = STEPPING

    def do_step(self, current_time, step_size):
        try:
            if self._state is not STEPPING:
                self._require("fmi2DoStep", STEPPING)
            if abs(current_time - self._time) > TIME_TOLERANCE * max(step_size, 1e-300):
                raise ValueError(f"{self.modelName}: fmi2DoStep at t = {current_time!r} s, "
                                 f"but the instance is at t = {self._time!r} s (FMI 2.0: "
                                 "a step starts where the last one ended, or at a restored "
                                 "state's time)")
            if not (step_size > 0.0 and math.isfinite(step_size)):
                raise ValueError(f"{self.modelName}: fmi2DoStep with communication step "
                                 f"{step_size!r} s; it must be finite and > 0")
            self.step_core(current_time, step_size)
        except BaseException as error:
            raise self._fail("fmi2DoStep", error) from None
        self._time = current_time + step_size
        return True

    def terminate(self):
        try:
            # After an error FMI 2.0 allows fmi2Terminate (pythonfmu reports every error
            # as fmi2Fatal, which strictly allows only fmi2FreeInstance; accepting it is
            # the lenient reading).
            self._require("fmi2Terminate", STEPPING, INITIALIZATION, FAILED)
        except BaseException as error:
            raise self._fail("fmi2Terminate", error) from None
        self._leave(TERMINATED)

    def _leave(self, state: str) -> None:
        """Enter a state that accepts no more values: later sets take the checked path."""
        self._state = state
        self._real_writes.clear()

    def _fail(self, call: str, error: BaseException) -> BaseException:
        """The exception to raise out of an FMI call, after balancing pythonfmu's release.

        pythonfmu 0.7.0's C wrapper releases its references to the slave class, the
        instance and its log queue when a call raises (handle_py_exception ->
        cleanPyObject) and again when the instance is freed: one release too many, which
        frees live objects and, after a few failed calls, crashes the host process. One
        extra reference each, taken on every raise, balances it. The instance is then in
        the error state (FMI 2.0: fmi2Fatal): further calls but getters are refused.
        """
        for obj in (type(self), self, self.log_queue):
            ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))
        self._leave(FAILED if self._state is not TERMINATED else TERMINATED)
        if isinstance(error, (ValueError, RuntimeError, KeyError, TypeError)):
            return error
        # Anything else (an interruption, a bug) reaches the host as a plain error naming
        # the call: its text is what the host's log shows.
        return RuntimeError(f"{self.modelName}: {call} failed: {type(error).__name__}: "
                            f"{error}")

    # -- FMU state -----------------------------------------------------------------------
    def _get_fmu_state(self):
        try:
            state = {v.name: getattr(self, v.name) for v in self.variables}
            state[STATE_CORE] = self.core_state() if self.core is not None else None
            state[STATE_HEADER] = {"model": self.modelName, "fmi_state": self._state,
                                   "time": self._time}
            # The JSON round trip copies (the host keeps the dict while the model moves
            # on) and proves the state serialisable.
            return json.loads(json.dumps(state))
        except BaseException as error:
            raise self._fail("fmi2GetFMUstate", error) from None

    def _set_fmu_state(self, state):
        try:
            state = self._checked_state(state)
            header, core_state = state.pop(STATE_HEADER), state.pop(STATE_CORE)
            for name, value in state.items():
                setattr(self, name, value)
            if core_state is not None:
                if self.core is None:
                    self.create_core()
                self.restore_core_state(core_state)
            self._state, self._time = header["fmi_state"], float(header["time"])
        except BaseException as error:
            raise self._fail("fmi2SetFMUstate", error) from None

    def _checked_state(self, state) -> dict:
        """A copy of a state to restore, or ValueError saying why it is not one of this
        model's."""
        if isinstance(state, dict) and STATE_INVALID in state:
            raise ValueError(f"{self.modelName}: the FMU state to restore could not be "
                             f"read: {state[STATE_INVALID]}")
        names = {v.name for v in self.variables}
        if not isinstance(state, dict) or not isinstance(state.get(STATE_HEADER), dict) \
                or state[STATE_HEADER].get("model") != self.modelName \
                or set(state) != names | {STATE_CORE, STATE_HEADER}:
            raise ValueError(f"{self.modelName}: the FMU state to restore is not a state "
                             "of this model")
        if state[STATE_HEADER].get("fmi_state") not in (INITIALIZATION, STEPPING):
            raise ValueError(f"{self.modelName}: the FMU state to restore was saved in "
                             f"state {state[STATE_HEADER].get('fmi_state')!r}")
        return json.loads(json.dumps(state))

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        # Called on the class (no instance to balance a raise with): never raises; bytes
        # that cannot be read back are rejected by the restore.
        try:
            return json.dumps(state).encode("utf-8")
        except BaseException:  # noqa: BLE001
            return b""

    @staticmethod
    def _fmu_state_from_bytes(data: bytes) -> dict:
        try:
            return json.loads(bytes(data).decode("utf-8"))
        except BaseException as error:  # noqa: BLE001 - rejected by _set_fmu_state
            return {STATE_INVALID: f"{type(error).__name__}: {error}"}

    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:
        options = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True,
                   **model_options}
        root = super().to_xml(options)
        units = sorted({v.unit for v in self.variables if v.unit is not None})
        if units:
            definitions = Element("UnitDefinitions")
            for unit in units:
                SubElement(SubElement(definitions, "Unit", name=unit), "BaseUnit",
                           {k: str(e) for k, e in UNIT_DEFINITIONS[unit].items()})
            # The schema wants UnitDefinitions right after the CoSimulation element.
            root.insert(1, definitions)
        by_name = {v.name: v for v in self.variables}
        open_below = []
        for scalar in root.find("ModelVariables"):
            var = by_name.get(scalar.get("name"))
            if var is None:
                continue
            element = scalar.find("Integer" if var.integer else "Real")
            if var.unit is not None:
                element.set("unit", var.unit)
            declared = var.declared
            if declared is not None:
                low, high = ((min(declared.allowed), max(declared.allowed))
                             if declared.choices is not None
                             else (declared.low, declared.high))
                for attribute, bound in (("min", low), ("max", high)):
                    if math.isfinite(bound):
                        element.set(attribute, repr(int(bound) if var.integer
                                                    else float(bound)))
                if declared.low_open:
                    open_below.append(var.name)
        if open_below:
            # FMI's min is inclusive: which minima the value must stay strictly above is
            # said here, for hosts (ours) that check values before they instantiate.
            vendor = Element("VendorAnnotations")
            # FMI 2.0's schema allows one element of any content in a Tool.
            ranges = SubElement(SubElement(vendor, "Tool", name=VENDOR_TOOL), "Ranges")
            for name in open_below:
                SubElement(ranges, "ExclusiveMinimum", variable=name)
            root.insert(list(root).index(root.find("ModelVariables")), vendor)
        return root


class ActuatorSlave(CoreSlave):
    """Base of the actuator FMUs, which share one interface so a scenario swaps them by name.

    A subclass sets :attr:`core_class` (a :class:`passive_arm.plant.actuators.base.Actuator`)
    and ``variables = actuator_variables(core_class, starts)``; the core is built from its
    declared parameters and stepped on the interface's inputs and outputs.
    """

    core_class: ClassVar[type]

    def create_core(self):
        cls = self.core_class
        self.core = cls.from_values({p.name: getattr(self, p.name) for p in cls.parameters})
        self.core.initialize(self.command, self.omega, self.q)

    def step_core(self, t, dt):
        self.core.step(t, dt, self.command, self.omega, self.q)
        self.update_outputs()

    def update_outputs(self):
        core = self.core
        self.tau, self.current = core.tau, core.current
        self.voltage, self.power = core.voltage, core.power


class SensorSlave(CoreSlave):
    """Base of the sensor FMUs, which share one interface so a scenario swaps them by name.

    A subclass sets :attr:`core_class` (a :class:`passive_arm.plant.sensors.base.Sensor`)
    and ``variables = sensor_variables(core_class, starts)``; the core is built from its
    declared parameters and sampled on the interface's inputs at the start of each step.
    """

    core_class: ClassVar[type]

    def create_core(self):
        cls = self.core_class
        self.core = cls.from_values({p.name: getattr(self, p.name) for p in cls.parameters})
        self.core.initialize((self.q1, self.q2, self.q3), (self.qd1, self.qd2, self.qd3))

    def step_core(self, t, dt):
        self.core.step(t, dt, (self.q1, self.q2, self.q3), (self.qd1, self.qd2, self.qd3))
        self.update_outputs()

    def update_outputs(self):
        (self.q1_meas, self.q2_meas, self.q3_meas,
         self.qd1_meas, self.qd2_meas, self.qd3_meas) = self.core.measured
