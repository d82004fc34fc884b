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
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Initial

PARAMETER = "parameter"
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


def actuator_variables(core_class, starts: dict) -> tuple[Variable, ...]:
    """Every variable of an actuator FMU: the core's declared parameters, the actuator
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
        self.core = None
        self.start_time = 0.0
        # value reference -> attribute name of the declared variables (fast get/set).
        self._declared = {}
        self._real_reads, self._integer_reads, self._real_writes = {}, {}, {}
        for var in self.variables:
            setattr(self, var.name, var.start)
            fmi_variable = self._fmi_variable(var)
            self.register_variable(fmi_variable)
            self._declared[fmi_variable.value_reference] = var.name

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
    def get_real(self, vrs):
        read = self._real_reads.get(tuple(vrs))
        if read is None:
            return self._checked_read(self._real_reads, Fmi2Slave.get_real, vrs)
        return list(map(float, read(self)))

    def get_integer(self, vrs):
        read = self._integer_reads.get(tuple(vrs))
        if read is None:
            return self._checked_read(self._integer_reads, Fmi2Slave.get_integer, vrs)
        return list(map(int, read(self)))

    def set_real(self, vrs, values):
        names = self._real_writes.get(tuple(vrs))
        if names is None:
            Fmi2Slave.set_real(self, vrs, values)
            self._remember(self._real_writes, vrs, self._declared_names(vrs))
            return
        for name, value in zip(names, values):
            setattr(self, name, value)

    def _declared_names(self, vrs):
        """Attribute names of the references, or None if one is not a declared variable
        (e.g. registered by a subclass with its own getter)."""
        names = tuple(self._declared.get(vr) for vr in vrs)
        return None if None in names else names

    def _checked_read(self, cache, get, vrs):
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
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.start_time = start_time

    def enter_initialization_mode(self):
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
            self.check_finite(PARAMETER)
            self.check_finite(INPUT)
            self.create_core()
            self.update_outputs()
        except Exception:
            self._pin_after_error()
            raise

    def do_step(self, current_time, step_size):
        try:
            self.step_core(current_time, step_size)
        except Exception:
            self._pin_after_error()
            raise
        return True

    def _pin_after_error(self):
        # pythonfmu 0.7.0's C wrapper releases its references to the slave class, the
        # instance and its log queue when a call raises (handle_py_exception ->
        # cleanPyObject) and again when the instance is freed: one release too many, which
        # frees live objects and, after a few failed instances, crashes the host process.
        # One extra reference each, taken when a hook raises, balances it.
        for obj in (type(self), self, self.log_queue):
            ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))

    def _get_fmu_state(self):
        state = {v.name: getattr(self, v.name) for v in self.variables}
        state["core"] = self.core_state() if self.core is not None else None
        # The JSON round trip copies (the host keeps the dict while the model moves on) and
        # proves the state serialisable.
        return json.loads(json.dumps(state))

    def _set_fmu_state(self, state):
        state = json.loads(json.dumps(state))
        core_state = state.pop("core")
        for name, value in state.items():
            setattr(self, name, value)
        if core_state is not None:
            if self.core is None:
                self.create_core()
            self.restore_core_state(core_state)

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
        for scalar in root.find("ModelVariables"):
            var = by_name.get(scalar.get("name"))
            if var is not None and var.unit is not None:
                scalar.find("Real").set("unit", var.unit)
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
