"""The co-simulation master: fixed-step Gauss-Seidel or Jacobi coupling of FMI 2.0
co-simulation FMUs, multi-rate, with timed events and decimated recording.

Communication points are ``t_k = k h`` (``h`` the base step). A component with step
multiple ``n`` steps at every ``k`` that is a multiple of ``n``, over ``[t_k, t_k + n h]``.

- Gauss-Seidel: the components stepping at ``t_k`` go in the scenario's order; each one's
  inputs are set from the latest outputs just before it steps, so a component sees the
  outputs its predecessors computed for ``t_{k+1}`` (``controller -> actuator -> plant``:
  the plant steps with the command computed from its state at ``t_k``).
- Jacobi: every component stepping at ``t_k`` gets its inputs from the outputs at ``t_k``,
  all step, then the outputs are exchanged.

Initialisation: every FMU is instantiated (logging on), its parameters and input start
values set, ``setupExperiment``/``enterInitializationMode``/``exitInitializationMode``
called; then the outputs are read and the connected inputs set, in the declared order,
so the first step sees consistent inputs. An event at time ``t_e`` sets its inputs once,
before the first step that starts at or after ``t_e``.

Recording: sample 0 is the state after initialisation, then one sample every
``record_interval`` (and one at ``stop_time`` if it is off that grid), the outputs as
they are after the step ending there. Memory is preallocated for exactly the recorded
samples, so a long run with decimated recording has flat memory.

The loop: each FMU's values are read with one ``fmi2GetReal`` per step straight into one
table (a numpy array shared with ctypes) that serves both the connections and the
recording; an input fed by a single source reads its values straight from that source's
part of the table (no copy). The raw ctypes FMI functions are called, with prebuilt
value-reference arrays and pointers, so the Python work per step is a few tuple unpacks,
comparisons and one ``sum`` per FMU (the NaN/inf check of what it returned).

A status worse than fmi2Warning, or a NaN/inf in the values read from an FMU, stops the
run: the error names the component, the FMI call, the status and quotes the FMU's log; the
samples recorded so far are kept and the status is "failed". Every instance is
terminated and freed whatever happens.
"""

from __future__ import annotations

import ctypes
import gc
import math
import time as wall_clock
from pathlib import Path

import numpy as np
from fmpy.fmi1 import FMICallException

from passive_arm.engine.fmi import FMI2_FATAL, FmuInstance, status_name, unit_of
from passive_arm.engine.progress import ProgressBar
from passive_arm.engine.results import RunResult
from passive_arm.engine.scenario import Scenario, load_scenario
from passive_arm.engine.system import check_against_fmus, recorded_signals, resolve_fmus

# Events later than this fraction of a step before a grid point fire at that point.
EVENT_TIME_TOL = 1e-9
# Progress updates per run.
PROGRESS_CHUNKS = 200

# The loop calls fmi2SetReal/GetReal/DoStep through prototypes taking plain addresses (int):
# ctypes passes an int as a void* faster than it type-checks a pointer or array object
# (about 0.4 us a call, 6 calls a step in the paper scenario).
_VALUES_CALL = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p,
                                ctypes.c_size_t, ctypes.c_void_p)
_STEP_CALL = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double,
                              ctypes.c_double, ctypes.c_int)


class FmuFailure(Exception):
    """An FMU failed during the run (raised inside the loop, reported as a failed run).

    ``status`` is the FMI status returned, or None when the call raised (``detail``
    holds why) or returned a non-finite value (``nonfinite``).
    """

    def __init__(self, component: str, call: str, status: int | None, time: float,
                 nonfinite: bool = False, detail: str = ""):
        super().__init__(component, call, status, time)
        self.component, self.call, self.status = component, call, status
        self.time, self.nonfinite, self.detail = time, nonfinite, detail
        self.rows = None
        self.steps_done = None


def _address(array: np.ndarray, offset: int = 0) -> int:
    """Address of ``array[offset]`` (a float64 array)."""
    return array.ctypes.data + 8 * offset


def _value_refs(refs) -> ctypes.Array:
    return (ctypes.c_uint * len(refs))(*refs)


def _by_address(function, prototype):
    """The raw ctypes ``function`` called through ``prototype``."""
    return prototype(ctypes.cast(function, ctypes.c_void_p).value)


class _Layout:
    """Where every value lives: the table, each component's reads and writes, the
    recording columns. Built once per run from the scenario and the model descriptions."""

    def __init__(self, scenario: Scenario, variables: dict, instances: dict):
        names = list(scenario.components)
        self.signals = recorded_signals(scenario, variables)
        real_signals = [s for s in self.signals
                        if self._var(variables, s).type == "Real"]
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

    @staticmethod
    def _var(variables, signal):
        component, _, name = signal.partition(".")
        return variables[component][name]

    def slot(self, component: str, variable: str) -> int:
        """Table index of a value read from a component (its first occurrence)."""
        return self.offsets[component] + self.reads[component].index(variable)

    def component_plan(self, name: str, step: float, multiple: int):
        """The tuple the loop unpacks for one component."""
        instance = self.instances[name]
        refs = [self.variables[name][v].valueReference for v in self.reads[name]]
        n_out = len(refs)
        out_ptr = _address(self.table, self.offsets[name])
        table_view = memoryview(self.table)
        out_view = table_view[self.offsets[name]:self.offsets[name] + n_out]
        inputs = self.feeds[name]
        gathers = ()
        if name in self.direct:
            ordered, position = self.direct[name]
            in_ptr = _address(self.table, self.offsets[ordered[0].source] + position)
            inputs = ordered
            buffer = None
        else:
            buffer = np.zeros(max(len(inputs), 1))
            in_ptr = _address(buffer)
            buffer_view = memoryview(buffer)
            gathers = tuple((buffer_view, j, table_view, self.slot(c.source, c.source_variable))
                            for j, c in enumerate(inputs))
        in_refs = _value_refs([self.variables[name][c.target_variable].valueReference
                               for c in inputs])
        out_refs = _value_refs(refs)
        address = ctypes.addressof
        plan = (name, instance.component, _by_address(instance.set_real, _VALUES_CALL),
                address(in_refs), len(in_refs), in_ptr, gathers,
                _by_address(instance.do_step, _STEP_CALL), multiple * step,
                _by_address(instance.get_real, _VALUES_CALL), address(out_refs), n_out,
                out_ptr, out_view)
        # The plan holds addresses: the arrays behind them live as long as the run.
        return plan, (buffer, in_refs, out_refs)

    def discrete_recorder(self, n_rows: int):
        """The Integer/Boolean signals: ``(record, store, columns)``, where ``record(row)``
        reads them with one raw call per component and type straight into row ``row`` of
        ``store`` (int32, one column per signal, ``columns[signal]``); ``record`` is None
        when there are none."""
        groups = {}
        for signal in self.discrete_signals:
            component, _, name = signal.partition(".")
            variable = self.variables[component][name]
            groups.setdefault((component, variable.type), []).append((signal, variable))
        columns, reads = {}, []
        store = np.zeros((n_rows, len(self.discrete_signals)), dtype=np.int32)
        for (component, kind), entries in groups.items():
            instance = self.instances[component]
            # A private copy of the function taking a plain address, so each row's
            # destination costs no ctypes pointer object (fmi2Boolean is an int too).
            getter = instance.slave.dll["fmi2GetInteger" if kind == "Integer"
                                        else "fmi2GetBoolean"]
            getter.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint),
                               ctypes.c_size_t, ctypes.c_void_p]
            getter.restype = ctypes.c_int
            first = len(columns)
            for signal, _ in entries:
                columns[signal] = len(columns)
            reads.append((component, instance.component, getter,
                          _value_refs([v.valueReference for _, v in entries]), len(entries),
                          store.ctypes.data + 4 * first, f"fmi2Get{kind}"))
        if not reads:
            return None, store, columns
        row_bytes = 4 * store.shape[1]

        def record(row):
            offset = row * row_bytes
            for name, comp, getter, refs, n, address, call in reads:
                if (status := getter(comp, refs, n, address + offset)) > 1:
                    raise FmuFailure(name, call, status, math.nan)

        return record, store, columns

    def record_copies(self):
        """``(first column, end column, table view)`` triples that copy the table into a
        record row, merged where both are contiguous (one copy in the usual case)."""
        spans = []
        for col, signal in enumerate(self.columns):
            component, _, variable = signal.partition(".")
            index = self.slot(component, variable)
            if spans and spans[-1][1] == col and spans[-1][3] == index:
                spans[-1][1] += 1
                spans[-1][3] += 1
            else:
                spans.append([col, col + 1, index, index + 1])
        table = memoryview(self.table)
        return tuple((a, b, table[i:j]) for a, b, i, j in spans)


def _first_bad(view, names) -> str:
    for value, name in zip(view, names):
        if not math.isfinite(value):
            return f"{name} = {float(value)!r}"
    return "?"


def _gauss_seidel_step(plan, t, isfinite=math.isfinite):
    """One communication step, each component's inputs set just before it steps."""
    for (ci, comp, set_real, in_vr, n_in, in_ptr, gathers, do_step, dt,
         get_real, out_vr, n_out, out_ptr, out_view) in plan:
        for dst, j, src, i in gathers:
            dst[j] = src[i]
        if n_in and (s := set_real(comp, in_vr, n_in, in_ptr)) > 1:
            raise FmuFailure(ci, "fmi2SetReal", s, t)
        if (s := do_step(comp, t, dt, 1)) > 1:
            raise FmuFailure(ci, "fmi2DoStep", s, t)
        if (s := get_real(comp, out_vr, n_out, out_ptr)) > 1:
            raise FmuFailure(ci, "fmi2GetReal", s, t + dt)
        if not isfinite(sum(out_view)):
            raise FmuFailure(ci, "fmi2GetReal", None, t + dt, nonfinite=True)


def _jacobi_step(plan, t, isfinite=math.isfinite):
    """One communication step, every component stepping on the outputs at ``t``."""
    for (ci, comp, set_real, in_vr, n_in, in_ptr, gathers, do_step, dt,
         _get, _vr, _n, _ptr, _view) in plan:
        for dst, j, src, i in gathers:
            dst[j] = src[i]
        if n_in and (s := set_real(comp, in_vr, n_in, in_ptr)) > 1:
            raise FmuFailure(ci, "fmi2SetReal", s, t)
        if (s := do_step(comp, t, dt, 1)) > 1:
            raise FmuFailure(ci, "fmi2DoStep", s, t)
    for (ci, comp, _set, _ivr, _nin, _iptr, _g, _step, dt,
         get_real, out_vr, n_out, out_ptr, out_view) in plan:
        if (s := get_real(comp, out_vr, n_out, out_ptr)) > 1:
            raise FmuFailure(ci, "fmi2GetReal", s, t + dt)
        if not isfinite(sum(out_view)):
            raise FmuFailure(ci, "fmi2GetReal", None, t + dt, nonfinite=True)


SCHEME_STEPS = {"gauss-seidel": _gauss_seidel_step, "jacobi": _jacobi_step}


def _step_range(scheme_step, phases, k_start, k_stop, h, record, width, copies, extra,
                rec_mult, state):
    """Steps ``k_start .. k_stop - 1`` with ``scheme_step``; ``state`` = [next record row,
    steps until it].

    ``record`` is the flat memoryview of the (rows, ``width``) record array, ``copies``
    copy the table into one of its rows; ``extra(row)``, when given, records the
    Integer/Boolean signals. A status above fmi2Warning (1) raises :class:`FmuFailure`."""
    n_phases = len(phases)
    row, countdown = state
    try:
        for k in range(k_start, k_stop):
            scheme_step(phases[k % n_phases], k * h)
            countdown -= 1
            if not countdown:
                countdown = rec_mult
                offset = row * width
                for a, b, segment in copies:
                    record[offset + a:offset + b] = segment
                if extra is not None:
                    extra(row)
                row += 1
    except FmuFailure as failure:
        failure.rows, failure.steps_done = row, k
        if math.isnan(failure.time):  # raised while recording the sample at t_(k+1)
            failure.time = (k + 1) * h
        raise
    state[0], state[1] = row, countdown


def _timed(function, seconds: list):
    """``function`` wrapped to add its wall time to ``seconds[0]`` (profiling)."""
    clock = wall_clock.perf_counter

    def timed(*args):
        t0 = clock()
        status = function(*args)
        seconds[0] += clock() - t0
        return status

    return timed


def _event_step(time: float, step: float) -> int:
    return math.ceil(time / step - EVENT_TIME_TOL)


def _as_scenario(scenario) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, dict):
        return Scenario.from_dict(scenario)
    return load_scenario(scenario)


def _call(instance: FmuInstance, call: str, function, *args, t: float = 0.0):
    """An fmpy wrapper call; its failure as an FmuFailure naming the call."""
    try:
        return function(*args)
    except FMICallException as exc:
        raise FmuFailure(instance.name, call, exc.status, t) from None
    except Exception as exc:  # noqa: BLE001 - e.g. fmpy's "Failed to instantiate FMU"
        raise FmuFailure(instance.name, call, None, t, detail=str(exc)) from None


def run(scenario, fmu_dir, progress=False, build: bool = True,
        profile: bool = False) -> RunResult:
    """Co-simulate a scenario.

    Parameters
    ----------
    scenario : Scenario, dict or path
        A loaded scenario, its resolved dict, or a file / shipped name to load.
    fmu_dir : path
        The FMU build folder (``passive-arm build`` output) where model identifiers are
        looked up.
    progress : bool or callable
        True: a progress bar on stderr; a callable is called as ``progress(t, stop_time)``
        about 200 times per run.
    build : bool
        Build missing or outdated FMUs of this repository into ``fmu_dir`` first.
    profile : bool
        Also time every FMI call of the loop (slower): the seconds per component go to
        ``RunResult.timing["fmu_calls_s"]``. ``timing`` always holds ``steps`` and
        ``loop_s``, the wall time of the stepping loop (events and progress included,
        instantiation and initialisation not).

    Returns
    -------
    RunResult
        ``status`` "failed" (with ``error``) when an FMU failed; the samples recorded
        before the failure are kept.

    Raises
    ------
    ScenarioError
        The scenario does not fit the FMUs (before any FMU is instantiated).
    """
    scenario = _as_scenario(scenario)
    paths = resolve_fmus(scenario, fmu_dir, build=build)
    variables = check_against_fmus(scenario, paths)
    h = scenario.step
    n_steps, rec_mult = scenario.n_steps, scenario.record_multiple
    instances: dict[str, FmuInstance] = {}
    bar = ProgressBar(scenario.stop_time) if progress is True else None
    on_progress = bar if bar is not None else (progress if callable(progress) else None)
    status, error, rows, steps_done, timing = "ok", None, 0, 0, None
    started = wall_clock.perf_counter()
    layout, clean = None, False
    try:
        for name in scenario.components:
            instances[name] = FmuInstance(paths[name], name)
            _call(instances[name], "fmi2Instantiate", instances[name].instantiate)
        layout = _Layout(scenario, variables, instances)
        n_rows = n_steps // rec_mult + 1 + (n_steps % rec_mult != 0)
        width = len(layout.columns)
        record = np.zeros((n_rows, width))
        record_view = memoryview(record.reshape(-1))
        plans, buffers = {}, []
        for name, component in scenario.components.items():
            plans[name], buffer = layout.component_plan(name, h, component.step_multiple)
            buffers.append(buffer)
        if profile:
            spent = {name: [0.0] for name in plans}
            for name, plan in plans.items():
                plan = list(plan)
                for i in (2, 7, 9):
                    plan[i] = _timed(plan[i], spent[name])
                plans[name] = tuple(plan)
        period = math.lcm(*(c.step_multiple for c in scenario.components.values()))
        phases = tuple(tuple(plans[n] for n in scenario.order
                             if p % scenario.components[n].step_multiple == 0)
                       for p in range(period))
        copies = layout.record_copies()
        extra, discrete, discrete_columns = layout.discrete_recorder(n_rows)

        _initialize(scenario, instances, plans)
        _record_row(record_view, width, copies, extra, 0, 0.0, 0)
        state = [1, rec_mult]
        scheme_step = SCHEME_STEPS[scenario.scheme]
        pending = [(_event_step(e.time, h), e) for e in scenario.events]
        chunk = max(1, n_steps // PROGRESS_CHUNKS)
        k = 0
        loop_started = wall_clock.perf_counter()
        while True:
            while pending and pending[0][0] <= k:
                _apply_event(pending.pop(0)[1], instances, k * h)
            if k >= n_steps:
                break
            k_next = min(n_steps, k + chunk, pending[0][0] if pending else n_steps)
            _step_range(scheme_step, phases, k, k_next, h, record_view, width, copies, extra,
                        rec_mult, state)
            k = k_next
            if on_progress is not None:
                on_progress(k * h, scenario.stop_time)
        loop_s = wall_clock.perf_counter() - loop_started
        rows = state[0]
        if n_steps % rec_mult:
            _record_row(record_view, width, copies, extra, rows, scenario.stop_time, n_steps)
            rows += 1
        steps_done = n_steps
        clean = True
        timing = {"steps": n_steps, "loop_s": loop_s}
        if profile:
            timing["fmu_calls_s"] = {n: s[0] for n, s in spent.items()}
    except FmuFailure as failure:
        status = "failed"
        rows = failure.rows or 0
        steps_done = failure.steps_done or 0
        error = _failure_message(failure, instances, layout)
        if isinstance(failure.component, str) and failure.status == FMI2_FATAL:
            instances[failure.component].fatal = True
    finally:
        if not clean:
            # A model's exception leaves a traceback cycle holding the pythonfmu slave;
            # collected after fmi2FreeInstance, it crashes the process (seen with an
            # exception in exit_initialization_mode). Collect it while the instance lives.
            gc.collect()
        for instance in instances.values():
            instance.close()
        if bar is not None:
            bar.close()
    wall = wall_clock.perf_counter() - started

    names = layout.signals if layout is not None else []
    time = np.arange(rows) * (rec_mult * h)
    if rows and n_steps % rec_mult and steps_done == n_steps:
        time[-1] = scenario.stop_time
    signals = {}
    if layout is not None:
        columns = np.ascontiguousarray(record[:rows].T)
        for name in names:
            if name in layout.columns:
                signals[name] = columns[layout.columns.index(name)]
            else:
                signals[name] = discrete[:rows, discrete_columns[name]].astype(float)
    units = {}
    for name in names:
        component, _, var_name = name.partition(".")
        units[name] = unit_of(variables[component][var_name])
    checksums = {Path(p).stem: instances[n].sha256 if n in instances else None
                 for n, p in paths.items()}
    return RunResult(time=time, signals=signals, units=units, status=status, error=error,
                     wall_time_s=wall, scenario=scenario.to_dict(),
                     fmu_checksums=checksums, steps_done=steps_done, timing=timing)


def _initialize(scenario: Scenario, instances: dict, plans: dict) -> None:
    for name, instance in instances.items():
        component = scenario.components[name]
        values = {**component.parameters, **component.start}
        if values:
            _call(instance, "fmi2Set*", instance.set_values, values)
        _call(instance, "fmi2SetupExperiment", instance.slave.setupExperiment, None, 0.0,
              scenario.stop_time)
        _call(instance, "fmi2EnterInitializationMode",
              instance.slave.enterInitializationMode)
    for name in scenario.order:
        instance = instances[name]
        _call(instance, "fmi2ExitInitializationMode", instance.slave.exitInitializationMode)
        instance.initialized = True
    for name in scenario.order:
        (ci, comp, _set, _ivr, _nin, _iptr, _g, _step, _dt,
         get_real, out_vr, n_out, out_ptr, out_view) = plans[name]
        if (s := get_real(comp, out_vr, n_out, out_ptr)) > 1:
            raise FmuFailure(ci, "fmi2GetReal", s, 0.0)
        if not math.isfinite(sum(out_view)):
            raise FmuFailure(ci, "fmi2GetReal", None, 0.0, nonfinite=True)
    for name in scenario.order:
        ci, comp, set_real, in_vr, n_in, in_ptr, gathers = plans[name][:7]
        for dst, j, src, i in gathers:
            dst[j] = src[i]
        if n_in and (s := set_real(comp, in_vr, n_in, in_ptr)) > 1:
            raise FmuFailure(ci, "fmi2SetReal", s, 0.0)


def _apply_event(event, instances: dict, t: float) -> None:
    by_component = {}
    for endpoint, value in event.values.items():
        component, _, variable = endpoint.partition(".")
        by_component.setdefault(component, {})[variable] = value
    for component, values in by_component.items():
        instance = instances[component]
        try:
            instance.set_values(values)
        except FMICallException as exc:
            raise FmuFailure(component, "fmi2Set* (event)", exc.status, t) from None
        except Exception as exc:  # noqa: BLE001
            raise FmuFailure(component, "fmi2Set* (event)", None, t, detail=str(exc)) \
                from None


def _record_row(record, width, copies, extra, row, t, steps_done) -> None:
    """Record one sample outside the loop (after initialisation, at an off-grid stop)."""
    offset = row * width
    for a, b, segment in copies:
        record[offset + a:offset + b] = segment
    if extra is not None:
        try:
            extra(row)
        except FmuFailure as failure:
            failure.time, failure.rows, failure.steps_done = t, row, steps_done
            raise


def _failure_message(failure: FmuFailure, instances: dict, layout) -> str:
    name = failure.component
    instance = instances.get(name)
    where = f"at t = {failure.time:.9g} s"
    if failure.nonfinite and layout is not None:
        view = layout.table[layout.offsets[name]:layout.offsets[name] + len(layout.reads[name])]
        what = (f"{failure.call} {where} returned a non-finite value: "
                f"{name}.{_first_bad(view, layout.reads[name])}")
    elif failure.status is None:
        what = f"{failure.call} {where} failed: {failure.detail}"
    else:
        what = f"{failure.call} {where} returned {status_name(failure.status)}"
    log = instance.log_text().strip() if instance is not None else ""
    return f"component {name}: {what}" + (f"; FMU log: {log}" if log else "")
