"""The ``passive-arm`` command line (also ``python -m passive_arm``).

Every subcommand's parser is here; its handler imports the job it runs only when it runs
(the studies and reports import heavy packages: matplotlib, scipy, dask), so a command
starts fast. Nothing imports this module.

Everything is written under the output folder given (default ``passive-arm-out/`` in the
current folder). User errors (a bad scenario, a missing file) end with a one-line cause on
stderr and exit status 2; a failed run with 1; an interruption with 130.

Every command that writes ends with one line on stdout naming what it wrote; before it,
progress on stderr and a summary (a table, a line per FMU). ``--quiet`` leaves out both:
only that last line (and warnings) remain.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import signal
import sys
import time
from pathlib import Path

DEFAULT_OUT = Path("passive-arm-out")
DEFAULT_FMU_DIR = DEFAULT_OUT / "fmus"

EXIT_FAILED_RUN = 1
EXIT_USER_ERROR = 2
EXIT_INTERRUPTED = 130


def _one_line(text) -> str:
    return " | ".join(line.strip() for line in str(text).splitlines() if line.strip())


def _progress_wanted(args) -> bool:
    """A run's progress line: on a terminal only (a log gets one line per finished run)."""
    return not args.quiet and sys.stderr.isatty()


def _log(args):
    """One-line progress messages on stderr, or None with ``--quiet``."""
    if args.quiet:
        return None
    return lambda message: print(message, file=sys.stderr, flush=True)


def _summary(args, text: str) -> None:
    """What a command did, before its last line; left out with ``--quiet``."""
    if not args.quiet:
        print(text)


# -- shared options ------------------------------------------------------------------------

def _add_fmu_dir(parser) -> None:
    parser.add_argument("--fmu-dir", "--fmus", dest="fmu_dir", type=Path,
                        default=DEFAULT_FMU_DIR,
                        help=f"FMU build folder, built when stale (default {DEFAULT_FMU_DIR})")


def _add_overrides(parser, help_text="override: component.variable=value, "
                                     "experiment.<key>=value, actuator=<name>, sensor=<name> "
                                     "(repeatable)"):
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help=help_text)


def _add_quiet(parser) -> None:
    parser.add_argument("--quiet", action="store_true",
                        help="no progress and no summary: only the last line, naming what "
                             "was written")


def _add_study_arguments(parser, default_out: Path) -> None:
    """The options of the studies that run several scenarios into one report."""
    parser.add_argument("--out", type=Path, default=default_out,
                        help=f"output folder (default {default_out})")
    _add_fmu_dir(parser)
    _add_overrides(parser, "override applied to every scenario")
    parser.add_argument("--stop-time", type=float, default=None, metavar="SECONDS",
                        help="shorten every run to SECONDS, events scaled (a quick look)")
    _add_quiet(parser)


# -- build ---------------------------------------------------------------------------------

def _build(args) -> int:
    from passive_arm.fmus.build import build_all
    from passive_arm.fmus.native_build import (FMI_VERSIONS, NativeBuildError,
                                               build_all_native, compiler)

    counts = {"built": 0, "up to date": 0}

    def report(what, paths, rebuilt):
        for name, path in paths.items():
            state = "built" if name in rebuilt else "up to date"
            counts[state] += 1
            _summary(args, f"{name} ({what}): {path} ({state})")

    rebuilt = []
    report("Python, FMI 2.0", build_all(args.out, force=args.force, rebuilt=rebuilt), rebuilt)
    if args.python_only:
        pass
    elif compiler() is None:
        print("passive-arm build: note: native FMUs skipped, no C compiler found (set CC or "
              "install cc); the Python FMUs work without one", file=sys.stderr)
    else:
        for version in FMI_VERSIONS:
            rebuilt = []
            try:
                paths = build_all_native(args.out, version, force=args.force, rebuilt=rebuilt)
            except NativeBuildError as exc:
                print(f"passive-arm build: native FMI {version} FMUs failed: {exc}",
                      file=sys.stderr)
                return EXIT_FAILED_RUN
            report(f"native, FMI {version}", paths, rebuilt)
    print(f"FMUs in {args.out}: {counts['built']} built, {counts['up to date']} up to date")
    return 0


# -- run -----------------------------------------------------------------------------------

def _run(args) -> int:
    from passive_arm.engine.scenario import load_scenario
    from passive_arm.studies.pipeline import ALL_OUTPUTS, ANIMATION, run_to_folder

    scenario = load_scenario(args.scenario, args.overrides)
    out_dir = args.out if args.out is not None else DEFAULT_OUT / scenario.name
    outputs = (*ALL_OUTPUTS, ANIMATION) if args.animate else ALL_OUTPUTS
    run = run_to_folder(scenario, out_dir, args.fmu_dir, outputs=outputs,
                        progress=_progress_wanted(args))
    if run.metrics_error:
        print(f"passive-arm run: no metrics.json: {_one_line(run.metrics_error)}",
              file=sys.stderr)
    result = run.result
    warnings = "".join(f"; {n} fmi2Warning from {name}" for name, n in result.warnings.items())
    if not result.ok:
        failed_at = result.failed_at if result.failed_at is not None else result.end_time_s
        print(f"passive-arm run: {scenario.name} FAILED at t = {failed_at:.6g} s: "
              f"{_one_line(result.error)}{warnings}; partial results in {out_dir}",
              file=sys.stderr)
        return EXIT_FAILED_RUN
    factor = scenario.stop_time / result.wall_time_s if result.wall_time_s > 0 else 0.0
    verdict = f"{run.metrics['verdict']}; " if run.metrics else ""
    print(f"{scenario.name}: {verdict}{result.steps_done} steps, {scenario.stop_time:g} s "
          f"simulated in {result.wall_time_s:.2f} s ({factor:.0f}x real time){warnings}; "
          f"results in "
          f"{out_dir}")
    return 0


# -- list ----------------------------------------------------------------------------------

def _first_sentence(text: str) -> str:
    """Up to the end of the first sentence, never cut inside it."""
    return re.split(r"(?<=\.)\s+(?=[A-Z])", " ".join(text.split()), maxsplit=1)[0]


def _wrapped(lead: str, text: str, width: int) -> str:
    """``lead`` then ``text`` wrapped to ``width``, continued under the text's start."""
    import textwrap

    return textwrap.fill(text, width, initial_indent=lead,
                         subsequent_indent=" " * len(lead), break_on_hyphens=False) \
        if text else lead.rstrip()


def _range_text(variable, exclusive: bool) -> str:
    """A variable's declared range in interval notation (``(0, +inf)``), ``-`` for none."""
    low, high = variable.min, variable.max
    if low is None and high is None:
        return "-"
    number = (lambda x: f"{float(x):g}")
    return (f"{'(' if exclusive or low is None else '['}"
            f"{'-inf' if low is None else number(low)}, "
            f"{'+inf' if high is None else number(high)}{']' if high is not None else ')'}")


def _default_text(variable) -> str:
    if variable.start is None:
        return "-"
    if variable.type in ("Real", "Float64", "Float32"):
        return f"{float(variable.start):g}"
    return str(variable.start)


def _variable_rows(path) -> list[tuple]:
    """(causality, name, value reference, type, default, unit, range, description) of the
    parameters, inputs and outputs of an FMU, in that order."""
    from passive_arm.engine.fmi import exclusive_minima, model_description, unit_of

    variables = model_description(path).modelVariables
    exclusive = exclusive_minima(path)
    return [(v.causality, v.name, str(v.valueReference), v.type, _default_text(v),
             unit_of(v) or "-",
             _range_text(v, v.name in exclusive), v.description or "")
            for causality in ("parameter", "input", "output")
            for v in variables if v.causality == causality]


def _list(args) -> int:
    import shutil

    from passive_arm.engine.fmi import model_description
    from passive_arm.engine.scenario import (FRAGMENT_DIRS, SCENARIO_DIR, ScenarioError,
                                             load_scenario, read_toml)
    from passive_arm.fmus.build import build_all

    # Descriptions are wrapped to the terminal (100 columns off one), never cut.
    width = max(shutil.get_terminal_size((100, 24)).columns, 80)
    print(f"Scenarios ({SCENARIO_DIR}):")
    for path in sorted(SCENARIO_DIR.glob("*.toml")):
        try:
            scenario = load_scenario(path)
            what = f"{scenario.stop_time:g} s, {_first_sentence(scenario.description)}"
        except ScenarioError as exc:
            what = f"(does not load: {_one_line(exc)})"
        print(_wrapped(f"  {path.stem:24s} ", what, width))
    for kind, folder in FRAGMENT_DIRS.items():
        print(f"\n{kind.capitalize()}s ({kind} = <name>, {folder}):")
        for path in sorted(folder.glob("*.toml")):
            try:
                description = read_toml(path).get("description", "")
            except ScenarioError as exc:
                description = f"(does not load: {_one_line(exc)})"
            print(_wrapped(f"  {path.stem:24s} ", _first_sentence(description), width))
    # A host calling the FMI functions itself (a C host) needs the GUID and the value
    # references.
    print(f"\nFMUs ({args.fmu_dir}), with the GUID and the value reference (vr) of each "
          "variable; range: [ ] includes the bound, ( ) excludes it:")
    header = ("causality", "name", "vr", "type", "default", "unit", "range", "description")
    for name, path in build_all(args.fmu_dir).items():
        md = model_description(path)
        print(_wrapped(f"  {name}: ", md.description or "", width))
        print(f"    GUID {md.guid}")
        rows = _variable_rows(path)
        widths = [max(len(row[i]) for row in (header, *rows)) for i in range(7)]
        for row in (header, *rows):
            lead = "    " + " ".join(f"{cell:{w}s}" for cell, w in zip(row, widths)) + " "
            print(_wrapped(lead, row[7], max(width, len(lead) + 40)))
    return 0


# -- studies -------------------------------------------------------------------------------

def _paper(args) -> int:
    """A run that fails (the vertical plane may) is part of the report, not an error."""
    from passive_arm.studies.paper import run_paper

    started = time.perf_counter()
    report = run_paper(args.out, args.fmu_dir, args.overrides, progress=_progress_wanted(args),
                       animate=args.animate, extras=args.extras, tune=args.tune,
                       stop_time=args.stop_time, log=_log(args), sensing=args.sensing)
    _report_written(report, started)
    return 0


def _actuators(args) -> int:
    from passive_arm.studies.actuators import VARIANTS, run_actuators

    started = time.perf_counter()
    report = run_actuators(args.out, args.fmu_dir, args.overrides, stop_time=args.stop_time,
                           progress=_progress_wanted(args), log=_log(args),
                           variants=VARIANTS if args.variants else ())
    _report_written(report, started)
    return 0


def _report_written(report: Path, started: float) -> None:
    """The last line of a study."""
    print(f"report: {report} ({time.perf_counter() - started:.1f} s)")


def _sensors(args) -> int:
    from passive_arm.studies.sensors import run_sensors

    started = time.perf_counter()
    report = run_sensors(args.out, args.fmu_dir, args.overrides, stop_time=args.stop_time,
                         progress=_progress_wanted(args), log=_log(args))
    _report_written(report, started)
    return 0


def _sweep(args) -> int:
    """Run it, print the summary table; 1 if every run failed."""
    from passive_arm.studies.sweep import SweepExists, read_rows, run_sweep
    from passive_arm.studies.sweep_file import CSV_NAME, load_sweep

    sweep = load_sweep(args.sweep_file, max_runs=args.max_runs)
    out_dir = args.out if args.out is not None else DEFAULT_OUT / "sweeps" / sweep.name
    try:
        summary = run_sweep(sweep, out_dir, workers=args.workers or os.cpu_count() or 1,
                            scheduler=args.scheduler, resume=args.resume,
                            progress=not args.quiet, fmu_dir=args.fmu_dir)
    except SweepExists as exc:
        raise FileExistsError(f"{exc.path} exists; pass --resume to complete it, or choose "
                              "another output folder (--out)") from None
    _summary(args, summary.table)
    if summary.executed == 0:
        done = f"nothing left to run: all {summary.runs} runs are in {CSV_NAME}"
    else:
        rate = (f", {summary.runs_per_minute:.1f} runs/min"
                if math.isfinite(summary.runs_per_minute) else "")
        done = (f"{summary.runs} runs ({summary.executed} executed, {summary.failed} failed) "
                f"in {summary.wall_time_s:.1f} s{rate}")
    print(f"{done}; results in {out_dir}")
    if summary.runs and summary.failed == summary.runs:
        first = next(row["error"] for row in read_rows(out_dir / CSV_NAME))
        print(f"passive-arm sweep: error: all {summary.runs} runs failed; first error: "
              f"{first}", file=sys.stderr)
        return EXIT_FAILED_RUN
    return 0


# -- interop -------------------------------------------------------------------------------

def _export_ssp(args) -> int:
    from passive_arm.interop.export import export_ssp_command

    _exported(args, export_ssp_command(args.scenario, args.overrides, args.fmu_dir,
                                       args.out, DEFAULT_OUT, warn=_warn(args)))
    return 0


def _export_fmu(args) -> int:
    from passive_arm.interop.export import export_fmu_command

    _exported(args, export_fmu_command(args.scenario, args.overrides, args.fmu_dir,
                                       args.out, DEFAULT_OUT, warn=_warn(args)))
    return 0


def _exported(args, text: str) -> None:
    """An export's summary: its last line names the file written."""
    *details, last = text.splitlines()
    if details:
        _summary(args, "\n".join(details))
    print(last)


def _warn(args):
    return lambda message: print(f"passive-arm {args.command}: note: {message}",
                                 file=sys.stderr)


# -- developer tools -----------------------------------------------------------------------

def _bench(args) -> int:
    from passive_arm.devtools.bench import bench, format_table

    if args.repeat < 1:
        raise ValueError(f"--repeat = {args.repeat} must be >= 1")
    report = bench(args.out, args.fmu_dir, repeat=args.repeat, quick=args.quick,
                   long_run=args.long_run, sweep=not args.no_sweep, cases=args.cases,
                   log=_log(args) or (lambda _text: None))
    _summary(args, format_table(report))
    print(f"bench.json in {args.out}")
    return 0


# -- the parser ----------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = argparse.ArgumentParser(
        prog="passive-arm",
        description="FMI co-simulation of a three-link passive manipulator with brakes")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    build = commands.add_parser("build", help="build every FMU (only those whose sources "
                                              "changed)")
    build.add_argument("--out", type=Path, default=DEFAULT_FMU_DIR,
                       help=f"FMU folder (default {DEFAULT_FMU_DIR})")
    build.add_argument("--force", action="store_true", help="rebuild every FMU")
    build.add_argument("--python-only", action="store_true",
                       help="only the Python (pythonfmu) FMUs, not the native ones")
    _add_quiet(build)
    build.set_defaults(func=_build)

    run = commands.add_parser("run", help="run one scenario; write results.csv, run.json, "
                                          "metrics.json and figures")
    run.add_argument("scenario", help="scenario TOML file, or the name of a shipped "
                                      "scenario (see `passive-arm list`)")
    run.add_argument("--out", type=Path, default=None,
                     help=f"output folder (default {DEFAULT_OUT}/<scenario name>)")
    _add_overrides(run)
    _add_fmu_dir(run)
    _add_quiet(run)
    run.add_argument("--animate", action="store_true", help="also write arm.gif")
    run.set_defaults(func=_run)

    listing = commands.add_parser("list", help="list the scenarios, actuators, sensors and "
                                               "FMUs with their variables")
    _add_fmu_dir(listing)
    listing.set_defaults(func=_list)

    paper = commands.add_parser("paper", help="run the paper's experiment with every "
                                              "controller and write report.md")
    _add_study_arguments(paper, DEFAULT_OUT / "paper")
    paper.add_argument("--animate", action="store_true", help="write arm.gif per run")
    paper.add_argument("--no-extras", dest="extras", action="store_false",
                       help="skip the scenarios beyond the paper")
    paper.add_argument("--tune", action="store_true",
                       help="also run the AFSC tuning search and report it")
    paper.add_argument("--no-sensing", dest="sensing", action="store_false",
                       help="skip rechecking the claims under realistic sensing (three "
                            "more runs with the encoder_realistic sensor)")
    paper.set_defaults(func=_paper)

    actuators = commands.add_parser("actuators", help="run CSMC and AFSC with every "
                                                      "actuator model and write a "
                                                      "comparison report.md")
    _add_study_arguments(actuators, DEFAULT_OUT / "actuators")
    actuators.add_argument("--no-variants", dest="variants", action="store_false",
                           help="skip the DC-motor variants that isolate causes")
    actuators.set_defaults(func=_actuators)

    sensors = commands.add_parser("sensors", help="run CSMC, boundary-layer SMC and AFSC with "
                                                  "ideal and encoder sensors (resolution, "
                                                  "speed estimate, noise, delay) and write "
                                                  "report.md with the claims rechecked")
    _add_study_arguments(sensors, DEFAULT_OUT / "sensors")
    sensors.set_defaults(func=_sensors)

    sweep = commands.add_parser(
        "sweep", help="run a parameter sweep / Monte Carlo study on Dask",
        description="Run every co-simulation of a sweep file as a Dask task; write "
                    "sweep.csv (a row per run, as runs finish), sweep.json and figures.")
    sweep.add_argument("sweep_file", help="sweep TOML file, or the name of a shipped sweep")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None,
                       help="worker processes of the embedded local cluster "
                            "(default: one per core)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="submit to an existing Dask scheduler instead")
    sweep.add_argument("--out", type=Path, default=None,
                       help=f"output folder (default {DEFAULT_OUT}/sweeps/<sweep name>)")
    _add_fmu_dir(sweep)
    sweep.add_argument("--resume", action="store_true",
                       help="complete an existing sweep.csv, skipping its runs")
    sweep.add_argument("--max-runs", type=int, default=None, metavar="N",
                       help="allow up to N runs (default: the sweep file's max_runs, "
                            "else 10000)")
    _add_quiet(sweep)
    sweep.set_defaults(func=_sweep)

    for name, default_out, function, help_text in (
            ("export-ssp", f"{DEFAULT_OUT}/<scenario name>.ssp", _export_ssp,
             "write a scenario as an SSP 1.0 archive (libcosim-loadable, events as a "
             "libcosim scenario file)"),
            ("export-fmu", f"{DEFAULT_OUT}/ClosedLoop.fmu", _export_fmu,
             "write a scenario's closed loop as one FMU (fmpy container FMU)")):
        export = commands.add_parser(name, help=help_text)
        export.add_argument("scenario", help="scenario TOML file or shipped scenario name")
        export.add_argument("--out", type=Path, default=None,
                            help=f"file to write (default {default_out})")
        _add_overrides(export, "override, as for `run` (repeatable)")
        _add_fmu_dir(export)
        _add_quiet(export)
        export.set_defaults(func=function)

    bench = commands.add_parser(
        "bench", help="(developer tool) measure run speed, the plain-loop floor, the FMI "
                      "route, libcosim, sweeps and memory against the targets",
        description="Developer tool: benchmark of the co-simulation on this machine.")
    bench.add_argument("--out", type=Path, default=DEFAULT_OUT / "bench",
                       help=f"output folder of bench.json (default {DEFAULT_OUT}/bench)")
    _add_fmu_dir(bench)
    bench.add_argument("--repeat", type=int, default=5,
                       help="timed rounds per case, each after a warm-up (default 5)")
    bench.add_argument("--quick", action="store_true",
                       help="tiny sizes (0.2 s runs, 2-run sweeps): a smoke test")
    bench.add_argument("--long-run", type=float, default=None, metavar="SECONDS",
                       help="simulated length of the long memory run (default 3600)")
    bench.add_argument("--no-sweep", action="store_true", help="skip the sweep cases")
    bench.add_argument("--cases", type=lambda text: text.split(","), default=None,
                       metavar="A,B", help="run only these cases (default: all)")
    _add_quiet(bench)
    bench.set_defaults(func=_bench)
    return parser


def _terminate_as_interrupt(signum, _frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    args = build_parser().parse_args(sys.argv[1:] if argv is None else list(argv))
    # SIGTERM behaves as Ctrl-C: the command stops, cleans up and says so.
    previous = signal.signal(signal.SIGTERM, _terminate_as_interrupt)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt as interruption:
        folder = getattr(interruption, "folder", None)
        where = f"; partial results in {folder}" if folder is not None else ""
        if detail := getattr(interruption, "detail", None):
            where += f" ({detail})"
        print(f"passive-arm {args.command}: interrupted{where}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader of the output went away (`passive-arm list | head`).
        sys.stderr.close()
        return 0
    except (ValueError, OSError) as exc:
        # Bad input (scenario, override, file): the message names it; no traceback.
        print(f"passive-arm {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USER_ERROR
    finally:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    raise SystemExit(main())
