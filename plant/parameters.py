"""Declared parameters: a model's parameter with its name, default, unit, meaning and the
range its value must lie in, written once and read by everything that exposes it (the FMU
variables, the cores' checks, the command line's listing).

A parameter set that is a value object (:class:`~passive_arm.plant.arm.ArmParameters`,
:class:`~passive_arm.plant.actuators.motor.MotorParameters`) declares each field with
:func:`declared`; a class with a ``parameters`` tuple (the sliding laws) lists
:class:`Parameter` objects made with :meth:`Parameter.positive`, ``non_negative``,
``finite``, ``bounded`` or ``choice``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

METADATA_KEY = "parameter"


class Parameter(NamedTuple):
    """One declared scalar parameter.

    Attributes
    ----------
    name : str
    default : float or int
    unit : str or None
        SI unit (FMI notation: ``N.m``, ``rad/s2``), None for an enumeration.
    description : str
    low, high : float
        Allowed range; ``-inf``/``inf`` when unbounded on that side.
    low_open : bool
        The value must be strictly above ``low`` (e.g. a mass: > 0).
    choices : tuple of str, optional
        An enumeration: the value is an integer index into ``choices`` (its meanings), or
        one of ``choice_values`` when given.
    choice_values : tuple of int, optional
        The integers of an enumeration whose values are not 0, 1, 2...
    whole : bool
        An integer in ``[low, high]`` (e.g. a seed), not an enumeration.
    """

    name: str
    default: float | int
    unit: str | None
    description: str
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    choices: tuple[str, ...] | None = None
    choice_values: tuple[int, ...] | None = None
    whole: bool = False

    @property
    def integer(self) -> bool:
        """An enumeration or a whole number (an FMI Integer)."""
        return self.whole or self.choices is not None

    @property
    def allowed(self) -> tuple[int, ...]:
        """The integer values of an enumeration."""
        return self.choice_values or tuple(range(len(self.choices or ())))

    def range_text(self) -> str:
        """The allowed values in words, e.g. ``> 0``, ``in [0, 1]``, ``0 CSMC, 1 ...``."""
        if self.choices is not None:
            return ", ".join(f"{v} {c}" for v, c in zip(self.allowed, self.choices))
        if self.whole:
            return f"an integer in [{self.low:g}, {self.high:g}]"
        low_bounded, high_bounded = math.isfinite(self.low), math.isfinite(self.high)
        if low_bounded and high_bounded:
            return f"in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}]"
        if low_bounded:
            return f"{'>' if self.low_open else '>='} {self.low:g}"
        if high_bounded:
            return f"<= {self.high:g}"
        return "finite"

    @classmethod
    def positive(cls, name, default, unit, description) -> "Parameter":
        """A parameter that must be finite and > 0."""
        return cls(name, default, unit, description, low=0.0, low_open=True)

    @classmethod
    def non_negative(cls, name, default, unit, description) -> "Parameter":
        """A parameter that must be finite and >= 0."""
        return cls(name, default, unit, description, low=0.0)

    @classmethod
    def finite(cls, name, default, unit, description) -> "Parameter":
        """A parameter that must be finite."""
        return cls(name, default, unit, description)

    @classmethod
    def bounded(cls, name, default, unit, description, low, high,
                low_open=False) -> "Parameter":
        """A parameter in ``[low, high]`` (``(low, high]`` with ``low_open``)."""
        return cls(name, default, unit, description, low=low, high=high, low_open=low_open)

    @classmethod
    def whole_number(cls, name, default, description, low, high) -> "Parameter":
        """An integer in ``[low, high]``."""
        return cls(name, default, None, description, low=low, high=high, whole=True)

    @classmethod
    def choice(cls, name, default, choices, description, values=None) -> "Parameter":
        """An enumeration: one of ``choices`` (meanings), stored as its integer."""
        return cls(name, default, None, description, choices=tuple(choices),
                   choice_values=None if values is None else tuple(values))

    def check(self, value, owner: str | None = None):
        """``value`` as the parameter's type; ``ValueError`` naming the parameter, the
        value and the allowed range when it is outside it."""
        where = f"{owner}: {self.name}" if owner else self.name
        if self.whole:
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not float(value).is_integer() or not self.low <= value <= self.high:
                raise ValueError(f"{where} = {value!r} must be {self.range_text()}")
            return int(value)
        if self.choices is not None:
            if value in self.choices:  # given by meaning, e.g. law = "afsc"
                return self.allowed[self.choices.index(value)]
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or value not in self.allowed:
                raise ValueError(f"{where} = {value!r} is unknown; allowed: "
                                 f"{self.range_text()}")
            return int(value)
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"{where} = {number!r} is not finite (allowed: "
                             f"{self.range_text()})")
        if not ((number > self.low if self.low_open else number >= self.low)
                and number <= self.high):
            raise ValueError(f"{where} = {number!r} must be {self.range_text()}")
        return number


def indexed(make, name, defaults, unit, description, labels=None) -> tuple[Parameter, ...]:
    """``name_1 .. name_n`` made by ``make`` (e.g. :meth:`Parameter.finite`); ``{label}``
    in the description is each element's label (``labels``) or index."""
    labels = labels or [str(i) for i in range(1, len(defaults) + 1)]
    return tuple(make(f"{name}_{i}", default, unit, description.format(label=label))
                 for i, (default, label) in enumerate(zip(defaults, labels), start=1))


def declared(parameter_kind, default, unit, description, **range_):
    """A dataclass field declaring its parameter: ``x: float = declared(Parameter.positive,
    1.0, "m", "length")``; :func:`parameters_of` reads them back."""
    spec = parameter_kind("", default, unit, description, **range_)
    return dataclasses.field(default=default, metadata={METADATA_KEY: spec})


def parameters_of(value_class) -> tuple[Parameter, ...]:
    """The declared parameters of a dataclass, in field order, named as the fields."""
    return tuple(f.metadata[METADATA_KEY]._replace(name=f.name)
                 for f in dataclasses.fields(value_class) if METADATA_KEY in f.metadata)


def check_fields(instance) -> None:
    """Check every declared field of a dataclass instance (its ``__post_init__``)."""
    owner = type(instance).__name__
    for parameter in parameters_of(type(instance)):
        parameter.check(getattr(instance, parameter.name), owner)


def with_prefix(parameters, prefix: str, description_prefix: str = "") -> tuple[Parameter, ...]:
    """The same parameters under ``prefix + name`` (e.g. the controller's nominal motor)."""
    return tuple(p._replace(name=prefix + p.name, description=description_prefix + p.description)
                 for p in parameters)


def defaults(parameters) -> dict:
    """Name -> default of each parameter."""
    return {p.name: p.default for p in parameters}


def checked(parameters, values: dict, owner: str | None = None) -> dict:
    """Every parameter's value (``values`` over the defaults), each checked; a name in
    ``values`` that is no parameter is an error naming it."""
    known = {p.name: p for p in parameters}
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ValueError(f"{owner + ': ' if owner else ''}unknown parameter(s) {unknown}; "
                         f"known: {sorted(known)}")
    return {name: p.check(values.get(name, p.default), owner) for name, p in known.items()}
