"""``passive-arm paper``: the paper's experiment as a co-simulation, and its report.

Runs each controller of :data:`PAPER_RUNS` on the paper scenario (``paper.toml`` and one
small file per controller extending it) and the scenarios beyond the paper of
:data:`EXTRA_RUNS` through the co-simulation master, writes each run's folder (results,
``run.json``, ``metrics.json``, figures, optionally an animation) and ``report.md`` at the
top of the output folder, with every claim of the paper judged by
:mod:`passive_arm.reporting.report`'s rules.

``--tune`` runs the small search that chose ``paper_afsc_tuned.toml`` (:func:`tune_afsc`)
and adds its table to the report. The claims are also decided again under realistic sensing
(:func:`realistic_sensing`: the CSMC and AFSC runs once more with the ``encoder_realistic``
sensor fragment), one line per claim in the report; ``passive-arm sensors`` is the full
sensor study.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import os
import re
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from passive_arm.engine.results import write_whole
from passive_arm.engine.scenario import Scenario, load_scenario
from passive_arm.fmus.build import build_all
from passive_arm.reporting.metrics import FINAL_WINDOW_S, compute_metrics
from passive_arm.reporting.figure_worker import FigureWorker
from passive_arm.reporting.report import (CHATTER_HF_SHARE_MAX, RunEntry, fmt, judge_claims,
                                          write_report)
from passive_arm.reporting.sensor_report import claim_change_lines, describe_sensor
from passive_arm.studies.pipeline import ALL_OUTPUTS, ANIMATION, run_to_folder
from passive_arm.studies.sensing import REALISTIC, run_sensed

BASE_SCENARIO = "paper"


@dataclass(frozen=True)
class PaperRun:
    """One run of the reproduction: report label, claim role, scenario name."""

    label: str
    role: str
    scenario: str


PAPER_RUNS = (
    PaperRun("CSMC", "csmc", "paper_csmc"),
    PaperRun("Boundary-layer SMC", "boundary_layer", "paper_boundary_layer"),
    PaperRun("AFSC (paper constants)", "afsc", "paper_afsc"),
    PaperRun("AFSC (tuned, not the paper's)", "afsc_tuned", "paper_afsc_tuned"),
)
EXTRA_RUNS = (
    PaperRun("Vertical plane, CSMC", "extra", "vertical"),
    PaperRun("Point-to-point positioning (supervisor)", "extra", "point_to_point"),
    PaperRun("Brake 2 with finite capacity", "extra", "brake_slip"),
)

SENSED_ROLES = ("csmc", "afsc", "afsc_tuned")
"""The runs the claims need, run again under realistic sensing."""
SENSING_FOLDER = "realistic-sensing"

SLIP_DETECT_RAD = 1e-3
"""Motion of a braked joint taken as the start of a slip."""

# The search of tune_afsc: the adaptation constant and the (common) width of the input
# sets, which the paper says governs the speed of convergence.
TUNE_GAMMAS = (0.07, 0.7, 7.0, 70.0)
TUNE_WIDTHS = (0.25, 0.5, 1.0, 2.0)


def load(name: str, overrides=(), stop_time: float | None = None):
    """Load a scenario; with ``stop_time``, shortened to it with its events scaled.

    Shortening keeps the shape of the experiment (the payload change at the same fraction
    of the run), which an ``experiment.stop_time`` override alone cannot: an event after
    the stop time is an error. Where the description states the full run's times (its
    length, an event's time), each is followed by this run's (``24 s [here 4 s]``), so
    the report's scenario paragraph tells the times that ran.
    """
    scenario = load_scenario(name, overrides)
    if stop_time is None:
        return scenario
    if not (math.isfinite(stop_time) and stop_time > 0.0):
        raise ValueError(f"stop_time = {stop_time!r} must be finite and > 0")
    data = scenario.to_dict()
    scale = stop_time / data["experiment"]["stop_time"]
    data["experiment"]["stop_time"] = stop_time
    step = data["experiment"]["step"]
    shortened = {scenario.stop_time: stop_time}
    for event in data["events"]:
        # On the step grid, where the master fires events anyway.
        full_time, event["time"] = event["time"], round(event["time"] * scale / step) * step
        shortened.setdefault(full_time, event["time"])
    pattern = "|".join(rf"(?<![\d.]){re.escape(f'{t:g}')} s\b" for t in shortened)
    if re.search(pattern, scenario.description):
        data["experiment"]["description"] = (
            f"Shortened by --stop-time to {stop_time:g} s: each time of the full "
            "experiment below is followed by this run's in brackets. "
            + re.sub(pattern, lambda match: f"{match[0]} [here "
                     f"{shortened[float(match[0][:-2])]:g} s]", scenario.description))
    return Scenario.from_dict(data, scenario.source, scenario.origins)


def run_one(spec: PaperRun, out_dir: Path, fmu_dir: Path, overrides=(), progress=False,
            animate=False, stop_time=None, figure_worker=None):
    """Run one scenario and write its folder; return ``(RunEntry, RunFolder)``. With a
    ``figure_worker`` the figures may still be being drawn: :func:`complete` the run."""
    scenario = load(spec.scenario, overrides, stop_time)
    outputs = (*ALL_OUTPUTS, ANIMATION) if animate else ALL_OUTPUTS
    run = run_to_folder(scenario, out_dir / scenario.name, fmu_dir, outputs=outputs,
                        label=spec.label, progress=progress, build=False,
                        figure_worker=figure_worker, defer=True)
    result = run.result
    if run.metrics is None:
        raise ValueError(f"{spec.scenario}: no metrics: {run.metrics_error}")
    entry = RunEntry(label=spec.label, role=spec.role, metrics=run.metrics,
                     scenario=scenario.to_dict(), folder=scenario.name,
                     status=result.status, error=result.error or "",
                     wall_time_s=result.wall_time_s)
    if figure_worker is None:
        complete(run, entry, out_dir)
    return entry, run


def complete(run, entry: RunEntry, out_dir: Path) -> None:
    """Put a run's folder in place once its figures are drawn; list them in its entry."""
    entry.figures = [str(p.relative_to(out_dir)) for p in run.complete().figures]


def _final_value(result, name):
    values = result.signals.get(name)
    return float(values[-1]) if values is not None and len(values) else math.nan


def extra_findings(entry: RunEntry, result) -> list[str]:
    """Computed findings of a run beyond the paper, by the scenario it ran."""
    params = entry.scenario["components"]
    plant = params.get("plant", {}).get("parameters", {})
    ctrl = params.get("controller", {}).get("parameters", {})
    m = entry.metrics
    drift = m.get("drift", {})
    lines = [f"verdict **{m['verdict']}** (rule under Metrics): max |e| over the last "
             f"{FINAL_WINDOW_S:g} s = {fmt(m['final_abs_error'])} rad, torque command at "
             f"its limit in {fmt(100.0 * m['torque_limit_share'], 3)} % of the samples",
             f"run {entry.status}, simulated to t = {fmt(m['end_time'])} s of "
             f"{fmt(entry.scenario['experiment']['stop_time'])} s; max |tau1_cmd| = "
             f"{fmt(m['windows']['whole']['max_abs_u'])} N·m; joint drifts max |qi - qi(0)| "
             + ", ".join(f"{k} = {fmt(v)} rad" for k, v in drift.items())]
    if int(ctrl.get("mode", 3)) == 0:
        for i in (1, 2, 3):
            target = float(ctrl.get(f"target_q{i}", 0.0))
            q_end = _final_value(result, f"plant.q{i}")
            lines.append(f"joint {i}: target {fmt(target)} rad, final {fmt(q_end)} rad, "
                         f"error {fmt(q_end - target)} rad")
    for j in (2, 3):
        capacity = plant.get(f"brake{j}_capacity")
        torque = result.signals.get(f"plant.brake{j}_torque")
        if capacity is not None and torque is not None and len(torque):
            q = np.asarray(result.signals[f"plant.q{j}"], float)
            moved = np.flatnonzero(np.abs(q - q[0]) > SLIP_DETECT_RAD)
            first = f"{fmt(float(result.time[moved[0]]))} s" if moved.size else "never"
            lines.append(f"brake {j}: capacity {fmt(capacity)} N·m, max |brake torque| "
                         f"{fmt(float(np.max(np.abs(torque))))} N·m; joint {j} first moved "
                         f"more than {SLIP_DETECT_RAD:g} rad at {first}, by "
                         f"{fmt(drift.get(f'q{j}'))} rad at most")
    singular = result.signals.get("controller.singular")
    if singular is not None and len(singular) and np.any(np.asarray(singular) > 0.5):
        share = float(np.mean(np.asarray(singular) > 0.5))
        lines.append(f"controller lost the coupling (singular = 1, torque held) in "
                     f"{fmt(100.0 * share, 3)} % of the samples")
    inclination = float(plant.get("inclination", 0.0))
    if inclination != 0.0:
        lines.append(f"plane inclination {fmt(inclination)} rad: joint 1 drift "
                     f"{fmt(drift.get('q1'))} rad (the internal dynamics)")
    return lines


def realistic_sensing(entries: list[RunEntry], out_dir: Path, fmu_dir: Path, overrides=(),
                      progress=False, stop_time=None, log=None) -> list[str]:
    """The claims decided again with the :data:`~passive_arm.studies.sensing.REALISTIC`
    sensor: one report line per claim, saying whether its verdict changes.

    Runs the :data:`SENSED_ROLES` of :data:`PAPER_RUNS` with ``sensor=encoder_realistic``
    into ``out_dir / SENSING_FOLDER``, judges every AFSC run against that CSMC run on the
    true tracking error (:mod:`passive_arm.studies.sensing`) and compares with the verdicts
    of ``entries`` (the runs without a sensor).
    """
    sensed, scenario = {}, None
    for spec in PAPER_RUNS:
        if spec.role not in SENSED_ROLES:
            continue
        scenario = load(spec.scenario, [*overrides, *REALISTIC.all_overrides], stop_time)
        run = run_sensed(scenario, out_dir / SENSING_FOLDER / scenario.name, fmu_dir,
                         progress=progress)
        if log:
            log(f"{spec.label}, realistic sensing: {run.metrics['verdict']}, "
                f"{run.wall_time_s:.2f} s wall")
        sensed[spec.role] = (run.metrics,
                             scenario.components["controller"].parameters)
    csmc = next(e for e in entries if e.role == "csmc")
    baseline = {e.label: judge_claims(e, csmc) for e in entries
                if e.role in SENSED_ROLES and e.role != "csmc"}
    realistic = {e.label: judge_claims(sensed[e.role][0], sensed["csmc"][0],
                                       sensed[e.role][1])
                 for e in entries if e.role in sensed and e.role != "csmc"}
    sensing = (f"{describe_sensor(scenario.to_dict(), short=True)} "
               f"(`--set sensor={REALISTIC.sensor}`)")
    return ([f"The CSMC and AFSC runs again with a sensor between plant and controller: "
             f"{describe_sensor(scenario.to_dict())} (the fragment "
             f"`{REALISTIC.sensor}`, runs in `{SENSING_FOLDER}/`); the same rules on the true "
             "tracking error. `passive-arm sensors` runs every resolution, speed estimate, "
             "noise and delay.", ""]
            + claim_change_lines(baseline, realistic, sensing))


def tune_afsc(out_dir: Path, fmu_dir: Path, overrides=(), gammas=TUNE_GAMMAS,
              widths=TUNE_WIDTHS, progress=False, stop_time=None, log=None
              ) -> tuple[dict, list[dict]]:
    """Grid search of the AFSC's adaptation constant and input-set width.

    Every point runs ``paper_afsc`` with ``gamma`` and all five ``mf_width_i`` set; the
    objective is the whole-run IAE of the tracking error, among runs that complete and
    whose torque keeps the chattering-free share (high-frequency power share <=
    :data:`passive_arm.reporting.report.CHATTER_HF_SHARE_MAX`). ``log`` gets a line per
    point run, as :func:`run_paper`'s runs do.

    Returns
    -------
    best : dict or None
        The best row.
    rows : list of dict
        One per grid point: gamma, width, status, iae, rms_error, hf_share_u, tv_u,
        max_abs_u, eligible. Also written to ``out_dir / "tuning.csv"``.
    """
    from passive_arm.engine.master import run

    log = log or (lambda _message: None)
    rows = []
    points = list(itertools.product(gammas, widths))
    for number, (gamma, width) in enumerate(points, 1):
        point = [f"controller.gamma={gamma!r}"] + [f"controller.mf_width_{i}={width!r}"
                                                   for i in range(1, 6)]
        scenario = load("paper_afsc", [*overrides, *point], stop_time)
        result = run(scenario, fmu_dir, progress=progress, build=False)
        metrics = compute_metrics(result, scenario.to_dict())
        w = metrics["windows"]["whole"]
        hf = w["hf_share_u"]
        eligible = (result.status == "ok" and hf is not None and math.isfinite(hf)
                    and hf <= CHATTER_HF_SHARE_MAX)
        rows.append({"gamma": gamma, "width": width, "status": result.status,
                     "iae": w["iae"], "rms_error": w["rms_error"], "hf_share_u": hf,
                     "tv_u": w["tv_u"], "max_abs_u": w["max_abs_u"], "eligible": eligible})
        log(f"tuning {number}/{len(points)}, gamma = {gamma:g}, width = {width:g} rad/s: "
            f"{metrics['verdict']}, IAE {w['iae']:.4g} rad·s, {result.wall_time_s:.2f} s wall")
    candidates = [r for r in rows if r["eligible"]]
    best = min(candidates, key=lambda r: r["iae"]) if candidates else None
    out_dir.mkdir(parents=True, exist_ok=True)
    stream = io.StringIO()
    writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    write_whole(out_dir / "tuning.csv", stream.getvalue())
    return best, rows


def _tuning_lines(best, rows) -> list[str]:
    lines = ["## Tuning search (`--tune`)", "",
             f"paper_afsc with gamma in {list(TUNE_GAMMAS)} x every mf_width_i in "
             f"{list(TUNE_WIDTHS)} rad/s; objective: whole-run IAE among runs that complete "
             f"with a torque power share above the cut-off <= {CHATTER_HF_SHARE_MAX:g}.", "",
             "| gamma | width | status | IAE | rms e | hf share | tv_u | max abs u | "
             "eligible |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append("| " + " | ".join(fmt(r[k]) if not isinstance(r[k], str) else r[k]
                                         for k in ("gamma", "width", "status", "iae",
                                                   "rms_error", "hf_share_u", "tv_u",
                                                   "max_abs_u", "eligible")) + " |")
    lines += ["", "Best: " + (f"gamma = {fmt(best['gamma'])}, width = {fmt(best['width'])} "
                             f"rad/s (IAE {fmt(best['iae'])} rad·s)" if best else "none")]
    return lines + [""]


def run_paper(out_dir, fmu_dir, overrides=(), progress=False, animate=False, extras=True,
              tune=False, stop_time=None, log=print, sensing=True) -> Path:
    """Run the reproduction and write ``report.md``; return its path.

    Parameters
    ----------
    out_dir, fmu_dir : path
        Output folder and FMU build folder (FMUs built there if needed).
    overrides : sequence of str
        ``key=value`` overrides applied to every scenario (e.g. a shorter
        ``experiment.stop_time``).
    progress : bool
        Progress bars of the runs.
    animate : bool
        Also write an arm animation (GIF) per run.
    extras : bool
        Also run the scenarios beyond the paper (:data:`EXTRA_RUNS`).
    tune : bool
        Also run :func:`tune_afsc` and report its table.
    sensing : bool
        Also decide the claims again under realistic sensing (:func:`realistic_sensing`).
    stop_time : float, optional
        Shorten every scenario to this many seconds, events scaled (see :func:`load`).
    log : callable or None
        One-line progress messages.
    """
    out_dir, fmu_dir = Path(out_dir), Path(fmu_dir)
    log = log or (lambda _msg: None)
    out_dir.mkdir(parents=True, exist_ok=True)
    build_all(fmu_dir)
    entries, results = [], {}
    extra_entries, findings = [], {}
    # The figures of each run are drawn by the worker while the next run co-simulates.
    runs = []
    with FigureWorker(processes=os.cpu_count() or 1) as figures:
        for spec in PAPER_RUNS:
            entry, run = run_one(spec, out_dir, fmu_dir, overrides, progress, animate,
                                 stop_time=stop_time, figure_worker=figures)
            log(f"{spec.label}: {entry.metrics['verdict']}, {entry.wall_time_s:.2f} s wall")
            runs.append((run, entry))
            entries.append(entry)
            results[spec.label] = run.result
        overlays = figures.overlays(results, out_dir / "figures")
        if extras:
            for spec in EXTRA_RUNS:
                entry, run = run_one(spec, out_dir, fmu_dir, overrides, progress, animate,
                                     stop_time=stop_time, figure_worker=figures)
                log(f"{spec.label}: {entry.metrics['verdict']}, {entry.wall_time_s:.2f} s wall")
                runs.append((run, entry))
                findings[spec.label] = extra_findings(entry, run.result)
                extra_entries.append(entry)
        sensing_lines = (realistic_sensing(entries, out_dir, fmu_dir, overrides, progress,
                                           stop_time, log) if sensing else [])
        for run, entry in runs:
            complete(run, entry, out_dir)
        overlays = overlays.result()
    preamble = [f"Generated by `passive-arm paper` on "
                f"{datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}"
                + (f" with overrides `{' '.join(overrides)}`" if overrides else "")
                + (f", shortened to {stop_time:g} s (events scaled)" if stop_time else "")
                + ". Every number, verdict and figure below is computed from the runs in "
                "the sub-folders (results.csv, run.json, metrics.json)."]
    report = write_report(out_dir, entries,
                          [str(p.relative_to(out_dir)) for p in overlays],
                          extra_entries, findings, preamble=preamble,
                          scenario_description=load(BASE_SCENARIO, overrides,
                                                    stop_time).description,
                          sensing=sensing_lines)
    if tune:
        best, rows = tune_afsc(out_dir, fmu_dir, overrides, progress=progress,
                               stop_time=stop_time, log=log)
        with open(report, "a") as stream:
            stream.write("\n".join(_tuning_lines(best, rows)))
    return report
