"""Observers of a run: what watches the co-simulation without changing it.

- :class:`Recorder` records the signals: sample 0 is the state after initialisation, then
  one sample every ``record_interval`` (and one at ``stop_time`` if it is off that grid),
  the outputs as they are after the step ending there. Memory is preallocated for exactly
  the recorded samples, so a long run with decimated recording has flat memory. The
  master's loop calls :meth:`Recorder.sample` itself, every ``interval`` steps.
- :class:`ProgressObserver` reports the simulated time to a callable (or a progress bar)
  about :data:`PROGRESS_CHUNKS` times a run.
- :class:`CallTimer` adds up the wall time of every FMI call of the loop, per component
  (the master's timing mode).

The master calls :meth:`Observer.observe` of every observer but the recorder after each
chunk of steps (the steps between two events or progress reports).
"""

from __future__ import annotations

import math
import time as wall_clock

import numpy as np

from passive_arm.engine.coupling import ComponentPlan, Layout, value_refs
from passive_arm.engine.fmi import FmuFailure

PROGRESS_CHUNKS = 200
"""Progress reports per run."""


class Observer:
    """Base of the observers the master calls between chunks of steps."""

    def chunk(self, n_steps: int) -> int | None:
        """The longest chunk of steps this observer wants between two calls (None: any)."""
        return None

    def observe(self, t: float, stop_time: float) -> None:
        """Called after the chunk of steps ending at ``t``."""


class ProgressObserver(Observer):
    """Calls ``report(t, stop_time)`` about :data:`PROGRESS_CHUNKS` times a run."""

    def __init__(self, report):
        self.report = report

    def chunk(self, n_steps):
        return max(1, n_steps // PROGRESS_CHUNKS)

    def observe(self, t, stop_time):
        self.report(t, stop_time)


class CallTimer:
    """Times every FMI call of the loop: :meth:`instrument` wraps the plans' calls, and
    :attr:`seconds` holds the seconds spent per component (slower runs; for profiling)."""

    def __init__(self):
        self.seconds: dict[str, list[float]] = {}

    def instrument(self, plan: ComponentPlan) -> ComponentPlan:
        spent = self.seconds.setdefault(plan.name, [0.0])
        return plan._replace(set_real=_timed(plan.set_real, spent),
                             do_step=_timed(plan.do_step, spent),
                             get_real=_timed(plan.get_real, spent))

    def totals(self) -> dict[str, float]:
        return {name: spent[0] for name, spent in self.seconds.items()}


def _timed(function, seconds: list):
    """``function`` wrapped to add its wall time to ``seconds[0]``."""
    clock = wall_clock.perf_counter

    def timed(*args):
        t0 = clock()
        status = function(*args)
        seconds[0] += clock() - t0
        return status

    return timed


class Recorder:
    """The recorded signals of a run (module docstring).

    Parameters
    ----------
    layout : Layout
        The table the Real signals are copied from.
    n_rows : int
        Samples to preallocate.
    interval : int
        Base steps between two samples.
    """

    def __init__(self, layout: Layout, n_rows: int, interval: int):
        self.layout = layout
        self.interval = interval
        self.width = len(layout.columns)
        self.record = np.zeros((n_rows, self.width))
        self._view = memoryview(self.record.reshape(-1))
        self._copies = self._table_copies()
        self._read_discrete, self.discrete, self.discrete_columns = self._discrete(n_rows)
        self.rows = 0
        self.countdown = interval

    def _table_copies(self):
        """``(first column, end column, table view)`` triples that copy the table into a
        row, merged where both are contiguous (one copy in the usual case)."""
        spans = []
        for col, signal in enumerate(self.layout.columns):
            component, _, variable = signal.partition(".")
            index = self.layout.slot(component, variable)
            if spans and spans[-1][1] == col and spans[-1][3] == index:
                spans[-1][1] += 1
                spans[-1][3] += 1
            else:
                spans.append([col, col + 1, index, index + 1])
        table = memoryview(self.layout.table)
        return tuple((a, b, table[i:j]) for a, b, i, j in spans)

    def _discrete(self, n_rows: int):
        """The Integer/Boolean signals: ``(read, store, columns)``, where ``read(row)``
        reads them with one raw call per component and type straight into row ``row`` of
        ``store`` (int32, one column per signal, ``columns[signal]``); ``read`` is None
        when there are none."""
        groups = {}
        for signal in self.layout.discrete_signals:
            component, _, name = signal.partition(".")
            variable = self.layout.variables[component][name]
            groups.setdefault((component, variable.type), []).append((signal, variable))
        columns, reads = {}, []
        store = np.zeros((n_rows, len(self.layout.discrete_signals)), dtype=np.int32)
        for (component, kind), entries in groups.items():
            instance = self.layout.instances[component]
            # A raw getter taking a plain address, so each row's destination costs no
            # ctypes pointer object (fmi2Boolean is an int too).
            getter = instance.integer_reader(kind)
            first = len(columns)
            for signal, _ in entries:
                columns[signal] = len(columns)
            reads.append((component, instance.component, getter,
                          value_refs([v.valueReference for _, v in entries]), len(entries),
                          store.ctypes.data + 4 * first, f"fmi2Get{kind}"))
        if not reads:
            return None, store, columns
        row_bytes = 4 * store.shape[1]

        def read(row):
            offset = row * row_bytes
            for name, comp, getter, refs, n, address, call in reads:
                if (status := getter(comp, refs, n, address + offset)) > 1:
                    raise FmuFailure(name, call, status, math.nan)

        return read, store, columns

    def sample(self) -> None:
        """Record the current values as the next sample."""
        row = self.rows
        offset = row * self.width
        record = self._view
        for a, b, segment in self._copies:
            record[offset + a:offset + b] = segment
        if self._read_discrete is not None:
            self._read_discrete(row)
        self.rows = row + 1

    def signals(self) -> dict:
        """Signal name -> samples (float arrays), in record order."""
        rows, layout = self.rows, self.layout
        columns = np.ascontiguousarray(self.record[:rows].T)
        out = {}
        for name in layout.signals:
            if name in layout.columns:
                out[name] = columns[layout.columns.index(name)]
            else:
                out[name] = self.discrete[:rows, self.discrete_columns[name]].astype(float)
        return out
