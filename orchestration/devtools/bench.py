"""``passive-arm bench``: how fast the co-simulation runs, measured on this machine.

Every measurement runs in a fresh Python subprocess (``python -m passive_arm.devtools.bench
--case NAME``), so its peak RSS (``resource.getrusage``) is its own and no case warms the
caches of another. A subprocess first makes a short warm-up run of its case (imports, FMU
unzip and load: ``cold_start_s``), then one timed run. The cases are measured in rounds,
one run of each case per round, ``repeat`` rounds: on a machine shared with other work a
burst of load then hits every case alike instead of all runs of one. Medians and ranges
are over the rounds; the CPU time of each run is reported next to its wall time.

Cases
    ``paper``       the paper scenario (``paper_afsc``: AFSC, 24 s at 1 ms, Gauss-Seidel)
                    through our master. Its actuator is ``direct`` (the paper's assumption:
                    ``tau1 = controller.tau1_cmd``, two FMUs); ``paper_ideal`` is the same
                    with the IdealActuator FMU in between (three FMUs).
    ``profile``     the paper scenario with the master's timing mode: seconds inside each
                    FMU's FMI calls; master overhead per step = loop time of the normal run
                    minus those.
    ``route``       the paper scenario through our master with every model's physics
                    stubbed out (``step_core`` does nothing): the same FMUs, variables and
                    FMI calls, so its time per step is what the FMI route alone costs
                    (master, ctypes, pythonfmu's wrapper, the framework's get/set).
    ``plain``       the same plant and controller cores (built by the FMU classes from the
                    same parameters) stepped in a plain Python loop, no FMI: the floor for
                    this language. Checked against the master's q3.
    ``libcosim``    the same FMUs run by libcosim from the exported SSP (its fixed-step
                    algorithm is Jacobi: every FMU steps on the outputs of ``t_k``).
    ``dc_motor``    the paper scenario with ``actuator=dc_motor`` (voltage output, three FMUs).
    ``memory_short``/``memory_long``  the paper scenario run for ``--memory-short`` and
                    ``--long-run`` simulated seconds recorded every ``--record-interval``:
                    peak RSS must not grow beyond the size of the extra recorded samples.
    ``sweep_1``/``sweep_2``  the same small sweep (paper AFSC, disturbance seeds) with 1
                    and 2 Dask workers (``passive_arm.studies.sweep.run_sweep``): runs per minute.
    ``*_native``    the same with the native (C) FMUs (``implementation=native``, FMI 2.0):
                    ``paper_native``, ``profile_native`` (time inside the FMUs' calls vs the
                    master's), ``libcosim_native`` (SSP loading and stepping apart),
                    ``dc_motor_native``, ``paper_study_native`` (the whole ``passive-arm
                    paper`` process) and a sweep of ``--native-sweep-runs`` runs with 2
                    workers.

A ``--quick`` bench runs everything short to check it works; it judges no target.

Writes ``bench.json`` in ``--out`` and prints the table with the targets.
"""

from __future__ import annotations

import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PAPER_SCENARIO = "paper_afsc"
TARGET_PAPER_WALL_S = 0.8
# The same target as a rate: 24 s simulated in 0.8 s.
TARGET_REAL_TIME_FACTOR = 30.0
TARGET_FLOOR_RATIO = 3.0
TARGET_SWEEP_SPEEDUP = 1.7
TARGET_PEAK_RSS_MB = 200.0
TARGET_CLI_PROCESS_S = 2.5
TARGET_NATIVE_PAPER_WALL_S = 0.16
TARGET_NATIVE_SWEEP_RUNS_PER_MINUTE = 400.0
TARGET_NATIVE_PAPER_STUDY_S = 10.0
NATIVE = ("implementation=native",)
# RSS growth of the long run over the short one allowed beyond its extra recorded samples.
RSS_GROWTH_SLACK_MB = 10.0
JSON_NAME = "bench.json"

# Simulated seconds of the warm-up run that loads everything before a timed run.
WARM_UP_S = 0.05
# Result keys that collect one value per round.
PER_ROUND_KEYS = ("walls_s", "cpu_s", "timed_loop_s", "load_s")
MEMORY_CASES = ("memory_short", "memory_long")
# (case, what it runs) in the order they are measured and printed.
CASE_DESCRIPTIONS = {
    "paper": "paper scenario, master (AFSC, direct actuator, 2 FMUs)",
    "paper_ideal": "paper scenario, master, IdealActuator FMU (3 FMUs)",
    "profile": "paper scenario, master timing mode",
    "route": "paper scenario, master, physics stubbed out (FMI route)",
    "plain": "plain Python loop over the same cores, no FMI",
    "libcosim": "libcosim on the exported SSP (same FMUs)",
    "dc_motor": "paper scenario, master, actuator=dc_motor (3 FMUs)",
    "cli": "whole CLI process: passive-arm run paper_afsc --quiet",
    "memory_short": "memory, short run, decimated recording",
    "memory_long": "memory, long run, decimated recording",
    "paper_native": "paper scenario, master, native FMUs (FMI 2.0)",
    "profile_native": "paper scenario, master timing mode, native FMUs",
    "libcosim_native": "libcosim on the exported SSP, native FMUs",
    "dc_motor_native": "paper scenario, master, actuator=dc_motor, native FMUs",
    "paper_study_native": "whole `passive-arm paper` process, native FMUs",
}


def _peak_rss_mb() -> float:
    """This process's peak resident memory (MB).

    Linux's VmHWM starts anew at exec; ru_maxrss does not: a case process forked from a
    bench process holding 130 MB would report at least that whatever it used itself.
    """
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    # ru_maxrss is in KiB on Linux.
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _load_average() -> list[float]:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def length_overrides(stop_time) -> list[str]:
    """Overrides running the paper scenario for ``stop_time`` s (None: as it is); a run
    shorter than the payload change gets it at half its length."""
    from passive_arm.engine.scenario import load_scenario

    if stop_time is None:
        return []
    overrides = [f"experiment.stop_time={stop_time!r}"]
    for i, event in enumerate(load_scenario(PAPER_SCENARIO).events):
        if event.time > stop_time:
            overrides.append(f"events.{i}.time={stop_time / 2!r}")
    return overrides


def _paper(overrides=(), stop_time=None):
    from passive_arm.engine.scenario import load_scenario

    return load_scenario(PAPER_SCENARIO, [*overrides, *length_overrides(stop_time)])


def _timed_runs(scenario, warm_up, fmu_dir, repeat):
    """A short warm-up run, then ``repeat`` timed runs of our master."""
    from passive_arm.engine.master import run

    cold = run(warm_up, fmu_dir, build=False)
    if not cold.ok:
        raise RuntimeError(f"{warm_up.name} failed: {cold.error}")
    walls, cpus = [], []
    for _ in range(repeat):
        cpu = time.process_time()
        result = run(scenario, fmu_dir, build=False)
        cpus.append(time.process_time() - cpu)
        walls.append(result.wall_time_s)
    return cold, result, walls, cpus


# -- the cases (each runs in its own subprocess) -------------------------------------------

def case_master(fmu_dir, repeat, stop_time, overrides=()):
    scenario = _paper(overrides, stop_time)
    cold, result, walls, cpus = _timed_runs(scenario, _paper(overrides, WARM_UP_S), fmu_dir,
                                            repeat)
    return {"walls_s": walls, "cpu_s": cpus, "cold_start_s": cold.wall_time_s,
            "simulated_s": scenario.stop_time, "steps": scenario.n_steps,
            "components": list(scenario.components), "scheme": scenario.scheme,
            "actuator": scenario.actuator, "status": result.status}


def case_profile(fmu_dir, repeat, stop_time, overrides=()):
    """Normal runs (loop time) and timing-mode runs (time inside each FMU's calls)."""
    from passive_arm.engine.master import run

    scenario = _paper(overrides, stop_time)
    run(_paper(overrides, WARM_UP_S), fmu_dir, build=False)
    loops, calls = [], {}
    for _ in range(repeat):
        timed = run(scenario, fmu_dir, build=False, profile=True)
        for name, seconds in timed.timing["fmu_calls_s"].items():
            calls.setdefault(name, []).append(seconds)
        loops.append(timed.timing["loop_s"])
    return {"timed_loop_s": loops, "fmu_calls_s": calls, "steps": scenario.n_steps,
            "timing_keys": sorted(timed.timing)}


def _model_classes():
    """The model classes of every FMU, by model identifier (from the installed package)."""
    import importlib

    from passive_arm.fmus.build import discover_models

    return {model.model_identifier: getattr(
        importlib.import_module(f"passive_arm.fmus.models.{model.name}"),
        model.model_identifier) for model in discover_models()}


def _serve_classes(fmu_paths: dict, classes: dict) -> None:
    """Make the FMUs loaded later in this process run ``classes`` (by model identifier):
    each FMU's entry module (the one its ``slavemodule.txt`` names, which pythonfmu imports
    and takes the class from) is entered in ``sys.modules`` holding the given class."""
    import types
    import zipfile

    for identifier, path in fmu_paths.items():
        with zipfile.ZipFile(path) as archive:
            entry = archive.read("resources/slavemodule.txt").decode().strip()
        module = types.ModuleType(entry)
        setattr(module, identifier, classes[identifier])
        sys.modules[entry] = module


def _slave(cls, name, component, start_time=0.0):
    """A model's slave object driven directly (no FMI): parameters and start values set,
    initialised, so its ``core`` is the core the FMU would step."""
    slave = cls(instance_name=name)
    for variable, value in {**component.parameters, **component.start}.items():
        setattr(slave, variable, value)
    slave.setup_experiment(start_time)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    return slave


def plain_loop(scenario):
    """The paper system (controller -> plant, Gauss-Seidel, zero-order hold) on the bare
    cores. Returns ``(wall_s, q3)`` with q3 at every communication point."""
    classes = _model_classes()
    comps = scenario.components
    if set(comps) != {"plant", "controller"}:
        raise ValueError(f"plain loop: expects the direct-actuator paper system, got "
                         f"{sorted(comps)}")
    plant = _slave(classes[comps["plant"].fmu], "plant", comps["plant"]).core
    controller = _slave(classes[comps["controller"].fmu], "controller",
                        comps["controller"]).core
    h, n = scenario.step, scenario.n_steps
    changes = {}
    for event in scenario.events:
        for endpoint, value in event.values.items():
            if endpoint != "plant.payload_mass":
                raise ValueError(f"plain loop: event on {endpoint} is not supported")
            changes[math.ceil(event.time / h - 1e-9)] = value
    payload = comps["plant"].start.get("payload_mass", 0.0)
    q3 = [0.0] * (n + 1)
    q3[0] = plant.q[2]
    started = time.perf_counter()
    for k in range(n):
        t = k * h
        if k in changes:
            payload = changes[k]
        q1, q2, q3_k = plant.q
        qd1, qd2, qd3 = plant.qd
        out = controller.step(t, h, q1, q2, q3_k, qd1, qd2, qd3)
        plant.step(t, h, out.tau1_cmd, out.brake2_cmd, out.brake3_cmd, payload)
        q3[k + 1] = plant.q[2]
    return time.perf_counter() - started, q3


def case_plain(fmu_dir, repeat, stop_time):
    from passive_arm.engine.master import run

    scenario = _paper((), stop_time)
    plain_loop(_paper((), WARM_UP_S))
    walls, cpus = [], []
    for _ in range(repeat):
        cpu = time.process_time()
        wall, q3 = plain_loop(scenario)
        cpus.append(time.process_time() - cpu)
        walls.append(wall)
    reference = run(scenario, fmu_dir, build=False)
    master_q3 = reference.signals["plant.q3"]
    worst = max(abs(a - b) for a, b in zip(master_q3, q3))
    return {"walls_s": walls, "cpu_s": cpus, "simulated_s": scenario.stop_time,
            "steps": scenario.n_steps, "max_abs_q3_difference_to_master_rad": worst}


def case_libcosim(fmu_dir, repeat, stop_time, overrides=()):
    """libcosim from the exported SSP: ``walls_s`` its stepping, ``load_s`` its loading of
    the SSP and the FMUs (each run loads it anew)."""
    try:
        import libcosimpy  # noqa: F401
    except ImportError:
        return {"skipped": "libcosimpy is not installed"}
    from passive_arm.interop.ssp import export_ssp, run_libcosim
    from passive_arm.engine.system import check_against_fmus, recorded_signals, resolve_fmus

    scenario = _paper(overrides, stop_time)
    paths = resolve_fmus(scenario, fmu_dir, build=False)
    variables = check_against_fmus(scenario, paths)
    record = recorded_signals(scenario, variables)
    identifiers = {scenario.components[n].fmu: p for n, p in paths.items()}
    with tempfile.TemporaryDirectory(prefix="passive_arm_bench_") as scratch:
        ssp = export_ssp(scenario, identifiers, Path(scratch) / "paper.ssp")
        started = time.perf_counter()
        run_libcosim(ssp, WARM_UP_S, scenario.step, record)
        cold = time.perf_counter() - started
        walls, cpus, loads = [], [], []
        for _ in range(repeat):
            timing, cpu = {}, time.process_time()
            run_libcosim(ssp, scenario.stop_time, scenario.step, record, timing)
            walls.append(timing["step_s"])
            loads.append(timing["load_s"])
            cpus.append(time.process_time() - cpu)
    return {"walls_s": walls, "load_s": loads, "cpu_s": cpus, "cold_start_s": cold,
            "simulated_s": scenario.stop_time, "steps": scenario.n_steps,
            "recorded": len(record)}


def _no_physics(slave, current_time, step_size):
    """A ``step_core`` that leaves the core and the outputs as they are."""


def case_route(fmu_dir, repeat, stop_time):
    """The paper scenario with every model's ``step_core`` a no-op, in a process where the
    FMUs' scripts are taken from this process's ``sys.modules``."""
    from passive_arm.fmus.build import build_all

    classes = _model_classes()
    scenario = _paper((), stop_time)
    for component in scenario.components.values():
        classes[component.fmu].step_core = _no_physics
    _serve_classes(build_all(fmu_dir), classes)
    _, result, walls, cpus = _timed_runs(scenario, _paper((), WARM_UP_S), fmu_dir, repeat)
    stubbed = result.signals["plant.q3"]
    if stubbed.min() != stubbed.max():
        raise RuntimeError("route case: the stubbed plant moved, so the FMUs did not run "
                           "the stubbed classes")
    return {"walls_s": walls, "cpu_s": cpus, "simulated_s": scenario.stop_time,
            "steps": scenario.n_steps, "status": result.status}


def case_cli(fmu_dir, repeat, stop_time):
    """``passive-arm run`` of the paper scenario as a whole process (start-up, up-to-date
    check, co-simulation, results, metrics, figures), after one untimed run."""
    command = [sys.executable, "-m", "passive_arm", "run", PAPER_SCENARIO, "--quiet",
               "--fmu-dir", str(Path(fmu_dir).resolve())]
    command += [f"--set={o}" for o in length_overrides(stop_time)]
    walls = []
    with tempfile.TemporaryDirectory(prefix="passive_arm_bench_cli_") as scratch:
        for i in range(repeat + 1):
            started = time.perf_counter()
            done = subprocess.run([*command, "--out", str(Path(scratch) / "run")],
                                  capture_output=True, text=True, cwd=scratch)
            if done.returncode != 0:
                raise RuntimeError(f"passive-arm run failed: {done.stderr.strip()[-500:]}")
            if i:
                walls.append(time.perf_counter() - started)
    scenario = _paper((), stop_time)
    # The largest of the CLI processes' peaks (bounded below by this process's own, which
    # they inherit at fork: about 50 MB).
    return {"walls_s": walls, "simulated_s": scenario.stop_time, "steps": scenario.n_steps,
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0}


def case_study(fmu_dir, repeat, stop_time, overrides=()):
    """``passive-arm paper`` as a whole process (every controller run, the extras, the
    figures and the report), after one untimed run."""
    command = [sys.executable, "-m", "passive_arm", "paper", "--quiet",
               "--fmu-dir", str(Path(fmu_dir).resolve()), *(f"--set={o}" for o in overrides)]
    if stop_time is not None:
        command += ["--stop-time", repr(stop_time)]
    walls = []
    with tempfile.TemporaryDirectory(prefix="passive_arm_bench_study_") as scratch:
        for i in range(repeat + 1):
            started = time.perf_counter()
            done = subprocess.run([*command, "--out", str(Path(scratch) / "paper")],
                                  capture_output=True, text=True, cwd=scratch)
            if done.returncode != 0:
                raise RuntimeError(f"passive-arm paper failed: {done.stderr.strip()[-500:]}")
            if i:
                walls.append(time.perf_counter() - started)
    return {"walls_s": walls,
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0}


def case_memory(fmu_dir, stop_time, record_interval):
    from passive_arm.engine.master import run

    run(_paper((), WARM_UP_S), fmu_dir, build=False)  # imports and FMU loading
    scenario = _paper([f"experiment.record_interval={record_interval!r}"], stop_time)
    result = run(scenario, fmu_dir, build=False)
    record_mb = sum(v.nbytes for v in result.signals.values()) / 2**20
    return {"walls_s": [result.wall_time_s], "simulated_s": scenario.stop_time,
            "steps": scenario.n_steps, "status": result.status,
            "record_interval_s": record_interval, "recorded_mb": record_mb}


def _run_case(args) -> dict:
    name, fmu_dir, repeat = args.case, args.fmu_dir, args.repeat
    stop = args.stop_time
    if name == "paper":
        out = case_master(fmu_dir, repeat, stop)
    elif name == "paper_ideal":
        out = case_master(fmu_dir, repeat, stop, ["actuator=ideal"])
    elif name == "dc_motor":
        out = case_master(fmu_dir, repeat, stop, ["actuator=dc_motor"])
    elif name == "profile":
        out = case_profile(fmu_dir, repeat, stop)
    elif name == "route":
        out = case_route(fmu_dir, repeat, stop)
    elif name == "plain":
        out = case_plain(fmu_dir, repeat, stop)
    elif name == "libcosim":
        out = case_libcosim(fmu_dir, repeat, stop)
    elif name == "cli":
        out = case_cli(fmu_dir, repeat, stop)
    elif name in ("memory_short", "memory_long"):
        out = case_memory(fmu_dir, stop, args.record_interval)
    elif name == "paper_native":
        out = case_master(fmu_dir, repeat, stop, NATIVE)
    elif name == "profile_native":
        out = case_profile(fmu_dir, repeat, stop, NATIVE)
    elif name == "libcosim_native":
        out = case_libcosim(fmu_dir, repeat, stop, NATIVE)
    elif name == "dc_motor_native":
        out = case_master(fmu_dir, repeat, stop, [*NATIVE, "actuator=dc_motor"])
    elif name == "paper_study_native":
        out = case_study(fmu_dir, repeat, stop, NATIVE)
    else:
        raise ValueError(f"unknown bench case {name!r}; known: {sorted(CASE_DESCRIPTIONS)}")
    out.setdefault("peak_rss_mb", _peak_rss_mb())
    return out


def _case_in_subprocess(name, fmu_dir, repeat, stop_time, record_interval=None) -> dict:
    command = [sys.executable, "-m", "passive_arm.devtools.bench", "--case", name,
               "--fmu-dir", str(fmu_dir), "--repeat", str(repeat),
               "--stop-time", repr(stop_time)]
    if record_interval is not None:
        command += ["--record-interval", repr(record_interval)]
    done = subprocess.run(command, capture_output=True, text=True)
    lines = done.stdout.strip().splitlines()
    try:
        return json.loads(lines[-1])
    except (IndexError, json.JSONDecodeError):
        tail = " | ".join(done.stderr.strip().splitlines()[-3:])
        return {"error": f"exit {done.returncode}: {tail}"}


# -- sweep (runs in this process; the workers are Dask's) ----------------------------------

def sweep_throughput(fmu_dir, out_dir, runs, stop_time, workers, overrides=()) -> dict:
    from passive_arm.studies.sweep import run_sweep
    from passive_arm.studies.sweep_file import sweep_from_table

    label = f"{workers}w{'-native' if overrides else ''}"
    table = {"name": f"bench-sweep-{label}", "scenario": PAPER_SCENARIO,
             "metrics": ["windows.whole.rms_error"],
             "set": [*length_overrides(stop_time), *overrides],
             "list": {"plant": {"disturbance_seed": list(range(1, runs + 1))}}}
    sweep = sweep_from_table(table)
    folder = Path(out_dir) / f"sweep_{label}"
    if (folder / "sweep.csv").exists():
        (folder / "sweep.csv").unlink()
    summary = run_sweep(sweep, folder, workers=workers, fmu_dir=fmu_dir)
    return {"workers": workers, "runs": summary.runs, "failed": summary.failed,
            "runs_per_minute": summary.runs_per_minute, "wall_s": summary.wall_time_s,
            "simulated_s_per_run": stop_time or _paper().stop_time}


# -- summary -------------------------------------------------------------------------------

def _stats(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    if not values:
        return None
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "n": len(values)}


def _median(case, key="walls_s"):
    stats = _stats(case.get(key, [])) if isinstance(case, dict) else None
    return stats["median"] if stats else math.nan


def summarise(cases: dict, sweeps: dict, quick: bool = False) -> dict:
    """Derived numbers and the targets, from the raw case results (a ``quick`` bench's
    short runs judge no target)."""
    derived, targets = {}, []
    paper = cases.get("paper", {})
    paper_wall = _median(paper)
    steps = paper.get("steps", math.nan)
    derived["paper_wall_s"] = paper_wall
    derived["paper_real_time_factor"] = paper.get("simulated_s", math.nan) / paper_wall
    derived["paper_us_per_step"] = paper_wall / steps * 1e6
    plain_wall = _median(cases.get("plain", {}))
    derived["master_over_plain"] = paper_wall / plain_wall
    libcosim_wall = _median(cases.get("libcosim", {}))
    derived["master_over_libcosim"] = paper_wall / libcosim_wall
    profile = cases.get("profile", {})
    if "fmu_calls_s" in profile:
        per_fmu = {n: _stats(v)["median"] / profile["steps"] * 1e6
                   for n, v in profile["fmu_calls_s"].items()}
        derived["fmu_us_per_step"] = per_fmu
        # Both from the timing-mode runs: the loop's time outside the FMUs' calls. It
        # includes the timing wrappers' own cost, so it bounds the overhead from above.
        derived["master_overhead_us_per_step"] = (
            _median(profile, "timed_loop_s") / profile["steps"] * 1e6
            - sum(per_fmu.values()))
    # What the FMI route costs on top of the cores: master, pythonfmu, ctypes.
    derived["fmi_and_master_us_per_step"] = (derived["paper_us_per_step"]
                                             - plain_wall / steps * 1e6)
    # The route with nothing to compute, plus the cores without any route: the fastest
    # this design (Python cores behind pythonfmu) can run the paper scenario.
    route = cases.get("route", {})
    derived["route_us_per_step"] = _median(route) / route.get("steps", math.nan) * 1e6
    derived["design_floor_s"] = plain_wall + _median(route)
    derived["design_floor_us_per_step"] = derived["design_floor_s"] / steps * 1e6
    derived["target_us_per_step"] = (paper.get("simulated_s", math.nan) / steps
                                     / TARGET_REAL_TIME_FACTOR * 1e6)
    rate1 = sweeps.get("1", {}).get("runs_per_minute", math.nan)
    rate2 = sweeps.get("2", {}).get("runs_per_minute", math.nan)
    derived["sweep_speedup_2_over_1"] = rate2 / rate1
    short, long_ = cases.get("memory_short", {}), cases.get("memory_long", {})
    growth = long_.get("peak_rss_mb", math.nan) - short.get("peak_rss_mb", math.nan)
    allowed = (long_.get("recorded_mb", math.nan) - short.get("recorded_mb", math.nan)
               + RSS_GROWTH_SLACK_MB)
    derived["long_run_rss_growth_mb"] = growth
    derived["long_run_rss_growth_allowed_mb"] = allowed
    native = cases.get("paper_native", {})
    native_wall = _median(native)
    derived["native_paper_wall_s"] = native_wall
    derived["native_paper_real_time_factor"] = native.get("simulated_s", math.nan) / native_wall
    derived["native_over_python"] = paper_wall / native_wall
    native_profile = cases.get("profile_native", {})
    if "fmu_calls_s" in native_profile:
        per_fmu = {n: _stats(v)["median"] / native_profile["steps"] * 1e6
                   for n, v in native_profile["fmu_calls_s"].items()}
        derived["native_fmu_us_per_step"] = per_fmu
        derived["native_master_us_per_step"] = (
            native_wall / native_profile["steps"] * 1e6 - sum(per_fmu.values()))
    native_libcosim = cases.get("libcosim_native", {})
    derived["native_libcosim_step_s"] = _median(native_libcosim)
    derived["native_libcosim_load_s"] = _median(native_libcosim, "load_s")
    derived["libcosim_load_s"] = _median(cases.get("libcosim", {}), "load_s")
    native_sweep = sweeps.get("2-native", {})
    derived["native_sweep_runs_per_minute"] = native_sweep.get("runs_per_minute", math.nan)
    derived["native_paper_study_s"] = _median(cases.get("paper_study_native", {}))

    def target(name, value, limit, met):
        judged = math.isfinite(value) and not quick
        targets.append({"target": name, "value": value, "limit": limit,
                        "met": bool(met) if judged else None})

    target("paper wall <= 0.8 s (RTF >= 30)", paper_wall, TARGET_PAPER_WALL_S,
           paper_wall <= TARGET_PAPER_WALL_S)
    cli_wall = _median(cases.get("cli", {}))
    target("whole `passive-arm run` process <= 2.5 s", cli_wall, TARGET_CLI_PROCESS_S,
           cli_wall <= TARGET_CLI_PROCESS_S)
    target("master / plain loop <= 3", derived["master_over_plain"], TARGET_FLOOR_RATIO,
           derived["master_over_plain"] <= TARGET_FLOOR_RATIO)
    target("master / libcosim <= 1", derived["master_over_libcosim"], 1.0,
           derived["master_over_libcosim"] <= 1.0)
    target("sweep 2 workers / 1 worker >= 1.7", derived["sweep_speedup_2_over_1"],
           TARGET_SWEEP_SPEEDUP, derived["sweep_speedup_2_over_1"] >= TARGET_SWEEP_SPEEDUP)
    rss = paper.get("peak_rss_mb", math.nan)
    target("paper peak RSS < 200 MB", rss, TARGET_PEAK_RSS_MB, rss < TARGET_PEAK_RSS_MB)
    target("long run RSS flat (growth <= extra record + 10 MB)", growth, allowed,
           growth <= allowed)
    target("native paper wall <= 0.16 s (RTF >= 150)", native_wall,
           TARGET_NATIVE_PAPER_WALL_S, native_wall <= TARGET_NATIVE_PAPER_WALL_S)
    target("native sweep, 2 workers >= 400 runs/min",
           derived["native_sweep_runs_per_minute"], TARGET_NATIVE_SWEEP_RUNS_PER_MINUTE,
           derived["native_sweep_runs_per_minute"] >= TARGET_NATIVE_SWEEP_RUNS_PER_MINUTE)
    target("native `passive-arm paper` process <= 10 s", derived["native_paper_study_s"],
           TARGET_NATIVE_PAPER_STUDY_S,
           derived["native_paper_study_s"] <= TARGET_NATIVE_PAPER_STUDY_S)
    return {"derived": derived, "targets": targets}


def _fmt(value, unit="", digits=3):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}g}{unit}"


def format_table(report: dict) -> str:
    """The printed table: one row per case, then the targets."""
    lines = [f"passive-arm bench  (load average before {report['machine']['load_before']}, "
             f"after {report['machine']['load_after']}; {report['machine']['cpus']} CPUs)",
             f"{'case':58s} {'median':>9s} {'min-max':>17s} {'us/step':>8s} "
             f"{'RTF':>6s} {'RSS MB':>7s} {'CPU s':>7s}"]
    for name, description in CASE_DESCRIPTIONS.items():
        case = report["cases"].get(name)
        if case is None:
            continue
        key = "timed_loop_s" if name.startswith("profile") else "walls_s"
        stats = _stats(case.get(key, []))
        if stats is None:
            lines.append(f"{description:58s} "
                         f"{case.get('error') or case.get('skipped') or 'no data'}")
            continue
        steps, simulated = case.get("steps"), case.get("simulated_s")
        per_step = stats["median"] / steps * 1e6 if steps else None
        rtf = simulated / stats["median"] if simulated else None
        lines.append(f"{description:58s} {_fmt(stats['median'], ' s'):>9s} "
                     f"{_fmt(stats['min']) + '-' + _fmt(stats['max'], ' s'):>17s} "
                     f"{_fmt(per_step):>8s} {_fmt(rtf):>6s} "
                     f"{_fmt(case.get('peak_rss_mb'), digits=4):>7s} "
                     f"{_fmt(_median(case, 'cpu_s')):>7s}")
        if "error" in case:
            lines.append(f"    (a round failed: {case['error']})")
    for key, sweep in report["sweeps"].items():
        workers, _, kind = key.partition("-")
        label = f"sweep, {workers} worker(s){', native FMUs' if kind else ''}, runs per minute"
        if "error" in sweep:
            lines.append(f"{label}: {sweep['error']}")
        else:
            lines.append(f"{label:58s} "
                         f"{_fmt(sweep['runs_per_minute'], digits=4):>9s}   "
                         f"({sweep['runs']} runs of {sweep['simulated_s_per_run']:g} s, "
                         f"{sweep['failed']} failed)")
    derived = report["derived"]
    lines.append("")
    if "fmu_us_per_step" in derived:
        fmus = ", ".join(f"{n} {_fmt(v)}" for n, v in derived["fmu_us_per_step"].items())
        lines.append(f"per step, timing mode (us): inside FMU calls {fmus}; master "
                     f"outside them {_fmt(derived['master_overhead_us_per_step'])} "
                     "(includes the timing wrappers)")
    lines.append(f"per step, normal runs (us): paper {_fmt(derived['paper_us_per_step'])} ="
                 f" plain-loop cores {_fmt(derived['paper_us_per_step'] - derived['fmi_and_master_us_per_step'])}"
                 f" + FMI route (master, ctypes, pythonfmu) "
                 f"{_fmt(derived['fmi_and_master_us_per_step'])}")
    if math.isfinite(derived.get("route_us_per_step", math.nan)):
        lines.append(f"FMI route alone (physics stubbed out): "
                     f"{_fmt(derived['route_us_per_step'])} us/step; plain-loop cores + "
                     f"route = {_fmt(derived['design_floor_us_per_step'])} us/step "
                     f"({_fmt(derived['design_floor_s'], ' s')}), the floor of this design;"
                     f" real time x{TARGET_REAL_TIME_FACTOR:g} allows "
                     f"{_fmt(derived['target_us_per_step'])} us/step")
    if "native_fmu_us_per_step" in derived:
        fmus = ", ".join(f"{n} {_fmt(v)}" for n, v in derived["native_fmu_us_per_step"].items())
        lines.append(f"native, per step (us): inside FMU calls {fmus}; master (normal run "
                     f"minus those) {_fmt(derived['native_master_us_per_step'])}; native is "
                     f"{_fmt(derived['native_over_python'])}x the Python FMUs' speed")
    if math.isfinite(derived.get("native_libcosim_step_s", math.nan)):
        lines.append(f"libcosim, native FMUs: stepping {_fmt(derived['native_libcosim_step_s'], ' s')}"
                     f", loading the SSP {_fmt(derived['native_libcosim_load_s'], ' s')} "
                     f"(Python FMUs: loading {_fmt(derived['libcosim_load_s'], ' s')})")
    plain = report["cases"].get("plain", {})
    if "max_abs_q3_difference_to_master_rad" in plain:
        lines.append(f"plain loop vs master: max |q3 difference| = "
                     f"{plain['max_abs_q3_difference_to_master_rad']:.3g} rad")
    lines.append("targets:" + (" (not judged: --quick runs are short)"
                               if report["settings"].get("quick") else ""))
    for t in report["targets"]:
        verdict = {True: "met", False: "NOT MET",
                   None: "not judged" if report["settings"].get("quick")
                   else "not measured"}[t["met"]]
        lines.append(f"  {t['target']:52s} {_fmt(t['value'], digits=4):>9s} "
                     f"(limit {_fmt(t['limit'], digits=4)})  {verdict}")
    return "\n".join(lines)


def sizes(quick: bool, long_run: float | None) -> dict:
    """Run lengths (simulated seconds) and counts of a full or ``--quick`` bench."""
    if quick:
        return {"stop_time": 0.2, "memory_short": 0.2, "memory_long": long_run or 1.0,
                "record_interval": 0.1, "sweep_runs": 2, "sweep_stop_time": 0.2,
                "native_sweep_runs": 4}
    return {"stop_time": None, "memory_short": 60.0, "memory_long": long_run or 3600.0,
            "record_interval": 0.1, "sweep_runs": 8, "sweep_stop_time": None,
            "native_sweep_runs": 64}


def merge_round(cases: dict, name: str, result: dict) -> None:
    """Add one round's result of a case to ``cases[name]``: per-round values appended,
    peak RSS the largest, errors kept (the other rounds still count)."""
    merged = cases.setdefault(name, {})
    if "error" in result or "skipped" in result:
        key = "error" if "error" in result else "skipped"
        merged.setdefault(key, result[key])
        return
    for key, value in result.items():
        if key in PER_ROUND_KEYS:
            merged.setdefault(key, []).extend(value)
        elif key == "fmu_calls_s":
            for fmu, seconds in value.items():
                merged.setdefault(key, {}).setdefault(fmu, []).extend(seconds)
        elif key == "peak_rss_mb":
            merged[key] = max(merged.get(key, 0.0), value)
        else:
            merged.setdefault(key, value)


def bench(out_dir, fmu_dir, repeat=5, quick=False, long_run=None, sweep=True,
          cases=None, log=print) -> dict:
    """Run every case (or those named in ``cases``); write ``bench.json`` in ``out_dir``;
    return the report."""
    from passive_arm.fmus.build import build_all
    from passive_arm.fmus.native_build import build_all_native, compiler

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    build_all(fmu_dir)
    native = compiler() is not None
    if native:
        build_all_native(fmu_dir, "2.0")
    size = sizes(quick, long_run)
    stop = size["stop_time"]
    report = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                          "platform": platform.platform(), "load_before": _load_average()},
              "settings": {"repeat": repeat, "quick": quick, **size,
                           "scenario": PAPER_SCENARIO},
              "cases": {}, "sweeps": {}}
    stop_of = {"memory_short": size["memory_short"], "memory_long": size["memory_long"]}
    unknown = sorted(set(cases or ()) - set(CASE_DESCRIPTIONS))
    if unknown:
        raise ValueError(f"unknown bench case(s) {unknown}; known: {list(CASE_DESCRIPTIONS)}")
    chosen = [n for n in CASE_DESCRIPTIONS if (cases is None or n in cases)
              and (native or not n.endswith("_native"))]
    timed = [n for n in chosen if n not in MEMORY_CASES]
    for round_number in range(1, repeat + 1):
        log(f"bench: round {round_number}/{repeat}: {', '.join(timed)} ...")
        for name in timed:
            merge_round(report["cases"], name,
                        _case_in_subprocess(name, fmu_dir, 1, stop))
    for name in (n for n in chosen if n in MEMORY_CASES):
        log(f"bench: {name} ({stop_of[name]:g} s simulated) ...")
        report["cases"][name] = _case_in_subprocess(name, fmu_dir, 1, stop_of[name],
                                                    size["record_interval"])
    if sweep:
        sweep_stop = size["sweep_stop_time"]
        for workers in (1, 2):
            log(f"bench: sweep with {workers} worker(s) ...")
            try:
                report["sweeps"][str(workers)] = sweep_throughput(
                    fmu_dir, out_dir, size["sweep_runs"], sweep_stop, workers)
            except Exception as exc:  # noqa: BLE001 - reported, the rest still written
                report["sweeps"][str(workers)] = {"error": f"{type(exc).__name__}: {exc}"}
        if native:
            log(f"bench: sweep of {size['native_sweep_runs']} runs, native FMUs, 2 workers ...")
            try:
                report["sweeps"]["2-native"] = sweep_throughput(
                    fmu_dir, out_dir, size["native_sweep_runs"], sweep_stop, 2, NATIVE)
            except Exception as exc:  # noqa: BLE001 - reported, the rest still written
                report["sweeps"]["2-native"] = {"error": f"{type(exc).__name__}: {exc}"}
    report["machine"]["load_after"] = _load_average()
    report.update(summarise(report["cases"], report["sweeps"], quick))
    partial = out_dir / f".{JSON_NAME}.partial"
    partial.write_text(json.dumps(report, indent=1, default=str))
    partial.replace(out_dir / JSON_NAME)
    return report


def _case_main(argv=None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description="one bench case (internal)")
    parser.add_argument("--case", required=True)
    parser.add_argument("--fmu-dir", type=Path, required=True)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--stop-time", type=lambda s: None if s == "None" else float(s))
    parser.add_argument("--record-interval", type=float, default=None)
    args = parser.parse_args(argv)
    print(json.dumps(_run_case(args), default=str), flush=True)
    # Skip the interpreter's teardown: glibc sometimes aborts in a library destructor at
    # exit after pythonfmu FMUs ran (seen as "corrupted double-linked list" once the
    # results were printed); the case is over, so nothing is lost.
    os._exit(0)


if __name__ == "__main__":
    raise SystemExit(_case_main())
