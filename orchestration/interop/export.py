"""``passive-arm export-ssp`` and ``passive-arm export-fmu``: a scenario for other tools.

``export-ssp SCENARIO --out FILE.ssp`` writes the system as an SSP 1.0 archive (see
:mod:`passive_arm.interop.ssp`; libcosim runs it, events included), ``export-fmu SCENARIO --out
ClosedLoop.fmu`` the closed loop as one FMU (see :mod:`passive_arm.interop.container`; its events
become input changes the host applies). Both build stale FMUs first and take the same
``--set`` overrides as ``run``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from passive_arm.cli import DEFAULT_FMU_DIR


def add_parser(subparsers) -> None:
    """Add the ``export-ssp`` and ``export-fmu`` subcommands."""
    for name, default_out, function, help_text in (
            ("export-ssp", "system.ssp", _export_ssp,
             "write a scenario as an SSP 1.0 archive (libcosim-loadable, events as a "
             "libcosim scenario file)"),
            ("export-fmu", "ClosedLoop.fmu", _export_fmu,
             "write a scenario's closed loop as one FMU (fmpy container FMU)")):
        parser = subparsers.add_parser(name, help=help_text)
        parser.add_argument("scenario", help="scenario TOML file or shipped scenario name")
        parser.add_argument("--out", type=Path, default=Path(default_out),
                            help=f"file to write (default {default_out})")
        parser.add_argument("--set", dest="overrides", action="append", default=[],
                            metavar="KEY=VALUE", help="override, as for `run` (repeatable)")
        parser.add_argument("--fmu-dir", type=Path, default=DEFAULT_FMU_DIR,
                            help=f"FMU build folder, built when stale (default "
                                 f"{DEFAULT_FMU_DIR})")
        parser.set_defaults(func=function)


def _load(args):
    from passive_arm.fmus.build import build_all
    from passive_arm.engine.scenario import load_scenario

    scenario = load_scenario(args.scenario, args.overrides)
    if scenario.scheme != "jacobi":
        print(f"passive-arm {args.command}: note: the scenario couples {scenario.scheme}; "
              "libcosim and the container FMU couple Jacobi-like (every component steps on "
              "the outputs of t_k); use --set experiment.scheme=jacobi to compare with "
              "`run`", file=sys.stderr)
    return scenario, build_all(args.fmu_dir)


def _export_ssp(args) -> int:
    from passive_arm.interop.ssp import SCENARIO_RESOURCE, export_ssp, libcosim_scenario

    scenario, fmu_paths = _load(args)
    path = export_ssp(scenario, fmu_paths, args.out)
    events = libcosim_scenario(scenario.to_dict())
    detail = (f"; {len(events['events'])} event action(s) in {SCENARIO_RESOURCE}"
              if events else "")
    print(f"{scenario.name}: {len(scenario.components)} components, "
          f"{len(scenario.connections)} connections{detail} -> {path}")
    return 0


def _export_fmu(args) -> int:
    from fmpy import read_model_description

    from passive_arm.interop.container import export_closed_loop_fmu

    scenario, fmu_paths = _load(args)
    path = export_closed_loop_fmu(scenario, fmu_paths, args.out)
    free = [v.name for v in read_model_description(str(path)).modelVariables
            if v.causality == "input"]
    print(f"{scenario.name}: closed loop of {', '.join(scenario.components)} -> {path}; "
          f"free inputs: {', '.join(free) or 'none'}")
    for event in scenario.events:
        changes = ", ".join(f"{k} = {v}" for k, v in event.values.items())
        print(f"  event at t = {event.time:g} s is not in the FMU: the host sets {changes}")
    return 0
