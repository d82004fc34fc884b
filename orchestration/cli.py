"""The ``passive-arm`` command line.

``build``, ``run`` and ``list`` live here; every other subcommand lives in its own module,
named in :data:`COMMAND_MODULES`, which exposes ``add_parser(subparsers)``: it adds the
parser of that name and sets ``func`` (called with the parsed arguments, returns the exit
code) with ``parser.set_defaults(func=...)``. Adding a subcommand is one line in that
tuple. A module is imported only when its subcommand is the one run (some import heavy
packages); for ``--help`` the others are listed with the help text of the tuple.

Everything is written under the output folder given (default ``passive-arm-out/`` in the
current folder). User errors (a bad scenario, a missing file, a failed run) end with a
one-line cause on stderr and a non-zero exit code, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import re
import sys
from pathlib import Path

DEFAULT_OUT = Path("passive-arm-out")
DEFAULT_FMU_DIR = DEFAULT_OUT / "fmus"
# (subcommand, module whose add_parser(subparsers) adds it, help). A module may add several
# subcommands; one not written yet is left out, so the subcommands can land in any order.
COMMAND_MODULES = (
    ("paper", "passive_arm.studies.paper", "run the paper's experiment with every controller and "
                                     "write report.md"),
    ("actuators", "passive_arm.studies.actuators", "run CSMC and AFSC with every actuator model "
                                             "and write a comparison report.md"),
    ("sweep", "passive_arm.studies.sweep", "run a parameter sweep / Monte Carlo study on Dask"),
    ("export-ssp", "passive_arm.interop.export", "export a scenario as an SSP 1.0 archive"),
    ("export-fmu", "passive_arm.interop.export", "export a scenario's closed loop as one FMU"),
    ("bench", "passive_arm.devtools.bench", "measure the co-simulation's speed and memory"),
)

EXIT_FAILED_RUN = 1
EXIT_USER_ERROR = 2
EXIT_INTERRUPTED = 130



def add_study_arguments(parser: argparse.ArgumentParser, default_out: Path) -> None:
    """The options of the studies that run several scenarios into one report (``paper``,
    ``actuators``): ``--out``, ``--fmu-dir``, ``--set``, ``--stop-time``, ``--quiet``."""
    parser.add_argument("--out", type=Path, default=default_out,
                        help=f"output folder (default {default_out})")
    parser.add_argument("--fmu-dir", "--fmus", dest="fmu_dir", type=Path,
                        default=DEFAULT_FMU_DIR,
                        help=f"FMU build folder, built when stale (default {DEFAULT_FMU_DIR})")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override applied to every scenario")
    parser.add_argument("--stop-time", type=float, default=None, metavar="SECONDS",
                        help="shorten every run to SECONDS, events scaled (a quick look)")
    parser.add_argument("--quiet", action="store_true", help="no progress output")

def _one_line(text) -> str:
    return " | ".join(line.strip() for line in str(text).splitlines() if line.strip())


# -- build ---------------------------------------------------------------------------------

def _add_build(subparsers) -> None:
    parser = subparsers.add_parser("build", help="build every FMU (only those whose "
                                                 "sources changed)")
    parser.add_argument("--out", type=Path, default=DEFAULT_FMU_DIR,
                        help=f"FMU folder (default {DEFAULT_FMU_DIR})")
    parser.add_argument("--force", action="store_true", help="rebuild every FMU")
    parser.set_defaults(func=_build)


def _build(args) -> int:
    from passive_arm.fmus.build import build_all

    for name, path in build_all(args.out, force=args.force).items():
        print(f"{name}: {path}")
    return 0


# -- run -----------------------------------------------------------------------------------

def _add_run(subparsers) -> None:
    parser = subparsers.add_parser("run", help="run one scenario; write results.csv, "
                                               "run.json, metrics.json and figures")
    parser.add_argument("scenario", help="scenario TOML file, or the name of a shipped "
                                         "scenario (see `passive-arm list`)")
    parser.add_argument("--out", type=Path, default=None,
                        help=f"output folder (default {DEFAULT_OUT}/<scenario name>)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="override: component.variable=value, experiment.<key>=value, "
                             "actuator=<name> (repeatable)")
    parser.add_argument("--fmu-dir", type=Path, default=DEFAULT_FMU_DIR,
                        help=f"FMU build folder, built when stale (default {DEFAULT_FMU_DIR})")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--animate", action="store_true", help="also write arm.gif")
    parser.set_defaults(func=_run)


def _optional(module_name: str):
    """A module of this package, or None if it is not there."""
    if importlib.util.find_spec(module_name) is None:
        return None
    return importlib.import_module(module_name)


def result_writers(animate: bool = False) -> list:
    """The writers ``run`` adds after results.csv and run.json: metrics.json, the
    figures and (with ``animate``) arm.gif, from the modules that provide them."""
    from passive_arm.engine.results import write_whole

    writers = []
    metrics = _optional("passive_arm.reporting.metrics")
    if metrics is not None:
        def write_metrics(result, out_dir):
            if len(result.time) == 0:
                return
            try:
                values = metrics.compute_metrics(result, result.scenario)
            except ValueError as exc:  # e.g. a system without the controller's signals
                print(f"passive-arm run: no metrics.json: {_one_line(exc)}", file=sys.stderr)
                return
            write_whole(Path(out_dir) / "metrics.json",
                        json.dumps(values, indent=1, default=str))
        writers.append(write_metrics)
    plots = _optional("passive_arm.reporting.plots")
    if plots is not None:
        def write_figures(result, out_dir):
            if len(result.time) > 1:
                plots.write_figures(result, out_dir)
        writers.append(write_figures)
    animation = _optional("passive_arm.reporting.animation") if animate else None
    if animation is not None:
        def write_animation(result, out_dir):
            if len(result.time) > 1:
                animation.write_animation(result, Path(out_dir) / "arm.gif")
        writers.append(write_animation)
    return writers


def _run(args) -> int:
    from passive_arm.engine.master import run
    from passive_arm.engine.results import write_run
    from passive_arm.engine.scenario import load_scenario

    scenario = load_scenario(args.scenario, args.overrides)
    out_dir = args.out if args.out is not None else DEFAULT_OUT / scenario.name
    progress = not args.quiet and sys.stderr.isatty()
    result = run(scenario, args.fmu_dir, progress=progress)
    write_run(result, out_dir, extra_writers=result_writers(args.animate))
    simulated = result.time[-1] if len(result.time) else 0.0
    if not result.ok:
        print(f"passive-arm run: {scenario.name} FAILED at t = {simulated:.6g} s: "
              f"{_one_line(result.error)}; partial results in {out_dir}", file=sys.stderr)
        return EXIT_FAILED_RUN
    factor = scenario.stop_time / result.wall_time_s if result.wall_time_s > 0 else 0.0
    print(f"{scenario.name}: {result.steps_done} steps, {scenario.stop_time:g} s simulated "
          f"in {result.wall_time_s:.2f} s ({factor:.0f}x real time); results in {out_dir}")
    return 0


# -- list ----------------------------------------------------------------------------------

def _add_list(subparsers) -> None:
    parser = subparsers.add_parser("list", help="list the scenarios, actuators and FMUs "
                                                "with their variables")
    parser.add_argument("--fmu-dir", type=Path, default=DEFAULT_FMU_DIR,
                        help=f"FMU build folder, built when stale (default {DEFAULT_FMU_DIR})")
    parser.set_defaults(func=_list)


def _first_sentence(text: str, width: int = 110) -> str:
    text = re.split(r"(?<=\.)\s+(?=[A-Z])", " ".join(text.split()), maxsplit=1)[0]
    return text if len(text) <= width else text[:width - 3] + "..."


def _list(args) -> int:
    from passive_arm.fmus.build import build_all
    from passive_arm.engine.fmi import model_description, unit_of
    from passive_arm.engine.scenario import (ACTUATOR_DIR, SCENARIO_DIR, ScenarioError,
                                        load_scenario, read_toml)

    print(f"Scenarios ({SCENARIO_DIR}):")
    for path in sorted(SCENARIO_DIR.glob("*.toml")):
        try:
            scenario = load_scenario(path)
            what = f"{scenario.stop_time:g} s, {_first_sentence(scenario.description)}"
        except ScenarioError as exc:
            what = f"(does not load: {_one_line(exc)})"
        print(f"  {path.stem:24s} {what}")
    print(f"\nActuators (actuator = <name>, {ACTUATOR_DIR}):")
    for path in sorted(ACTUATOR_DIR.glob("*.toml")):
        try:
            description = read_toml(path).get("description", "")
        except ScenarioError as exc:
            description = f"(does not load: {_one_line(exc)})"
        print(f"  {path.stem:24s} {_first_sentence(description)}")
    print(f"\nFMUs ({args.fmu_dir}):")
    for name, path in build_all(args.fmu_dir).items():
        md = model_description(path)
        print(f"  {name}: {_first_sentence(md.description or '')}")
        for causality in ("parameter", "input", "output"):
            for v in md.modelVariables:
                if v.causality == causality:
                    unit = unit_of(v) or "-"
                    print(f"    {causality:9s} {v.name:20s} {v.type:7s} {unit:10s} "
                          f"{v.description or ''}")
    return 0


# -- entry point ---------------------------------------------------------------------------

def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser; the module of ``command`` (if it is one of
    :data:`COMMAND_MODULES`) is imported to add its real parser."""
    parser = argparse.ArgumentParser(
        prog="passive-arm",
        description="FMI co-simulation of a three-link passive manipulator with brakes")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_build(subparsers)
    _add_run(subparsers)
    _add_list(subparsers)
    available = [entry for entry in COMMAND_MODULES
                 if importlib.util.find_spec(entry[1]) is not None]
    for name, module_name, _help in available:
        if name == command:
            module = importlib.import_module(module_name)
            if hasattr(module, "add_parser"):
                module.add_parser(subparsers)
    for name, _module, help_text in available:
        if name not in subparsers.choices:
            subparsers.add_parser(name, help=help_text).set_defaults(
                func=lambda _args, n=name: _unavailable(n))
    return parser


def _unavailable(name: str) -> int:
    raise ValueError(f"subcommand {name!r} is not available yet")


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    args = build_parser(command).parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print(f"passive-arm {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (ValueError, OSError) as exc:
        # Bad input (scenario, override, file): the message names it; no traceback.
        print(f"passive-arm {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USER_ERROR


if __name__ == "__main__":
    raise SystemExit(main())
