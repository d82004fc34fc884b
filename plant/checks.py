"""Checks of parameter values: a ``ValueError`` that names the parameter and its value."""

from __future__ import annotations

import math


def _named(name: str, owner: str | None) -> str:
    return f"{owner}: {name}" if owner else name


def positive(name: str, value: float, owner: str | None = None) -> float:
    """``value`` as a float; ``ValueError`` naming ``name`` unless finite and > 0."""
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{_named(name, owner)} = {value!r} must be finite and > 0")
    return value


def non_negative(name: str, value: float, owner: str | None = None) -> float:
    """``value`` as a float; ``ValueError`` naming ``name`` unless finite and >= 0."""
    value = float(value)
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"{_named(name, owner)} = {value!r} must be finite and >= 0")
    return value
