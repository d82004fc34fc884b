"""``passive-arm actuators``: what actuator dynamics cost each controller.

Runs the conventional sliding controller (CSMC) and the adaptive fuzzy sliding controller
(AFSC) of the paper scenario (``paper_csmc.toml``, ``paper_afsc.toml``) with every actuator
fragment of ``orchestration/scenarios/actuators/`` (``direct``, the paper's assumption
without an actuator FMU; ``ideal``; ``torque_loop``; ``dc_motor``, where the controller
decides the motor voltage), each through the run pipeline, and writes ``report.md``
(:mod:`passive_arm.reporting.actuator_report`). The DC-motor variants of :data:`VARIANTS`
each change one thing, to show what causes a cost.
"""

from __future__ import annotations

import math
from pathlib import Path

from fmpy import read_model_description

from passive_arm.controller.current_loop import design_current_loop
from passive_arm.engine.scenario import actuator_names
from passive_arm.fmus.build import build_all
from passive_arm.reporting.actuator_report import (ActuatorRun, actuator_numbers,
                                                   write_comparison_figure, write_report)
from passive_arm.reporting.metrics import verdict
from passive_arm.reporting.plots import run_colours
from passive_arm.studies.paper import load
from passive_arm.studies.pipeline import METRICS, RESULTS, run_to_folder

CONTROLLERS = (("CSMC", "paper_csmc"), ("AFSC", "paper_afsc"))
# Variants that isolate a cause: (controller, scenario, key, overrides, what changes).
VARIANTS = (
    ("CSMC", "paper_csmc", "loop20hz", ("controller.current_loop_bandwidth=125.66370614359172",),
     "current loop crossover 20 Hz instead of 100 Hz"),
    ("CSMC", "paper_csmc", "damped_gear", ("actuator.gear_damping=50.0",),
     "gear damping 50 instead of 5 N·m·s/rad"),
    ("AFSC", "paper_afsc", "no_gear_friction", ("actuator.friction_coulomb=0.0",),
     "no Coulomb friction in motor and gear (0.8 N·m at the joint by default)"),
)
"""DC-motor variants run after the comparison, each changing one thing."""
ZOOM_S = 0.25
"""Length of the zoomed figures (s), short enough to see single controller samples."""
# Nominal motor constants the controller's current loop is designed from.
LOOP_PARAMETERS = ("motor_resistance", "motor_inductance", "current_loop_bandwidth")


def _controller_defaults(fmu_dir: Path) -> dict:
    md = read_model_description(str(Path(fmu_dir) / "SlidingController.fmu"))
    return {v.name: float(v.start) for v in md.modelVariables
            if v.name in LOOP_PARAMETERS}


def current_loop_analysis(scenario: dict, fmu_dir: Path):
    """The current-loop design the controller of a voltage-output scenario uses."""
    params = {**_controller_defaults(fmu_dir),
              **scenario["components"]["controller"]["parameters"]}
    return design_current_loop(params["motor_resistance"], params["motor_inductance"],
                               scenario["experiment"]["step"],
                               params["current_loop_bandwidth"])


def run_one(controller: str, scenario_name: str, actuator: str, out_dir: Path,
            fmu_dir: Path, overrides=(), stop_time=None, progress=False,
            variant: tuple = ("", (), "")) -> ActuatorRun:
    """Run one controller with one actuator (and a variant's overrides); write its folder."""
    key, variant_overrides, what = variant
    scenario = load(scenario_name, [*overrides, f"actuator={actuator}", *variant_overrides],
                    stop_time)
    folder = f"{scenario.name}-{actuator}" + (f"-{key}" if key else "")
    run = run_to_folder(scenario, out_dir / folder, fmu_dir, outputs=(RESULTS, METRICS),
                        progress=progress, build=False)
    result = run.result
    numbers = actuator_numbers(result) if len(result.time) > 1 else {}
    return ActuatorRun(controller, actuator, what, folder, result.status,
                       result.error or "", run.metrics, numbers, result)


def _verdict(run: ActuatorRun) -> str:
    """The run's verdict (from its status alone when its metrics could not be computed)."""
    return run.metrics["verdict"] if run.metrics else verdict({"status": run.status})


def run_actuators(out_dir, fmu_dir, overrides=(), stop_time=None, progress=False, log=None,
                  actuators=None, variants=VARIANTS) -> Path:
    """Every controller with every actuator (default: every shipped actuator fragment), and
    the report; returns ``report.md``."""
    actuators = actuator_names() if actuators is None else actuators
    out_dir, fmu_dir = Path(out_dir), Path(fmu_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    build_all(fmu_dir)
    runs = []
    for controller, scenario_name in CONTROLLERS:
        for actuator in actuators:
            run = run_one(controller, scenario_name, actuator, out_dir, fmu_dir, overrides,
                          stop_time, progress)
            runs.append(run)
            if log:
                log(f"{controller} + {actuator}: {_verdict(run)}")
    for controller, scenario_name, key, variant_overrides, what in variants:
        run = run_one(controller, scenario_name, "dc_motor", out_dir, fmu_dir, overrides,
                      stop_time, progress, variant=(key, variant_overrides, what))
        runs.append(run)
        if log:
            log(f"{controller} + dc_motor ({what}): {_verdict(run)}")
    figures = []
    # One colour per actuator in both controllers' figures, whichever runs failed.
    colours = run_colours(actuators)
    for controller, _ in CONTROLLERS:
        mine = [r for r in runs if r.controller == controller and not r.variant
                and len(r.result.time) > 1]
        if not mine:
            continue
        key = controller.lower()
        end = min(float(r.result.time[-1]) for r in mine)
        figures.append(write_comparison_figure(mine, out_dir / f"{key}_actuators.png",
                                               colours))
        middle = 0.5 * end
        figures.append(write_comparison_figure(
            mine, out_dir / f"{key}_actuators_zoom.png", colours,
            window=(middle, min(end, middle + ZOOM_S))))
    loop = None
    dc_scenario = load(CONTROLLERS[0][1], [*overrides, "actuator=dc_motor"], stop_time)
    if "dc_motor" in actuators:
        loop = current_loop_analysis(dc_scenario.to_dict(), fmu_dir)
    supply = dc_scenario.components["actuator"].parameters.get("voltage_max", math.nan)
    report = write_report(out_dir, runs, loop, [f.name for f in figures], supply,
                          load(CONTROLLERS[0][1], overrides, stop_time).description)
    return report
