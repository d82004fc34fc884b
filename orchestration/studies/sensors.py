"""``passive-arm sensors``: the paper's claims rechecked with the measurements a real arm has.

Runs the four controllers of the paper reproduction (CSMC, boundary-layer SMC, AFSC with
the paper's constants and tuned: :data:`passive_arm.studies.paper.PAPER_RUNS`) on the paper
scenario with each sensor setting of :func:`study_settings`:

- the references: no sensor (the paper's direct connection) and the IdealSensor FMU, which
  must give the same floats (the report says whether it did);
- EncoderSensor at 1024, 4096, 16384 and 2^20 counts per revolution, speed by the filtered
  difference (the realistic cut-off) and by the plain difference, each clean and with the
  realistic noise and one-sample delay (``orchestration/scenarios/sensors/
  encoder_realistic.toml``: 4096 counts with both is that fragment);
- at 4096 counts, filtered: noise alone, the delay alone, and other cut-offs, each changing
  one thing, to show what causes a change.

Every run goes through the run pipeline into ``runs/<run>-<setting>/`` (``run.json`` and
``metrics.json`` on the true tracking error, :mod:`passive_arm.studies.sensing`; the runs
drawn in the figures also keep ``results.csv``), and ``report.md``
(:mod:`passive_arm.reporting.sensor_report`) holds the metrics, the figures, the six
claims decided again by the paper report's rules for each setting, and computed findings.
``--set implementation=native`` runs the native FMUs (about ten times faster).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from passive_arm.engine.scenario import FRAGMENT_DIRS
from passive_arm.reporting.metrics import verdict
from passive_arm.reporting.sensor_report import (FigureData, Layout, SensorRun,
                                                 write_figures, write_report)
from passive_arm.studies.paper import BASE_SCENARIO, PAPER_RUNS, load
from passive_arm.studies.sensing import (DIRECT, IDEAL, REALISTIC, SENSOR, SensorSetting,
                                         encoder_setting, realistic_parameters, run_sensed,
                                         true_error)

RESOLUTIONS = (1024, 4096, 16384, 2 ** 20)
"""Encoder counts per revolution of the grid."""
SPEEDS = ("filtered", "plain")
FIGURE_COUNTS = 4096
"""The realistic resolution: its filtered-speed runs are drawn and keep results.csv."""
VARIANT_CUTOFFS_HZ = (5.0, 20.0, 50.0)
"""Cut-offs of the filtered difference tried at :data:`FIGURE_COUNTS` besides the
realistic one."""


def study_settings() -> list[SensorSetting]:
    """The sensor settings of the study, references first (module docstring)."""
    realistic = realistic_parameters()
    noise, delay = float(realistic["noise_std"]), int(realistic["delay_samples"])
    settings = [DIRECT, IDEAL]
    for counts in RESOLUTIONS:
        for speed in SPEEDS:
            settings.append(encoder_setting(counts, speed))
            settings.append(encoder_setting(counts, speed, noise, delay))
    settings.append(encoder_setting(FIGURE_COUNTS, "filtered", noise_std=noise))
    settings.append(encoder_setting(FIGURE_COUNTS, "filtered", delay_samples=delay))
    settings += [encoder_setting(FIGURE_COUNTS, "filtered", cutoff_hz=c)
                 for c in VARIANT_CUTOFFS_HZ]
    return settings


def layout() -> Layout:
    """Which settings of :func:`study_settings` answer which question, for the findings."""
    realistic = realistic_parameters()
    noise, delay = float(realistic["noise_std"]), int(realistic["delay_samples"])
    cutoff = float(realistic["speed_cutoff"])
    base = encoder_setting(FIGURE_COUNTS).key
    return Layout(
        resolutions=RESOLUTIONS,
        grid={speed: ([encoder_setting(c, speed).key for c in RESOLUTIONS],
                      [encoder_setting(c, speed, noise, delay).key for c in RESOLUTIONS])
              for speed in SPEEDS},
        base=base,
        variants=[(f"noise {noise:g} rad alone",
                   encoder_setting(FIGURE_COUNTS, noise_std=noise).key),
                  (f"the {delay}-sample delay alone",
                   encoder_setting(FIGURE_COUNTS, delay_samples=delay).key),
                  ("noise and delay", encoder_setting(FIGURE_COUNTS, "filtered", noise,
                                                      delay).key)],
        cutoffs=sorted([(cutoff, base)] + [(c, encoder_setting(FIGURE_COUNTS,
                                                                cutoff_hz=c).key)
                                           for c in VARIANT_CUTOFFS_HZ]),
        counts=FIGURE_COUNTS, noise=noise, delay=delay, cutoff=cutoff)


def figure_settings(settings) -> list[SensorSetting]:
    """The settings drawn in the figures: the ideal sensor and the filtered-speed encoder
    at :data:`FIGURE_COUNTS` counts, clean and with the realistic noise and delay."""
    realistic = realistic_parameters()
    wanted = {IDEAL.key, encoder_setting(FIGURE_COUNTS).key,
              encoder_setting(FIGURE_COUNTS, "filtered", float(realistic["noise_std"]),
                              int(realistic["delay_samples"])).key}
    return [s for s in settings if s.key in wanted]


def _largest_difference(a, b) -> float:
    """Largest |difference| over the signals two results share (inf if lengths differ)."""
    worst = 0.0
    for name, values in a.signals.items():
        if name in b.signals:
            x, y = np.asarray(values, float), np.asarray(b.signals[name], float)
            if x.shape != y.shape:
                return float("inf")
            if x.size:
                worst = max(worst, float(np.max(np.abs(x - y))))
    return worst


def _figure_data(result) -> FigureData:
    s = result.signals
    return FigureData(np.asarray(result.time, float), true_error(result),
                      np.asarray(s["controller.tau1_cmd"], float))


def run_sensors(out_dir, fmu_dir, overrides=(), stop_time=None, progress=False, log=None,
                settings=None, laws=PAPER_RUNS) -> Path:
    """Every controller with every sensor setting, and the report; returns ``report.md``.

    Parameters
    ----------
    out_dir, fmu_dir : path
        Output folder; FMU build folder (built there when stale, native ones too with
        ``implementation=native``).
    overrides : sequence of str
        ``key=value`` overrides applied to every run (before the sensor's).
    stop_time : float, optional
        Shorten every run to this many seconds, events scaled.
    settings : list of SensorSetting, optional
        Default :func:`study_settings`.
    laws : sequence of PaperRun
        Default the paper reproduction's four runs.
    """
    out_dir, fmu_dir = Path(out_dir), Path(fmu_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    log = log or (lambda _message: None)
    settings = study_settings() if settings is None else list(settings)
    drawn = {s.key for s in figure_settings(settings)}
    runs, figure_data, identical = [], {}, {}
    direct_results = {}
    # The first run of each new set of models builds what is missing or stale (the first
    # setting, the direct connection, has no sensor FMU).
    built = set()
    for setting in settings:
        for spec in laws:
            scenario = load(spec.scenario, [*overrides, *setting.all_overrides], stop_time)
            folder = out_dir / "runs" / f"{scenario.name}-{setting.key}"
            keep = setting.key in drawn
            models = {c.fmu for c in scenario.components.values()}
            sensed = run_sensed(scenario, folder, fmu_dir, results=keep, progress=progress,
                                build=not models <= built)
            built |= models
            result = sensed.result
            runs.append(SensorRun(spec.label, spec.role, setting, scenario.to_dict(),
                                  str(folder.relative_to(out_dir)), sensed.status,
                                  sensed.error, sensed.metrics, sensed.wall_time_s))
            if keep and len(result.time) > 1:
                figure_data[spec.label, setting.key] = _figure_data(result)
            if setting.key == DIRECT.key:
                direct_results[spec.label] = result
            elif setting.key == IDEAL.key and spec.label in direct_results:
                identical[spec.label] = _largest_difference(direct_results.pop(spec.label),
                                                            result)
            outcome = (sensed.metrics["verdict"] if sensed.metrics
                       else verdict({"status": sensed.status}))
            log(f"{spec.label} + {setting.label}: {outcome}, "
                f"{sensed.wall_time_s:.2f} s wall")
    direct_results.clear()
    figures = write_figures(figure_data, [s for s in settings if s.key in drawn], laws,
                            out_dir)
    base = load(BASE_SCENARIO, overrides, stop_time)
    realistic = load(laws[0].scenario, [*overrides, *REALISTIC.all_overrides], stop_time)
    preamble = ("Generated by `passive-arm sensors`"
                + (f" with overrides `{' '.join(overrides)}`" if overrides else "")
                + (f", shortened to {stop_time:g} s (events scaled)" if stop_time else "")
                + f" (implementation: {base.implementation}).")
    report = write_report(out_dir, runs, settings,
                          [str(f.relative_to(out_dir)) for f in figures], identical,
                          base.description, preamble, layout(),
                          (REALISTIC.sensor, realistic.to_dict()["components"][SENSOR]),
                          sorted(p.stem for p in FRAGMENT_DIRS[SENSOR].glob("*.toml")))
    return report
