"""Runs with a sensor between plant and controller, judged on the true tracking error.

With a sensor in the loop the controller's own error output ``controller.e`` is what the
controller *believes* (``q_measured - q_ref``); the claims are about the arm, so every
metric here is computed on the true error instead (:func:`true_error`): the plant's angle
at the controller's sample minus the reference it tracked then. With the ideal sensor, or
none, the two are the same floats, so these metrics equal the paper report's.

A :class:`SensorSetting` names a sensor fragment (``orchestration/scenarios/sensors/``) and
overrides of the sensor's parameters; :data:`REALISTIC` is the setting the paper report
rechecks its claims with. :func:`run_sensed` runs one loaded scenario and writes its
folder (``run.json``, ``metrics.json`` on the true error, ``results.csv`` if asked).
Used by the sensor study (:mod:`passive_arm.studies.sensors`) and the paper study.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from passive_arm.engine.scenario import SENSOR_DIR, fragment_file, read_toml
from passive_arm.reporting.metrics import (REFERENCE_SIGNAL, compute_metrics,
                                           controlled_joint, write_metrics)
from passive_arm.reporting.sensor_report import SPEED_ESTIMATES, counts_text
from passive_arm.studies.pipeline import RESULTS, run_to_folder

ERROR_SIGNAL = "controller.e"
SENSOR = "sensor"
REALISTIC_FRAGMENT = "encoder_realistic"


@dataclass(frozen=True)
class SensorSetting:
    """One way of sensing: a sensor fragment and overrides of its parameters.

    Attributes
    ----------
    key : str
        Short name, used in folder names (``enc4096-filtered-noise-delay``).
    label : str
        Name in the report's tables.
    sensor : str
        The sensor fragment (``--set sensor=...``).
    overrides : tuple of str
        ``sensor.<parameter>=value`` overrides applied over the fragment.
    """

    key: str
    label: str
    sensor: str
    overrides: tuple = ()

    @property
    def all_overrides(self) -> tuple:
        return (f"sensor={self.sensor}", *self.overrides)


def realistic_parameters() -> dict:
    """The sensor parameters of the :data:`REALISTIC_FRAGMENT` fragment (the one place the
    realistic cut-off, noise and delay are written)."""
    path = fragment_file(SENSOR, REALISTIC_FRAGMENT, str(SENSOR_DIR))
    return dict(read_toml(path)["components"][SENSOR]["parameters"])


def encoder_setting(counts: int, speed: str = "filtered", noise_std: float = 0.0,
                    delay_samples: int = 0, cutoff_hz: float | None = None) -> SensorSetting:
    """An EncoderSensor setting: the ``encoder`` fragment with every parameter given
    (``cutoff_hz`` default: the realistic fragment's; a noisy setting uses its seed)."""
    realistic = realistic_parameters()
    cutoff = float(realistic["speed_cutoff"] if cutoff_hz is None else cutoff_hz)
    estimate = {v: k for k, v in SPEED_ESTIMATES.items()}[speed]
    overrides = [f"sensor.counts_per_rev_{i}={counts}" for i in (1, 2, 3)]
    overrides += [f"sensor.speed_estimate={estimate}", f"sensor.speed_cutoff={cutoff!r}",
                  f"sensor.noise_std={float(noise_std)!r}",
                  f"sensor.noise_seed={int(realistic.get('noise_seed', 0))}",
                  f"sensor.delay_samples={delay_samples}"]
    custom_cutoff = cutoff_hz is not None and speed == "filtered"
    parts = [f"enc{counts}", speed] + ([f"{cutoff:g}hz"] if custom_cutoff else []) \
        + (["noise"] if noise_std else []) \
        + ([f"delay{delay_samples}"] if delay_samples else [])
    label = (f"{counts_text(counts)} counts, "
             + (f"filtered {cutoff:g} Hz" if speed == "filtered" else "plain difference")
             + (f", noise {noise_std:g} rad" if noise_std else "")
             + (f", delay {delay_samples}" if delay_samples else ""))
    return SensorSetting("-".join(parts), label, "encoder", tuple(overrides))


DIRECT = SensorSetting("direct", "direct (the paper's)", "direct")
IDEAL = SensorSetting("ideal", "IdealSensor", "ideal")
REALISTIC = SensorSetting("realistic", "realistic encoder", REALISTIC_FRAGMENT)
"""The ``encoder_realistic`` fragment: 4096 counts, 10 Hz filtered difference, 1e-4 rad
noise, one sample of delay."""


def _check_alignment(scenario: dict) -> None:
    experiment = scenario["experiment"]
    controller = scenario["components"].get("controller", {})
    record_multiple = round(experiment["record_interval"] / experiment["step"])
    if record_multiple != 1 or controller.get("step_multiple", 1) != 1:
        raise ValueError("the true tracking error needs every controller sample recorded: "
                         "experiment.record_interval = experiment.step and the controller's "
                         f"step_multiple = 1 (got {record_multiple} and "
                         f"{controller.get('step_multiple', 1)})")


def true_error(result) -> np.ndarray:
    """The tracking error of the arm, aligned with ``controller.e``.

    The sample recorded at ``t_(k+1)`` holds the controller's output of its step at
    ``t_k``: its ``q_ref`` is ``q_ref(t_k)`` and its ``e`` is ``q_measured(t_k) -
    q_ref(t_k)``. The true error of that sample is ``plant.q(t_k) - q_ref(t_k)``, the plant's
    angle recorded one sample earlier (the first sample: the plant's start angle minus the
    controller's first reference). Needs every controller sample recorded.
    """
    _check_alignment(result.scenario)
    joint = controlled_joint(result.scenario)
    q = np.asarray(result.signals[f"plant.q{joint}"], float)
    q_ref = np.asarray(result.signals[REFERENCE_SIGNAL], float)
    e = np.empty_like(q)
    if q.size:
        e[0] = q[0] - q_ref[0]
        e[1:] = q[:-1] - q_ref[1:]
    return e


def measurement_errors(result) -> dict:
    """RMS and peak of the controlled joint's measurement errors (angle, speed), the
    sensor's output at each controller sample against the plant's value then; NaN without
    a sensor component."""
    joint = controlled_joint(result.scenario)
    s = result.signals
    names = (f"{SENSOR}.q{joint}_meas", f"{SENSOR}.qd{joint}_meas")
    if not all(n in s for n in names) or len(result.time) < 2:
        return {k: math.nan for k in ("angle_rms", "angle_max", "speed_rms", "speed_max")}
    numbers = {}
    for what, measured, true in (("angle", names[0], f"plant.q{joint}"),
                                 ("speed", names[1], f"plant.qd{joint}")):
        error = np.asarray(s[measured], float)[1:] - np.asarray(s[true], float)[:-1]
        numbers[f"{what}_rms"] = float(np.sqrt(np.mean(error ** 2)))
        numbers[f"{what}_max"] = float(np.max(np.abs(error)))
    return numbers


def sensed_metrics(result) -> dict:
    """:func:`~passive_arm.reporting.metrics.compute_metrics` on the true tracking error
    (:func:`true_error`); ``measured`` holds the whole-run RMS and max |e| of the
    controller's own ``e`` and :func:`measurement_errors`."""
    signals = dict(result.signals)
    measured = np.asarray(signals.get(ERROR_SIGNAL, []), float)
    signals[ERROR_SIGNAL] = true_error(result)
    metrics = compute_metrics({"time": result.time, "signals": signals,
                               "status": result.status}, result.scenario)
    metrics["definitions"]["error"] = (
        f"e = q{metrics['controlled_joint']} - q_ref (rad), the plant's angle at each "
        "controller sample minus the reference then (not the controller's measured e)")
    metrics["measured"] = {
        "rms_error": float(np.sqrt(np.mean(measured ** 2))) if measured.size else math.nan,
        "max_abs_error": float(np.max(np.abs(measured))) if measured.size else math.nan,
        **measurement_errors(result)}
    return metrics


@dataclass
class SensedRun:
    """One run with a sensor setting: its metrics on the true error, and its result."""

    folder: Path
    status: str
    error: str
    metrics: dict
    result: object
    wall_time_s: float


def run_sensed(scenario, folder: Path, fmu_dir: Path, results: bool = False,
               progress=False, build: bool = False) -> SensedRun:
    """Run a loaded scenario, write its folder (``run.json``, ``metrics.json`` on the true
    error, ``results.csv`` with ``results``); return the run."""
    run = run_to_folder(scenario, folder, fmu_dir, outputs=(RESULTS,) if results else (),
                        progress=progress, build=build)
    result = run.result
    metrics = sensed_metrics(result)
    write_metrics(metrics, run.folder)
    return SensedRun(run.folder, result.status, result.error or "", metrics, result,
                     result.wall_time_s)
