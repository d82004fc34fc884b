"""The co-simulation master: fixed-step coupling of FMI 2.0 co-simulation FMUs, multi-rate,
with timed events and decimated recording.

It is composed, in the manner of libcosim, of an algorithm, observers and manipulators:

- the coupling scheme (:mod:`passive_arm.engine.coupling`: Gauss-Seidel or Jacobi) steps
  the components over one communication step, on the plans of the value table;
- the observers (:mod:`passive_arm.engine.observers`) record the signals, report progress
  and time the FMI calls;
- the events (:mod:`passive_arm.engine.events`) set inputs at their times.

Communication points are ``t_k = k h`` (``h`` the base step). A component with step
multiple ``n`` steps at every ``k`` that is a multiple of ``n``, over ``[t_k, t_k + n h]``.

Initialisation: every FMU is instantiated (logging on), its parameters and input start
values set, ``setupExperiment``/``enterInitializationMode``/``exitInitializationMode``
called; then the outputs are read and the connected inputs set, in the scenario's order,
so the first step sees consistent inputs.

A status worse than fmi2Warning, or a NaN/inf in the values read from an FMU, stops the
run: the error names the component, the FMI call, the status and quotes the FMU's log; the
samples recorded so far are kept and the status is "failed". fmi2Warning statuses are
counted per component. Every instance is terminated and freed whatever happens.

Interruptions: while a run holds FMU instances, Ctrl-C (SIGINT) and SIGTERM are recorded,
not raised inside an FMU's call; the run stops at the next :data:`CHECK_EVERY` steps, frees
its instances and raises :class:`RunInterrupted` (a KeyboardInterrupt) carrying the result
so far, status "interrupted". A third signal stops at once (an FMU hung in a call).

Memory: the recording is allocated up front; a run whose recording would take more than
``experiment.max_record_mb`` (default 2048) is refused before any FMU is instantiated,
with the numbers.
"""

from __future__ import annotations

import gc
import math
import signal
import threading
import time as wall_clock
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from fmpy.fmi1 import FMICallException

from passive_arm.engine.coupling import SCHEMES, Layout, phases, read_outputs, set_inputs
from passive_arm.engine.events import TimedEvents
from passive_arm.engine.fmi import (FMI2_FATAL, FmuFailure, FmuInstance, fmu_summary,
                                    open_instance, status_name, unit_of)
from passive_arm.engine.observers import CallTimer, ProgressObserver, Recorder
from passive_arm.engine.progress import ProgressLine
from passive_arm.engine.results import RunResult
from passive_arm.engine.scenario import Scenario, ScenarioError, load_scenario
from passive_arm.engine.system import check_against_fmus, recorded_signals, resolve_fmus

CHECK_EVERY = 1000
"""Steps between two looks at a recorded interruption (about 50 ms of the paper run)."""
FORCE_AFTER = 3
"""Interruption signals after which the run stops at once, even inside an FMU's call."""


class RunInterrupted(KeyboardInterrupt):
    """A run stopped by Ctrl-C or SIGTERM; ``result`` holds what it recorded."""

    def __init__(self, result):
        super().__init__(f"interrupted at t = {result.end_time_s:g} s")
        self.result = result


@contextmanager
def recorded_interruptions():
    """Ctrl-C and SIGTERM recorded (their numbers appended to the yielded list) instead of
    raised, in the main thread; elsewhere signals do not reach the run anyway."""
    received: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def record(signum, _frame):
        received.append(signum)
        if len(received) >= FORCE_AFTER:
            raise KeyboardInterrupt

    previous = {s: signal.signal(s, record) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield received
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


class _Stop(Exception):
    """The loop's way out when an interruption was recorded."""


def _check_record_size(scenario: Scenario, variables: dict) -> None:
    n_rows = scenario.n_steps // scenario.record_multiple + 2
    columns = len(recorded_signals(scenario, variables))
    megabytes = n_rows * columns * 8 / 2**20
    if megabytes > scenario.max_record_mb:
        raise ScenarioError(
            f"the run would record {n_rows} samples of {columns} signals ({megabytes:.6g} "
            f"MB), more than experiment.max_record_mb = {scenario.max_record_mb:g} MB; "
            "record less (experiment.record_interval, experiment.record), run shorter, or "
            "raise experiment.max_record_mb")


def _first_bad(values, names) -> str:
    for value, name in zip(values, names):
        if not math.isfinite(value):
            return f"{name} = {float(value)!r}"
    return "?"


def _step_range(step, phases_, k_start, k_stop, h, recorder):
    """Steps ``k_start .. k_stop - 1`` with the scheme's ``step``, recording a sample
    every ``recorder.interval`` steps. A failure gets the samples and steps done."""
    n_phases = len(phases_)
    interval, sample = recorder.interval, recorder.sample
    countdown = recorder.countdown
    k = k_start
    try:
        for k in range(k_start, k_stop):
            step(phases_[k % n_phases], k * h)
            countdown -= 1
            if not countdown:
                countdown = interval
                sample()
    except FmuFailure as failure:
        failure.rows, failure.steps_done = recorder.rows, k
        if math.isnan(failure.time):  # raised while recording the sample at t_(k+1)
            failure.time = (k + 1) * h
        raise
    recorder.countdown = countdown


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
        True: a progress line on stderr (:class:`~passive_arm.engine.progress.ProgressLine`);
        a callable is called as ``progress(t, stop_time)`` about 200 times per run.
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
    _check_record_size(scenario, variables)
    with recorded_interruptions() as interruptions:
        result = _run(scenario, paths, variables, progress, profile, interruptions)
    if result.status == "interrupted":
        raise RunInterrupted(result)
    return result


def _run(scenario, paths, variables, progress, profile, interruptions) -> RunResult:
    h, n_steps = scenario.step, scenario.n_steps
    interval = scenario.record_multiple
    instances: dict[str, FmuInstance] = {}
    bar = ProgressLine(scenario.name, scenario.stop_time, "s") if progress is True else None
    report = ((lambda t, _stop_time: bar.update(t)) if bar is not None
              else progress if callable(progress) else None)
    observers = [ProgressObserver(report)] if report is not None else []
    timer = CallTimer() if profile else None
    status, error, steps_done, timing, failed_at = "ok", None, 0, None, None
    started = wall_clock.perf_counter()
    layout = recorder = None
    plans = {}
    clean = False
    k = 0
    try:
        for name in scenario.components:
            instances[name] = open_instance(paths[name], name)
            _call(instances[name], "fmi2Instantiate", instances[name].instantiate)
        layout = Layout(scenario, variables, instances)
        n_rows = n_steps // interval + 1 + (n_steps % interval != 0)
        recorder = Recorder(layout, n_rows, interval)
        plans = {name: layout.plan(name, h, component.step_multiple)
                 for name, component in scenario.components.items()}
        if timer is not None:
            plans = {name: timer.instrument(plan) for name, plan in plans.items()}
        stepping = phases(scenario, plans)
        events = TimedEvents(scenario.events, h, instances)
        _initialize(scenario, instances, plans)
        _record_outside_loop(recorder, 0.0, 0)
        step = SCHEMES[scenario.scheme]
        chunk = min([c for c in (o.chunk(n_steps) for o in observers) if c]
                    + [CHECK_EVERY])
        loop_started = wall_clock.perf_counter()
        while True:
            if interruptions:
                raise _Stop
            events.apply_due(k)
            if k >= n_steps:
                break
            k_next = min(n_steps, k + chunk, events.next_step(n_steps))
            _step_range(step, stepping, k, k_next, h, recorder)
            k = k_next
            for observer in observers:
                observer.observe(k * h, scenario.stop_time)
        loop_s = wall_clock.perf_counter() - loop_started
        if n_steps % interval:
            _record_outside_loop(recorder, scenario.stop_time, n_steps)
        steps_done = n_steps
        clean = True
        timing = {"steps": n_steps, "loop_s": loop_s}
        if timer is not None:
            timing["fmu_calls_s"] = timer.totals()
    except FmuFailure as failure:
        steps_done = failure.steps_done or 0
        if recorder is not None:
            recorder.rows = failure.rows or 0
        if isinstance(failure.component, str) and failure.status == FMI2_FATAL:
            instances[failure.component].fatal = True
        if interruptions:  # forced out of an FMU's call
            status, error = "interrupted", _interruption_message(interruptions, k * h)
        else:
            status, failed_at = "failed", failure.time
            error = _failure_message(failure, instances, layout)
    except (_Stop, KeyboardInterrupt):
        status, steps_done = "interrupted", k
        error = _interruption_message(interruptions, k * h)
    finally:
        if not clean:
            # A model's exception leaves a traceback cycle holding the pythonfmu slave;
            # collected after fmi2FreeInstance, it crashes the process (seen with an
            # exception in exit_initialization_mode). Collect it while the instance lives.
            gc.collect()
        for instance in instances.values():
            instance.close()
        if bar is not None:
            bar.finish()
    wall = wall_clock.perf_counter() - started

    rows = recorder.rows if recorder is not None else 0
    time = np.arange(rows) * (interval * h)
    if rows and n_steps % interval and steps_done == n_steps:
        time[-1] = scenario.stop_time
    signals = recorder.signals() if recorder is not None else {}
    units = {}
    for name in signals:
        component, _, var_name = name.partition(".")
        units[name] = unit_of(variables[component][var_name])
    checksums = {Path(p).stem: instances[n].sha256 if n in instances else None
                 for n, p in paths.items()}
    fmus = {name: fmu_summary(path) for name, path in paths.items()}
    warnings = {name: plan.warnings[0] for name, plan in plans.items() if plan.warnings[0]}
    return RunResult(time=time, signals=signals, units=units, status=status, error=error,
                     wall_time_s=wall, scenario=scenario.to_dict(),
                     fmu_checksums=checksums, steps_done=steps_done, timing=timing,
                     failed_at=failed_at, warnings=warnings, fmus=fmus)


def _interruption_message(interruptions: list, t: float) -> str:
    names = sorted({signal.Signals(s).name for s in interruptions}) or ["KeyboardInterrupt"]
    return f"interrupted by {', '.join(names)} at t = {t:.9g} s"


def _initialize(scenario: Scenario, instances: dict, plans: dict) -> None:
    for name, instance in instances.items():
        component = scenario.components[name]
        values = {**component.parameters, **component.start}
        if values:
            _call(instance, "fmi2Set*", instance.set_values, values)
        _call(instance, "fmi2SetupExperiment", instance.setup_experiment, 0.0,
              scenario.stop_time)
        _call(instance, "fmi2EnterInitializationMode", instance.enter_initialization_mode)
    for name in scenario.order:
        instance = instances[name]
        _call(instance, "fmi2ExitInitializationMode", instance.exit_initialization_mode)
        instance.initialized = True
    for name in scenario.order:
        read_outputs(plans[name], 0.0)
    for name in scenario.order:
        set_inputs(plans[name], 0.0)


def _record_outside_loop(recorder: Recorder, t: float, steps_done: int) -> None:
    """Record one sample outside the loop (after initialisation, at an off-grid stop)."""
    try:
        recorder.sample()
    except FmuFailure as failure:
        failure.time, failure.rows, failure.steps_done = t, recorder.rows, steps_done
        raise


def _failure_message(failure: FmuFailure, instances: dict, layout) -> str:
    name = failure.component
    instance = instances.get(name)
    where = f"at t = {failure.time:.9g} s"
    if failure.nonfinite and layout is not None:
        names, values = layout.outputs_of(name)
        what = (f"{failure.call} {where} returned a non-finite value: "
                f"{name}.{_first_bad(values, names)}")
    elif failure.status is None:
        what = f"{failure.call} {where} failed: {failure.detail}"
    else:
        what = f"{failure.call} {where} returned {status_name(failure.status)}"
    log = instance.log_text().strip() if instance is not None else ""
    return f"component {name}: {what}" + (f"; FMU log: {log}" if log else "")
