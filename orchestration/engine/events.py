"""Timed events: what changes the co-simulation from outside its connections.

An event at time ``t_e`` sets its inputs once, before the first step that starts at or
after ``t_e`` (events within :data:`EVENT_TIME_TOL` of a step before a grid point fire at
that point).
"""

from __future__ import annotations

import math

from fmpy.fmi1 import FMICallException

from passive_arm.engine.fmi import FmuFailure

EVENT_TIME_TOL = 1e-9
"""Fraction of a step before a grid point within which an event fires at that point."""


def event_step(time: float, step: float) -> int:
    """The base step before which an event at ``time`` fires."""
    return math.ceil(time / step - EVENT_TIME_TOL)


class TimedEvents:
    """The scenario's events, applied to the FMU instances as the run reaches them.

    Parameters
    ----------
    events : list of Event
        Sorted by time.
    step : float
        The base communication step (s).
    instances : dict
        Component name -> :class:`~passive_arm.engine.fmi.FmuInstance`.
    """

    def __init__(self, events, step: float, instances: dict):
        self.step = step
        self.instances = instances
        self.pending = [(event_step(e.time, step), e) for e in events]

    def next_step(self, default: int) -> int:
        """The base step of the next event (``default`` when none is left)."""
        return self.pending[0][0] if self.pending else default

    def apply_due(self, k: int) -> None:
        """Apply every event due before step ``k``."""
        while self.pending and self.pending[0][0] <= k:
            self._apply(self.pending.pop(0)[1], k * self.step)

    def _apply(self, event, t: float) -> None:
        by_component = {}
        for endpoint, value in event.values.items():
            component, _, variable = endpoint.partition(".")
            by_component.setdefault(component, {})[variable] = value
        for component, values in by_component.items():
            try:
                self.instances[component].set_values(values)
            except FMICallException as exc:
                raise FmuFailure(component, "fmi2Set* (event)", exc.status, t) from None
            except Exception as exc:  # noqa: BLE001
                raise FmuFailure(component, "fmi2Set* (event)", None, t,
                                 detail=str(exc)) from None
