"""The actuator comparison's numbers, figures and report (``passive-arm actuators``).

From the runs of :mod:`passive_arm.studies.actuators`: the applied torque, current and
voltage, the energy drawn from the supply (:func:`actuator_numbers`), one figure per
controller with a line per actuator (:func:`write_comparison_figure`), and ``report.md``
with the tracking metrics, the current loop's design and, computed from those numbers,
whether CSMC's chattering survives each actuator and at what voltage (:func:`findings`).

Energy: ``power`` is each actuator's electrical power (the IdealActuator's is the
mechanical power τ ω; without an actuator FMU, τ1_cmd·qd1 is used). E_drawn = ∫ max(P, 0)
dt (a supply that cannot take regenerated energy back), E_net = ∫ P dt, summed over the
recorded samples (each sample's power held over the interval before it, which is exact
for the DCMotor, whose ``power`` is the mean over its step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from passive_arm.engine.results import write_whole
from passive_arm.reporting.metrics import (HF_CUTOFF_HZ, VERDICT_RULE, high_frequency_share,
                                           total_variation)
from passive_arm.reporting.plots import (TITLE_FONTSIZE, error_name, event_labels,
                                         layer_by_variation, mark_events, save_figure,
                                         wrap_title)
from passive_arm.reporting.report import CHATTER_HF_SHARE_MAX, after_last_event, fmt

FIGSIZE_IN = (8.0, 7.5)
# Actuators without dynamics: the paper's assumption (no FMU) and the ideal torque source.
REFERENCE_ACTUATORS = ("direct", "ideal")


@dataclass
class ActuatorRun:
    """One controller × actuator run and its numbers."""

    controller: str
    actuator: str
    variant: str
    folder: str
    status: str
    error: str
    metrics: dict
    numbers: dict
    result: object


def peak_frequency(time, x, above_hz=HF_CUTOFF_HZ) -> float:
    """Frequency (Hz) of the largest spectral line of detrended ``x`` above ``above_hz``."""
    time, x = np.asarray(time, float), np.asarray(x, float)
    if x.size < 4:
        return math.nan
    detrended = x - np.polyval(np.polyfit(time, x, 1), time)
    magnitude = np.abs(np.fft.rfft(detrended))
    freq = np.fft.rfftfreq(x.size, d=float(np.mean(np.diff(time))))
    magnitude[freq <= above_hz] = 0.0
    return float(freq[np.argmax(magnitude)]) if magnitude.any() else math.nan


def high_frequency_rms(time, x, cutoff_hz=HF_CUTOFF_HZ) -> float:
    """RMS of the part of ``x`` above ``cutoff_hz`` (linearly detrended, FFT mask)."""
    time, x = np.asarray(time, float), np.asarray(x, float)
    if x.size < 4:
        return math.nan
    detrended = x - np.polyval(np.polyfit(time, x, 1), time)
    spectrum = np.fft.rfft(detrended)
    freq = np.fft.rfftfreq(x.size, d=float(np.mean(np.diff(time))))
    spectrum[freq <= cutoff_hz] = 0.0
    return float(np.sqrt(np.mean(np.fft.irfft(spectrum, n=x.size) ** 2)))


def energies(time, power) -> tuple[float, float]:
    """(∫ max(P, 0) dt, ∫ P dt) in J, each sample held over the interval before it."""
    time, power = np.asarray(time, float), np.asarray(power, float)
    dt = np.diff(time)
    return float(np.sum(np.maximum(power[1:], 0.0) * dt)), float(np.sum(power[1:] * dt))


def actuator_numbers(result) -> dict:
    """Applied torque, current, voltage and energy numbers of one run.

    Keys: ``tau_max``, ``tau_rms``, ``tau_tv``, ``tau_hf_share``, ``tau_peak_hz`` (of the
    torque applied to joint 1, N·m; the last its strongest line above the HF cut-off, Hz),
    ``current_max``, ``current_rms`` (A), ``voltage_max``, ``voltage_rms``,
    ``voltage_hf_rms``, ``voltage_hf_share`` (V), ``power_max`` (W), ``energy_drawn``,
    ``energy_net`` (J). Electrical numbers are NaN without a motor.
    """
    s, time = result.signals, np.asarray(result.time, float)
    has_actuator = "actuator.tau" in s
    tau = np.asarray(s["actuator.tau" if has_actuator else "controller.tau1_cmd"], float)
    if has_actuator:
        power = np.asarray(s["actuator.power"], float)
    else:
        power = tau * np.asarray(s["plant.qd1"], float)
    drawn, net = energies(time, power)
    numbers = {"tau_max": float(np.max(np.abs(tau))), "tau_rms": float(np.sqrt(np.mean(tau ** 2))),
               "tau_tv": total_variation(tau),
               "tau_hf_share": high_frequency_share(time, tau),
               "tau_peak_hz": peak_frequency(time, tau),
               "power_max": float(np.max(power)), "energy_drawn": drawn, "energy_net": net}
    for name in ("current", "voltage"):
        x = np.asarray(s.get(f"actuator.{name}", np.zeros_like(time)), float)
        motor = bool(np.any(x != 0.0))
        numbers[f"{name}_max"] = float(np.max(np.abs(x))) if motor else math.nan
        numbers[f"{name}_rms"] = float(np.sqrt(np.mean(x ** 2))) if motor else math.nan
    voltage = np.asarray(s.get("actuator.voltage", np.zeros_like(time)), float)
    motor = bool(np.any(voltage != 0.0))
    numbers["voltage_hf_rms"] = high_frequency_rms(time, voltage) if motor else math.nan
    numbers["voltage_hf_share"] = high_frequency_share(time, voltage) if motor else math.nan
    return numbers


def write_comparison_figure(runs: list[ActuatorRun], path: Path, colours: dict,
                            window=None) -> Path:
    """Tracking error, applied torque, current and voltage of one controller's runs,
    one line per actuator.

    Parameters
    ----------
    runs : list of ActuatorRun
    path : Path
    colours : dict
        Actuator -> colour (:func:`~passive_arm.reporting.plots.run_colours` of every
        actuator of the study), the same in every panel and figure.
    window : tuple of float, optional
        (start, end) s to zoom in to.
    """
    fig = Figure(figsize=FIGSIZE_IN, layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    scenario = runs[0].result.scenario
    rows = ((f"tracking error {error_name(scenario)} (rad)", "controller.e"),
            ("torque applied to joint 1 (N·m)", None),
            ("motor current (A)", "actuator.current"),
            ("motor voltage (V)", "actuator.voltage"))
    for ax, (label, signal) in zip(axes, rows):
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, alpha=0.3)
        lines = []
        for run in runs:
            s, time = run.result.signals, np.asarray(run.result.time)
            name = signal or ("actuator.tau" if "actuator.tau" in s else "controller.tau1_cmd")
            if name not in s or (signal and not np.any(s[name])):
                continue
            mask = slice(None) if window is None else (time >= window[0]) & (time <= window[1])
            y = np.asarray(s[name])[mask]
            line, = ax.plot(time[mask], y, linewidth=0.8, color=colours[run.actuator],
                            label=run.actuator, drawstyle="steps-pre" if window else "default")
            lines.append((total_variation(y), line))
        layer_by_variation(lines)
        if window is None:
            mark_events(ax, event_labels(runs[0].result), named=ax is axes[0])
        if lines:
            ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    span = "" if window is None else f", {window[0]:g}-{window[1]:g} s"
    axes[0].set_title(wrap_title(f"{runs[0].controller} with each actuator{span}",
                                 FIGSIZE_IN[0]), fontsize=TITLE_FONTSIZE)
    return save_figure(fig, path)


def _table(header, rows) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(row) + " |" for row in rows), ""]


def metrics_rows(runs: list[ActuatorRun]) -> list[list[str]]:
    """One report row per run."""
    rows = []
    for run in runs:
        whole, n = run.metrics["windows"]["whole"], run.numbers
        after = after_last_event(run.metrics)
        actuator = run.actuator + (f" ({run.variant})" if run.variant else "")
        rows.append([run.controller, actuator, run.metrics["verdict"], fmt(whole["rms_error"]),
                     fmt(after["max_abs_error"]), fmt(whole["settling_time"], 3),
                     fmt(n["tau_max"], 3), fmt(n["tau_rms"], 3), fmt(n["tau_tv"], 4),
                     fmt(n["tau_hf_share"], 3), fmt(n["tau_peak_hz"], 4),
                     fmt(n["current_max"], 3),
                     fmt(n["voltage_max"], 3), fmt(n["voltage_hf_rms"], 3),
                     fmt(n["energy_drawn"], 4), fmt(n["energy_net"], 4)])
    return rows


METRICS_HEADER = ["controller", "actuator", "verdict", "rms e (rad)",
                  "max abs e after payload (rad)", "settling (s)", "max abs tau (N·m)",
                  "rms tau (N·m)", "TV tau (N·m)", "tau HF share", "tau peak >10 Hz (Hz)",
                  "max abs i (A)",
                  "max abs V (V)", "V RMS >10 Hz (V)", "E drawn (J)", "E net (J)"]


def _chatter_sentence(numbers: dict, ideal: dict) -> str:
    def chatters(share):
        return share > CHATTER_HF_SHARE_MAX

    verdict = "chatters" if chatters(numbers["tau_hf_share"]) else "does not chatter"
    ideal_verdict = "chatters" if chatters(ideal["tau_hf_share"]) else "does not"
    return (f"The torque applied to joint 1 {verdict} (HF share "
            f"{fmt(numbers['tau_hf_share'], 3)}, threshold {CHATTER_HF_SHARE_MAX}; with the "
            f"ideal actuator it {ideal_verdict}: {fmt(ideal['tau_hf_share'], 3)})")


def findings(runs: list[ActuatorRun], supply_voltage: float) -> list[str]:
    """Sentences computed from the numbers: what each actuator costs each controller."""
    by = {(r.controller, r.actuator): r for r in runs
          if r.status == "ok" and r.numbers and not r.variant}
    lines = []
    main_runs = [r for r in runs if not r.variant]
    # Every actuator with dynamics, against the ideal one, for each controller.
    compared = list(dict.fromkeys(r.actuator for r in main_runs
                                  if r.actuator not in REFERENCE_ACTUATORS))
    for controller in dict.fromkeys(r.controller for r in main_runs):
        ideal = by.get((controller, "ideal"))
        if ideal is None:
            continue
        e_ideal = ideal.metrics["windows"]["whole"]["rms_error"]
        for actuator in compared:
            run = by.get((controller, actuator))
            if run is None:
                lines.append(f"- {controller} + {actuator}: the run failed or is missing.")
                continue
            n, e = run.numbers, run.metrics["windows"]["whole"]["rms_error"]
            line = (f"- {controller} + {actuator}: RMS error {fmt(e)} rad vs {fmt(e_ideal)} "
                    f"rad with the ideal actuator ({fmt(e / e_ideal, 3)}x); energy drawn "
                    f"{fmt(n['energy_drawn'], 4)} J electrical vs "
                    f"{fmt(ideal.numbers['energy_drawn'], 4)} J mechanical with the ideal "
                    f"actuator ({fmt(n['energy_drawn'] / ideal.numbers['energy_drawn'], 3)}x). "
                    f"{_chatter_sentence(n, ideal.numbers)}, strongest line "
                    f"{fmt(n['tau_peak_hz'], 4)} Hz; the motor voltage has "
                    f"{fmt(n['voltage_hf_rms'], 3)} V RMS above {HF_CUTOFF_HZ:g} Hz, peak "
                    f"|V| {fmt(n['voltage_max'], 3)} V (supply {supply_voltage:g} V), peak "
                    f"current {fmt(n['current_max'], 3)} A")
            lines.append(line + ".")
    for run in runs:
        base = by.get((run.controller, run.actuator))
        if not run.variant or base is None or run.status != "ok" or not run.numbers:
            continue
        n, b = run.numbers, base.numbers
        e, e_base = (r.metrics["windows"]["whole"]["rms_error"] for r in (run, base))
        lines.append(
            f"- {run.controller} + {run.actuator} with {run.variant}: RMS error {fmt(e)} rad "
            f"(default {fmt(e_base)}), peak |tau| {fmt(n['tau_max'], 3)} N·m (default "
            f"{fmt(b['tau_max'], 3)}), RMS tau {fmt(n['tau_rms'], 3)} N·m (default "
            f"{fmt(b['tau_rms'], 3)}), energy drawn {fmt(n['energy_drawn'], 4)} J (default "
            f"{fmt(b['energy_drawn'], 4)}), voltage RMS above {HF_CUTOFF_HZ:g} Hz "
            f"{fmt(n['voltage_hf_rms'], 3)} V (default {fmt(b['voltage_hf_rms'], 3)}).")
    return lines


def write_report(out_dir: Path, runs: list[ActuatorRun], loop, figures: list[str],
                 supply_voltage: float, description: str) -> Path:
    """Write ``report.md``."""
    lines = ["# Actuator dynamics: what they cost each controller", "",
             "Scenario: the paper's (`paper_csmc.toml`, `paper_afsc.toml`) with the "
             "actuator fragment of each row (`--set actuator=<name>`).", "",
             description.strip(), "",
             "## Metrics", "",
             f"{runs[0].metrics['definitions']['error']}; tau is the torque applied to "
             "joint 1 (the actuator's output, or the command without an actuator FMU); HF "
             f"share: power above {HF_CUTOFF_HZ:g} Hz; E drawn = ∫ max(P, 0) dt, E net = "
             "∫ P dt (electrical, mechanical for direct/ideal). Verdict: "
             f"{VERDICT_RULE}.", "",
             *_table(METRICS_HEADER, metrics_rows(runs)),
             "## Findings (computed)", "", *findings(runs, supply_voltage), ""]
    failed = [r for r in runs if r.status != "ok"]
    if failed:
        lines += ["## Failed runs", "",
                  *(f"- {r.controller} + {r.actuator}: {r.error}" for r in failed), ""]
    if loop is not None:
        lines += ["## Current loop of the voltage output (DC motor)", "",
                  f"PI with back-EMF feed-forward, zero on the armature pole, sampled at "
                  f"{loop.sample_time * 1e3:g} ms (analysed on the discretised loop with "
                  "`control.margin`):", "",
                  *_table(["kp (V/A)", "ki (V/(A·s))", "target crossover (Hz)",
                           "crossover (Hz)", "phase margin (deg)", "gain margin",
                           "phase crossover (Hz)"],
                          [[fmt(loop.kp, 4), fmt(loop.ki, 4),
                            fmt(loop.bandwidth_target / (2 * math.pi), 4),
                            fmt(loop.crossover / (2 * math.pi), 4), fmt(loop.phase_margin, 4),
                            fmt(loop.gain_margin, 4),
                            fmt(loop.phase_crossover / (2 * math.pi), 4)]])]
    lines += ["## Figures", "",
              "Not figures of the paper. Each actuator keeps one colour in every panel and "
              "figure; a dashed vertical line marks an event of the scenario (named in the "
              "top panel's legend); where torques chatter, the most varying trace is drawn "
              "underneath and the zoomed figure shows each.", "",
              *(f"![{f}]({f})" for f in figures), ""]
    return write_whole(out_dir / "report.md", "\n".join(lines))
