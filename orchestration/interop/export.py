"""Exports of a scenario for other tools (``passive-arm export-ssp`` and ``export-fmu``).

:func:`export_ssp_command` writes the system as an SSP 1.0 archive (see
:mod:`passive_arm.interop.ssp`; libcosim runs it, events included),
:func:`export_fmu_command` the closed loop as one FMU (see
:mod:`passive_arm.interop.container`; its events become input changes the host applies).
Both build stale FMUs first and take the same overrides as a run.
"""

from __future__ import annotations

from pathlib import Path


def _load(scenario_name, overrides, fmu_dir, warn):
    """The scenario and its FMUs (model identifier -> path, of the scenario's
    implementation and FMI version), built when stale and checked."""
    from passive_arm.engine.scenario import load_scenario
    from passive_arm.engine.system import check_against_fmus, resolve_fmus

    scenario = load_scenario(scenario_name, overrides)
    # Every FMU the scenario names is read and checked (a corrupt one is named) before
    # anything is written.
    paths = resolve_fmus(scenario, fmu_dir)
    check_against_fmus(scenario, paths)
    if scenario.scheme != "jacobi" and warn is not None:
        warn(f"the scenario couples {scenario.scheme}; libcosim and the container FMU "
             "couple Jacobi-like (every component steps on the outputs of t_k); use --set "
             "experiment.scheme=jacobi to compare with `run`")
    return scenario, {scenario.components[name].fmu: path for name, path in paths.items()
                      if not scenario.components[name].fmu.endswith(".fmu")}


def export_ssp_command(scenario_name, overrides, fmu_dir, out: Path | None, default_dir,
                       warn=None) -> str:
    """Write the scenario as an SSP archive at ``out`` (default
    ``default_dir/<scenario name>.ssp``); a one-line summary."""
    from passive_arm.interop.ssp import SCENARIO_RESOURCE, export_ssp, libcosim_scenario

    scenario, fmu_paths = _load(scenario_name, overrides, fmu_dir, warn)
    if scenario.fmi_version == "3.0" and warn is not None:
        warn("the SSP holds FMI 3.0 FMUs: libcosim loads FMI 2.0 only")
    path = export_ssp(scenario, fmu_paths,
                      out if out is not None else Path(default_dir) / f"{scenario.name}.ssp")
    events = libcosim_scenario(scenario.to_dict())
    detail = (f"; {len(events['events'])} event action(s) in {SCENARIO_RESOURCE}"
              if events else "")
    return (f"{scenario.name}: {len(scenario.components)} components, "
            f"{len(scenario.connections)} connections{detail} -> {path}")


def export_fmu_command(scenario_name, overrides, fmu_dir, out: Path | None, default_dir,
                       warn=None) -> str:
    """Write the scenario's closed loop as one FMU at ``out`` (default
    ``default_dir/ClosedLoop.fmu``); a summary: a line per event the host has to apply,
    then the line naming the file."""
    from fmpy import read_model_description

    from passive_arm.interop.container import export_closed_loop_fmu

    scenario, fmu_paths = _load(scenario_name, overrides, fmu_dir, warn)
    if scenario.fmi_version != "2.0":
        raise ValueError(f"fmi_version = {scenario.fmi_version}: fmpy's container FMU holds "
                         "FMI 2.0 components; export with fmi_version = 2.0")
    path = export_closed_loop_fmu(
        scenario, fmu_paths, out if out is not None else Path(default_dir) / "ClosedLoop.fmu")
    free = [v.name for v in read_model_description(str(path)).modelVariables
            if v.causality == "input"]
    lines = []
    for event in scenario.events:
        changes = ", ".join(f"{k} = {v}" for k, v in event.values.items())
        lines.append(f"event at t = {event.time:g} s is not in the FMU: the host sets "
                     f"{changes}")
    lines.append(f"{scenario.name}: closed loop of {', '.join(scenario.components)} -> "
                 f"{path}; free inputs: {', '.join(free) or 'none'}")
    return "\n".join(lines)
