"""How the components exchange values: where every value lives, each component's plan, and
the coupling schemes that step them (the master's algorithm).

Every FMU's outputs are read with one ``fmi2GetReal`` per step straight into one table (a
numpy array shared with ctypes) that serves both the connections and the recording; an
input fed by a single source reads its values straight from that source's part of the
table (no copy). A :class:`ComponentPlan` holds what a step of one component needs: the
raw ctypes FMI functions, prebuilt value-reference arrays and addresses into the table.

Schemes (:data:`SCHEMES`), for the components stepping at ``t_k``:

- Gauss-Seidel: in the scenario's order; each one's inputs are set from the latest outputs
  just before it steps, so a component sees the outputs its predecessors computed for
  ``t_{k+1}`` (``controller -> actuator -> plant``: the plant steps with the command
  computed from its state at ``t_k``).
- Jacobi: every component gets its inputs from the outputs at ``t_k``, all step, then the
  outputs are exchanged.

A status worse than fmi2Warning, or a NaN/inf in the values read from an FMU, raises
:class:`~passive_arm.engine.fmi.FmuFailure`.
"""

from __future__ import annotations

import ctypes
import math
from typing import NamedTuple

import numpy as np

from passive_arm.engine.fmi import FmuFailure
from passive_arm.engine.system import recorded_signals

# The loop calls fmi2SetReal/GetReal/DoStep through prototypes taking plain addresses (int):
# ctypes passes an int as a void* faster than it type-checks a pointer or array object
# (about 0.4 us a call, 6 calls a step in the paper scenario).
_VALUES_CALL = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p,
                                ctypes.c_size_t, ctypes.c_void_p)
_STEP_CALL = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double,
                              ctypes.c_double, ctypes.c_int)


class ComponentPlan(NamedTuple):
    """Everything one step of one component needs, prepared once per run.

    The coupling schemes unpack it in field order (the fastest access in the loop)."""

    name: str
    """The component's name in the scenario."""
    component: int
    """The FMI instance pointer."""
    set_real: object
    """Raw ``fmi2SetReal(component, refs, n, values)`` taking addresses."""
    in_refs: int
    """Address of the input value-reference array."""
    n_in: int
    in_values: int
    """Address of the input values (in the table, or the gather buffer)."""
    gathers: tuple
    """``(buffer view, index, table view, index)`` copies filling the gather buffer (an
    input fed by several sources); empty when the inputs are read in place."""
    do_step: object
    """Raw ``fmi2DoStep(component, t, dt, noSetFMUStatePriorToCurrentPoint)``."""
    step: float
    """The component's communication step (s): its step multiple times the base step."""
    get_real: object
    """Raw ``fmi2GetReal`` taking addresses."""
    out_refs: int
    n_out: int
    out_values: int
    """Address of the component's part of the table."""
    out_view: memoryview
    """The component's part of the table (for the finite check)."""
    warnings: list
    """``[count]`` of the calls that returned fmi2Warning."""


def _address(array: np.ndarray, offset: int = 0) -> int:
    """Address of ``array[offset]`` (a float64 array)."""
    return array.ctypes.data + 8 * offset


def value_refs(refs) -> ctypes.Array:
    return (ctypes.c_uint * len(refs))(*refs)


def _by_address(function, prototype):
    """The raw ctypes ``function`` called through ``prototype``."""
    return prototype(ctypes.cast(function, ctypes.c_void_p).value)


class Layout:
    """Where every value lives: the table, each component's reads and writes, the recorded
    columns. Built once per run from the scenario and the model descriptions."""

    def __init__(self, scenario, variables: dict, instances: dict):
        names = list(scenario.components)
        self.signals = recorded_signals(scenario, variables)
        real_signals = [s for s in self.signals if self.variable(variables, s).type == "Real"]
        self.discrete_signals = [s for s in self.signals if s not in real_signals]
        sources = {n: [s.partition(".")[2] for s in real_signals if s.partition(".")[0] == n]
                   for n in names}
        feeds = {n: [c for c in scenario.connections if c.target == n] for n in names}
        # Inputs fed by one source read a run of that source's values in place: order the
        # target's inputs by where their sources sit, appending the sources if needed.
        self.direct = {}
        for target in names:
            inputs = feeds[target]
            if not inputs or len({c.source for c in inputs}) != 1:
                continue
            source = sources[inputs[0].source]
            wanted = [c.source_variable for c in inputs]
            at = [source.index(v) if v in source else -1 for v in wanted]
            ordered = sorted(range(len(inputs)), key=lambda i: at[i])
            positions = [at[i] for i in ordered]
            if -1 in positions or len(set(positions)) != len(positions) \
                    or positions[-1] - positions[0] != len(positions) - 1:
                start = len(source)
                source.extend(c.source_variable for c in inputs)
                ordered = list(range(len(inputs)))
                positions = list(range(start, start + len(inputs)))
            self.direct[target] = ([inputs[i] for i in ordered], positions[0])
        for target in names:
            for c in feeds[target]:
                if target not in self.direct and c.source_variable not in sources[c.source]:
                    sources[c.source].append(c.source_variable)
        self.reads = sources
        self.offsets, offset = {}, 0
        for n in names:
            self.offsets[n] = offset
            offset += len(sources[n])
        self.table = np.zeros(max(offset, 1))
        self.columns = real_signals
        self.feeds = feeds
        self.instances = instances
        self.variables = variables
        self._keep_alive = []

    @staticmethod
    def variable(variables, signal):
        """The fmpy ScalarVariable of ``"component.variable"``."""
        component, _, name = signal.partition(".")
        return variables[component][name]

    def slot(self, component: str, variable: str) -> int:
        """Table index of a value read from a component (its first occurrence)."""
        return self.offsets[component] + self.reads[component].index(variable)

    def outputs_of(self, component: str) -> tuple[list[str], np.ndarray]:
        """The names and current table values a component's reads fill."""
        start = self.offsets[component]
        return self.reads[component], self.table[start:start + len(self.reads[component])]

    def plan(self, name: str, step: float, multiple: int) -> ComponentPlan:
        """The plan of one component."""
        instance = self.instances[name]
        refs = [self.variables[name][v].valueReference for v in self.reads[name]]
        n_out = len(refs)
        table_view = memoryview(self.table)
        out_view = table_view[self.offsets[name]:self.offsets[name] + n_out]
        inputs = self.feeds[name]
        gathers = ()
        if name in self.direct:
            ordered, position = self.direct[name]
            in_values = _address(self.table, self.offsets[ordered[0].source] + position)
            inputs = ordered
            buffer = None
        else:
            buffer = np.zeros(max(len(inputs), 1))
            in_values = _address(buffer)
            buffer_view = memoryview(buffer)
            gathers = tuple((buffer_view, j, table_view, self.slot(c.source, c.source_variable))
                            for j, c in enumerate(inputs))
        in_refs = value_refs([self.variables[name][c.target_variable].valueReference
                               for c in inputs])
        out_refs = value_refs(refs)
        # The plan holds addresses: the arrays behind them live as long as the layout.
        self._keep_alive.append((buffer, in_refs, out_refs))
        return ComponentPlan(
            name=name, component=instance.component,
            set_real=_by_address(instance.set_real, _VALUES_CALL),
            in_refs=ctypes.addressof(in_refs), n_in=len(in_refs), in_values=in_values,
            gathers=gathers, do_step=_by_address(instance.do_step, _STEP_CALL),
            step=multiple * step, get_real=_by_address(instance.get_real, _VALUES_CALL),
            out_refs=ctypes.addressof(out_refs), n_out=n_out,
            out_values=_address(self.table, self.offsets[name]), out_view=out_view,
            warnings=[0])


def read_outputs(plan: ComponentPlan, t: float) -> None:
    """Read a component's outputs into the table (outside the loop: initialisation)."""
    if s := plan.get_real(plan.component, plan.out_refs, plan.n_out, plan.out_values):
        if s > 1:
            raise FmuFailure(plan.name, "fmi2GetReal", s, t)
        plan.warnings[0] += 1
    if not math.isfinite(sum(plan.out_view)):
        raise FmuFailure(plan.name, "fmi2GetReal", None, t, nonfinite=True)


def set_inputs(plan: ComponentPlan, t: float) -> None:
    """Set a component's connected inputs from the table (outside the loop)."""
    for dst, j, src, i in plan.gathers:
        dst[j] = src[i]
    if plan.n_in and (s := plan.set_real(plan.component, plan.in_refs, plan.n_in,
                                         plan.in_values)):
        if s > 1:
            raise FmuFailure(plan.name, "fmi2SetReal", s, t)
        plan.warnings[0] += 1


# The schemes unpack each plan in ComponentPlan's field order: in the loop, tuple unpacking
# is the cheapest way to reach its fields. A status is tested for truth first (fmi2OK is
# 0), so counting warnings costs nothing while there are none.

def gauss_seidel(plans, t, isfinite=math.isfinite):
    """One communication step, each component's inputs set just before it steps."""
    for (ci, comp, set_real, in_vr, n_in, in_ptr, gathers, do_step, dt,
         get_real, out_vr, n_out, out_ptr, out_view, warnings) in plans:
        for dst, j, src, i in gathers:
            dst[j] = src[i]
        if n_in and (s := set_real(comp, in_vr, n_in, in_ptr)):
            if s > 1:
                raise FmuFailure(ci, "fmi2SetReal", s, t)
            warnings[0] += 1
        if s := do_step(comp, t, dt, 1):
            if s > 1:
                raise FmuFailure(ci, "fmi2DoStep", s, t)
            warnings[0] += 1
        if s := get_real(comp, out_vr, n_out, out_ptr):
            if s > 1:
                raise FmuFailure(ci, "fmi2GetReal", s, t + dt)
            warnings[0] += 1
        if not isfinite(sum(out_view)):
            raise FmuFailure(ci, "fmi2GetReal", None, t + dt, nonfinite=True)


def jacobi(plans, t, isfinite=math.isfinite):
    """One communication step, every component stepping on the outputs at ``t``."""
    for (ci, comp, set_real, in_vr, n_in, in_ptr, gathers, do_step, dt,
         _get, _vr, _n, _ptr, _view, warnings) in plans:
        for dst, j, src, i in gathers:
            dst[j] = src[i]
        if n_in and (s := set_real(comp, in_vr, n_in, in_ptr)):
            if s > 1:
                raise FmuFailure(ci, "fmi2SetReal", s, t)
            warnings[0] += 1
        if s := do_step(comp, t, dt, 1):
            if s > 1:
                raise FmuFailure(ci, "fmi2DoStep", s, t)
            warnings[0] += 1
    for (ci, comp, _set, _ivr, _nin, _iptr, _g, _step, dt,
         get_real, out_vr, n_out, out_ptr, out_view, warnings) in plans:
        if s := get_real(comp, out_vr, n_out, out_ptr):
            if s > 1:
                raise FmuFailure(ci, "fmi2GetReal", s, t + dt)
            warnings[0] += 1
        if not isfinite(sum(out_view)):
            raise FmuFailure(ci, "fmi2GetReal", None, t + dt, nonfinite=True)


SCHEMES = {"gauss-seidel": gauss_seidel, "jacobi": jacobi}
"""Scheme name (the scenario's ``experiment.scheme``) -> ``step(plans, t)``."""


def phases(scenario, plans: dict) -> tuple:
    """The plans stepping at each base step of the multi-rate period, in the scenario's
    order: ``phases[k % len(phases)]`` step at ``t_k``."""
    period = math.lcm(*(c.step_multiple for c in scenario.components.values()))
    return tuple(tuple(plans[n] for n in scenario.order
                       if p % scenario.components[n].step_multiple == 0)
                 for p in range(period))
