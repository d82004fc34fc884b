"""Performance metrics of one co-simulation run: tracking, effort, chattering, drift.

Everything is computed from recorded signals (pure numpy), for the controlled joint, over
the whole run and over the windows the scenario's events cut it into (before / after the
payload change in the paper scenario):

- ``rms_error``, ``max_abs_error`` (rad): of the tracking error ``e = q - q_ref``, RMS over
  the recorded samples.
- ``iae`` (rad·s): ∫|e| dt, trapezoidal.
- ``settling_time`` (s, from the window's start): the first time after which |e| stays
  inside :data:`SETTLING_BAND_RAD` until the window ends, for at least
  :data:`SETTLING_MIN_DWELL_S`; ``None`` when it does not (never settled: outside the band
  at the end, or only passing through it just before the end), 0 when it never leaves it.
  Under the point-to-point supervisor (mode 0) e follows a planned move and stays small
  throughout, so the settling time is that of the target error max_i |q_i - target_q_i|
  instead: the time from which every joint stays at its target.
- ``tv_u`` (N·m): total variation Σ|u[k+1] - u[k]| of ``controller.tau1_cmd`` at the
  recorded interval (record at the controller's sample period to see every switch).
- ``max_abs_u``, ``rms_u`` (N·m).
- ``hf_share_u`` (-): share of u's power above :data:`HF_CUTOFF_HZ`, from the FFT
  periodogram of the linearly detrended u (DC excluded); chattering puts power there, a
  smooth torque tracking the ~0.16 Hz reference has almost none.

and, for the whole run only, the drift of the internal joint 1, ``q1_drift`` = max |q1 -
q1(0)| (rad), which the paper never shows (``drift`` gives the same for every joint: a
braked joint's drift is its slip), ``final_abs_error`` (rad, max |e| over the last
:data:`FINAL_WINDOW_S`), ``torque_limit_share`` (-, share of the samples with u at the
controller's torque limit), ``controlled_joints`` (which joint e is the error of, from when
to when) and the run's ``verdict`` (:func:`verdict`, by the rule :data:`VERDICT_RULE`).
:data:`METRIC_INFO` names every metric and gives its unit (:func:`metric_label`).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from passive_arm.controller.sliding import TORQUE_LIMIT
from passive_arm.controller.supervisor import BRAKES_FOR_JOINT, TARGETS

SETTLING_BAND_RAD = 0.02
SETTLING_MIN_DWELL_S = 1.0
HF_CUTOFF_HZ = 10.0
TORQUE_SIGNAL = "controller.tau1_cmd"
ERROR_SIGNAL = "controller.e"
REFERENCE_SIGNAL = "controller.q_ref"
CONTROLLED_JOINT_DEFAULT = 3
SUPERVISOR_MODE = 0
BRAKE_SIGNALS = ("controller.brake2_cmd", "controller.brake3_cmd")
JOINT_FOR_BRAKES = {brakes: joint for joint, brakes in BRAKES_FOR_JOINT.items()}
"""The joint the controller drives, from its (brake2_cmd, brake3_cmd)."""
WINDOW_METRICS = ("rms_error", "max_abs_error", "iae", "settling_time", "tv_u",
                  "max_abs_u", "rms_u", "hf_share_u")

FINAL_WINDOW_S = 1.0
"""The end of the run (s) over which ``final_abs_error`` is the largest |e|."""
CONTROL_LOST_ERROR_RAD = 0.5
"""Largest ``final_abs_error`` of a tracked run: half the paper's 1 rad initial error. A
run ending further from its reference has lost the joint it controls."""
TORQUE_LIMIT_SHARE_MAX = 0.05
"""Largest ``torque_limit_share`` of a tracked run: a torque held at its limit is no
longer the one the sliding law asks for."""
TORQUE_LIMIT_TOLERANCE = 1e-3
"""|u| >= (1 - this) tau_max counts as at the limit (the saturated command is the limit
up to rounding)."""
VERDICT_TRACKED = "tracked"
VERDICT_CONTROL_LOST = "control lost"
VERDICT_FAILED = "failed"
VERDICT_RULE = (f"{VERDICT_FAILED}: the run stopped on an error before its end; "
                f"interrupted: the user stopped it; {VERDICT_CONTROL_LOST}: it completed "
                f"but |e| over its last {FINAL_WINDOW_S:g} s exceeds "
                f"{CONTROL_LOST_ERROR_RAD:g} rad, or the torque command is at its limit in "
                f"more than {100 * TORQUE_LIMIT_SHARE_MAX:g} % of the samples; "
                f"{VERDICT_TRACKED}: otherwise")
"""The rule :func:`verdict` applies, in words (metrics.json, reports, sweep tables)."""

METRIC_INFO = {
    "rms_error": ("RMS tracking error", "rad"),
    "max_abs_error": ("max |tracking error|", "rad"),
    "iae": ("integrated |tracking error|", "rad·s"),
    "settling_time": ("settling time", "s"),
    "tv_u": ("torque total variation", "N·m"),
    "max_abs_u": ("max |torque|", "N·m"),
    "rms_u": ("RMS torque", "N·m"),
    "hf_share_u": (f"torque power share above {HF_CUTOFF_HZ:g} Hz", "-"),
    "q1_drift": ("joint 1 drift max |q1 - q1(0)|", "rad"),
    "final_abs_error": (f"max |tracking error| over the last {FINAL_WINDOW_S:g} s", "rad"),
    "torque_limit_share": ("share of samples at the torque limit", "-"),
}
"""Metric -> (name for people, unit): what labels, tables and metrics.json show."""


def _as_array(name, values):
    values = np.asarray(values, dtype=float)
    if values.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {values.shape}")
    return values


def rms(x) -> float:
    """Root mean square over the samples of ``x``; NaN for an empty array."""
    x = _as_array("x", x)
    return float(np.sqrt(np.mean(x * x))) if x.size else math.nan


def iae(time, e) -> float:
    """Integral of |e| over ``time`` by the trapezoidal rule (0 for fewer than 2 samples)."""
    time, e = _as_array("time", time), _as_array("e", e)
    if time.size < 2:
        return 0.0
    a = np.abs(e)
    return float(np.sum(0.5 * (a[1:] + a[:-1]) * np.diff(time)))


def settling_time(time, e, band=SETTLING_BAND_RAD, min_dwell=SETTLING_MIN_DWELL_S,
                  end=None):
    """Time from ``time[0]`` after which |e| stays within ``band`` to the window's end.

    Parameters
    ----------
    time, e : array_like
        Samples of the window.
    band : float
        Band on |e| (> 0), in the unit of ``e``.
    min_dwell : float
        Shortest time (s, >= 0) inside the band before ``end`` that counts as settled, so
        an oscillating error crossing zero just before the end is not "settled".
    end : float, optional
        End of the window (s); default the last sample's time.

    Returns
    -------
    float or None
        0.0 if |e| never leaves the band, ``None`` if it does not settle.
    """
    time, e = _as_array("time", time), _as_array("e", e)
    if not band > 0.0:
        raise ValueError(f"band = {band!r} must be > 0")
    if not min_dwell >= 0.0:
        raise ValueError(f"min_dwell = {min_dwell!r} must be >= 0")
    if time.size == 0:
        return None
    end = float(time[-1]) if end is None else float(end)
    outside = ~(np.abs(e) <= band)  # NaN counts as outside
    if outside[-1]:
        return None
    if not outside.any():
        return 0.0
    settled_at = float(time[int(np.flatnonzero(outside)[-1]) + 1])
    # Rounding slack: a dwell of exactly min_dwell on a sampled grid counts.
    if end - settled_at < min_dwell - 1e-9 * max(1.0, abs(end)):
        return None
    return settled_at - float(time[0])


def total_variation(u) -> float:
    """Σ|u[k+1] - u[k]|."""
    u = _as_array("u", u)
    return float(np.sum(np.abs(np.diff(u)))) if u.size > 1 else 0.0


def high_frequency_share(time, u, cutoff_hz=HF_CUTOFF_HZ) -> float:
    """Share of the power of ``u`` above ``cutoff_hz``.

    ``u`` is resampled onto a uniform grid if the samples are not evenly spaced, linearly
    detrended, and its FFT periodogram split at the cut-off; the DC bin is excluded.

    Returns
    -------
    float
        In [0, 1]; NaN when the signal has no power left after detrending, or fewer than
        4 samples.
    """
    time, u = _as_array("time", time), _as_array("u", u)
    if time.size < 4 or not np.all(np.isfinite(u)):
        return math.nan
    dt = float(np.median(np.diff(time)))
    if not dt > 0.0:
        raise ValueError(f"time must increase, median step is {dt!r}")
    if not np.allclose(np.diff(time), dt, rtol=1e-6, atol=1e-12):
        grid = time[0] + dt * np.arange(int(round((time[-1] - time[0]) / dt)) + 1)
        u = np.interp(grid, time, u)
    n = u.size
    k = np.arange(n)
    slope, intercept = np.polyfit(k, u, 1)
    power = np.abs(np.fft.rfft(u - (slope * k + intercept))) ** 2
    freq = np.fft.rfftfreq(n, dt)
    total = float(power[1:].sum())
    # Rounding leaves ~1e-30 relative power in a constant signal: that is no signal.
    if not total > 1e-20 * n * float(np.sum(u * u)):
        return math.nan
    return float(power[freq > cutoff_hz].sum() / total)


def window_metrics(time, e, u, band=SETTLING_BAND_RAD, cutoff_hz=HF_CUTOFF_HZ,
                   end=None, settle_on=None) -> dict:
    """Every metric of :data:`WINDOW_METRICS` on one window's samples (``end``: the
    window's end time, default its last sample; ``settle_on``: the error the settling
    time is taken on, default ``e``)."""
    time, e, u = _as_array("time", time), _as_array("e", e), _as_array("u", u)
    settle_on = e if settle_on is None else _as_array("settle_on", settle_on)
    if not (time.size == e.size == u.size == settle_on.size):
        raise ValueError(f"time, e, u and settle_on lengths differ: {time.size}, {e.size}, "
                         f"{u.size}, {settle_on.size}")
    return {
        "rms_error": rms(e),
        "max_abs_error": float(np.max(np.abs(e))) if e.size else math.nan,
        "iae": iae(time, e),
        "settling_time": settling_time(time, settle_on, band, end=end),
        "tv_u": total_variation(u),
        "max_abs_u": float(np.max(np.abs(u))) if u.size else math.nan,
        "rms_u": rms(u),
        "hf_share_u": high_frequency_share(time, u, cutoff_hz),
    }


def _scenario_dict(scenario) -> dict:
    if scenario is None:
        return {}
    if hasattr(scenario, "to_dict"):
        return scenario.to_dict()
    return dict(scenario)


def event_times(scenario) -> list[float]:
    """Sorted distinct times of the scenario's events."""
    events = _scenario_dict(scenario).get("events") or []
    return sorted({float(ev["time"]) for ev in events})


def windows(start, stop, cuts) -> list[tuple[str, float, float]]:
    """Windows ``(name, start, end)`` that the times ``cuts`` divide [start, stop] into.

    Named ``"before_<t>s"`` / ``"after_<t>s"`` for one cut, ``"<a>s-<b>s"`` otherwise;
    cuts outside (start, stop) are ignored.
    """
    inner = [c for c in sorted(set(cuts)) if start < c < stop]
    if not inner:
        return []
    if len(inner) == 1:
        c = inner[0]
        return [(f"before_{c:g}s", start, c), (f"after_{c:g}s", c, stop)]
    edges = [start, *inner, stop]
    return [(f"{a:g}s-{b:g}s", a, b) for a, b in zip(edges[:-1], edges[1:])]


def _controller_parameters(scenario) -> dict:
    return (_scenario_dict(scenario).get("components", {}).get("controller", {})
            .get("parameters", {}))


def is_point_to_point(scenario) -> bool:
    """Whether the controller runs the point-to-point supervisor (``mode`` 0)."""
    return int(_controller_parameters(scenario).get("mode", CONTROLLED_JOINT_DEFAULT)) \
        == SUPERVISOR_MODE


def controlled_joint(scenario) -> int:
    """Joint tracked by the controller: its ``mode`` parameter when 1-3, else 3.

    Mode 0 (point-to-point supervisor) moves every joint in turn; ``controller.e`` is then
    the error of whichever joint is being positioned (:func:`controlled_segments` tells
    which, when), and joint 3, the first one positioned, is returned.
    """
    mode = int(_controller_parameters(scenario).get("mode", CONTROLLED_JOINT_DEFAULT))
    return mode if mode in (1, 2, 3) else CONTROLLED_JOINT_DEFAULT


def controlled_segments(time, signals, scenario) -> list[tuple[float, float, int | None]]:
    """The stretches of a run during which one joint is controlled: ``(start, end,
    joint)``, in time order, each ending where the next starts.

    A tracking mode (1-3) controls one joint throughout. The point-to-point supervisor
    (mode 0) moves one joint after the other, and its brake commands tell which
    (:data:`JOINT_FOR_BRAKES`: brake 2 engaged alone for joint 3, brake 3 alone for joint 2,
    both for joint 1); without them recorded, the joint is ``None`` (unknown).
    """
    time = _as_array("time", time)
    if time.size == 0:
        return []
    start, end = float(time[0]), float(time[-1])
    if not is_point_to_point(scenario):
        return [(start, end, controlled_joint(scenario))]
    if not all(name in signals for name in BRAKE_SIGNALS):
        return [(start, end, None)]
    engaged = np.column_stack([np.asarray(signals[name], float) > 0.5
                               for name in BRAKE_SIGNALS])
    changes = np.flatnonzero(np.any(engaged[1:] != engaged[:-1], axis=1)) + 1
    firsts = [0, *changes.tolist()]
    ends = [float(time[i]) for i in changes] + [end]
    return [(float(time[i]), stop, JOINT_FOR_BRAKES[tuple(float(b) for b in engaged[i])])
            for i, stop in zip(firsts, ends)]


def target_error(signals, scenario) -> np.ndarray | None:
    """max_i |q_i - target_q_i| of the point-to-point supervisor's targets (rad) at each
    sample; ``None`` when a joint is not recorded."""
    if not all(f"plant.q{i}" in signals for i in (1, 2, 3)):
        return None
    params = _controller_parameters(scenario)
    return np.max([np.abs(np.asarray(signals[f"plant.q{i}"], float)
                          - float(params.get(target.name, target.default)))
                   for i, target in enumerate(TARGETS, 1)], axis=0)


def metric_label(name: str) -> str:
    """A metric's name for people, with its window and unit, from :data:`METRIC_INFO`:
    ``windows.after_12s.rms_error`` -> "RMS tracking error after 12 s (rad)",
    ``drift.q2`` -> "joint 2 drift max |q2 - q2(0)| (rad)"; an unknown name as given."""
    parts = name.split(".")
    if len(parts) == 2 and parts[0] == "drift" and re.fullmatch(r"q\d", parts[1]):
        i = parts[1][1:]
        return f"joint {i} drift max |q{i} - q{i}(0)| (rad)"
    key, window = parts[-1], ".".join(parts[1:-1]) if parts[0] == "windows" else None
    if key not in METRIC_INFO or (len(parts) > 1 and window is None):
        return name
    title, unit = METRIC_INFO[key]
    if window is not None:
        title += f" {window_label(window)}"
    return f"{title} ({unit})"


def window_label(window: str) -> str:
    """A window's name for people: ``whole`` -> "over the whole run", ``after_12s`` ->
    "after 12 s", ``3s-8s`` -> "from 3 to 8 s" (:func:`windows` names them)."""
    if window == "whole":
        return "over the whole run"
    side = re.fullmatch(r"(before|after)_(.+)s", window)
    if side:
        return f"{side[1]} {side[2]} s"
    span = re.fullmatch(r"(.+)s-(.+)s", window)
    return f"from {span[1]} to {span[2]} s" if span else window


def verdict(metrics: dict) -> str:
    """The run's verdict by :data:`VERDICT_RULE`: :data:`VERDICT_TRACKED`,
    :data:`VERDICT_CONTROL_LOST`, :data:`VERDICT_FAILED`, or ``"interrupted"``.

    Parameters
    ----------
    metrics : dict
        ``status`` and, of a completed run, ``final_abs_error`` and
        ``torque_limit_share`` (:func:`compute_metrics` output, or a run's status alone).
    """
    status = metrics.get("status", "ok")
    if status != "ok":
        return VERDICT_FAILED if status == "failed" else status
    final, at_limit = metrics.get("final_abs_error"), metrics.get("torque_limit_share")
    # Undefined numbers (no samples) do not show the run tracked.
    tracked = (final is not None and final <= CONTROL_LOST_ERROR_RAD
               and at_limit is not None and at_limit <= TORQUE_LIMIT_SHARE_MAX)
    return VERDICT_TRACKED if tracked else VERDICT_CONTROL_LOST


def torque_limit_share(u, tau_max) -> float:
    """Share of the samples of ``u`` at the limit ``tau_max`` (within
    :data:`TORQUE_LIMIT_TOLERANCE`); NaN without samples."""
    u = np.abs(_as_array("u", u))
    return float(np.mean(u >= (1.0 - TORQUE_LIMIT_TOLERANCE) * float(tau_max))) if u.size \
        else math.nan


def tracking_error(signals, joint) -> np.ndarray:
    """``controller.e`` if recorded, else ``plant.q<joint> - controller.q_ref``."""
    if ERROR_SIGNAL in signals:
        return np.asarray(signals[ERROR_SIGNAL], dtype=float)
    q_name = f"plant.q{joint}"
    missing = [n for n in (q_name, REFERENCE_SIGNAL) if n not in signals]
    if missing:
        raise ValueError(f"cannot compute the tracking error: signals {missing} not "
                         f"recorded (need {ERROR_SIGNAL!r} or both)")
    return np.asarray(signals[q_name], float) - np.asarray(signals[REFERENCE_SIGNAL], float)


def compute_metrics(result, scenario=None, band=SETTLING_BAND_RAD,
                    cutoff_hz=HF_CUTOFF_HZ) -> dict:
    """Metrics of a run, whole and per event window.

    Parameters
    ----------
    result : RunResult or mapping
        Anything with ``time`` (s) and ``signals`` ("component.variable" -> array), as
        attributes or keys; ``status`` and ``scenario`` are used when present.
    scenario : Scenario or dict, optional
        Gives the events (windows) and the controlled joint; defaults to
        ``result.scenario``.
    band : float
        Settling band on |e|, rad.
    cutoff_hz : float
        Cut-off of the high-frequency share of u, Hz.

    Returns
    -------
    dict
        JSON-serialisable: ``controlled_joint``, ``controlled_joints`` (``[start, end,
        joint]`` of each stretch, :func:`controlled_segments`), ``status``, ``end_time``,
        ``definitions`` (band, cut-off, methods, ``units`` of every metric, the verdict
        rule), ``windows`` (name -> start, end and every metric, with ``"whole"`` first),
        ``q1_drift``, ``drift``, ``final_abs_error``, ``torque_limit_share`` and
        ``verdict``.
    """
    def get(name, default=None):
        if isinstance(result, dict):
            return result.get(name, default)
        return getattr(result, name, default)

    if scenario is None:
        scenario = get("scenario")
    time = _as_array("time", get("time"))
    signals = get("signals")
    if signals is None:
        raise ValueError("result has no signals")
    if TORQUE_SIGNAL not in signals:
        raise ValueError(f"signal {TORQUE_SIGNAL!r} not recorded")
    joint = controlled_joint(scenario)
    e = tracking_error(signals, joint)
    u = np.asarray(signals[TORQUE_SIGNAL], dtype=float)
    point_to_point = is_point_to_point(scenario)
    settle_on = target_error(signals, scenario) if point_to_point else None
    if time.size == 0:
        # A run that failed before its first sample: every metric undefined.
        spans = [("whole", math.nan, math.nan)]
        start = end = math.nan
    else:
        start, end = float(time[0]), float(time[-1])
        spans = [("whole", start, end)] + windows(start, end, event_times(scenario))
    per_window = {}
    for i, (name, a, b) in enumerate(spans):
        last = i == len(spans) - 1 or name == "whole"
        # Half-open windows [a, b), the last one closed, so each sample counts once.
        mask = ((time >= a) & ((time <= b) if last else (time < b)) if time.size
                else np.zeros(0, dtype=bool))
        per_window[name] = {"start": a, "end": b,
                            **window_metrics(time[mask], e[mask], u[mask], band, cutoff_hz,
                                             end=b, settle_on=None if settle_on is None
                                             else settle_on[mask])}
    drift = {f"q{i}": _drift(signals[f"plant.q{i}"]) for i in (1, 2, 3)
             if f"plant.q{i}" in signals and len(signals[f"plant.q{i}"])}
    final = time >= end - FINAL_WINDOW_S if time.size else np.zeros(0, dtype=bool)
    tau_max = _controller_parameters(scenario).get(TORQUE_LIMIT.name, TORQUE_LIMIT.default)
    metrics = {
        "controlled_joint": joint,
        "controlled_joints": [list(segment)
                              for segment in controlled_segments(time, signals, scenario)],
        "status": get("status", "ok"),
        "end_time": end,
        "definitions": {
            "error": (f"e = q_j - q_ref (rad) of the joint j being positioned (the "
                      f"supervisor's phase, see controlled_joints), from {ERROR_SIGNAL}"
                      if point_to_point else f"e = q{joint} - q_ref (rad), from {ERROR_SIGNAL}"),
            "torque": f"u = {TORQUE_SIGNAL} (N·m)",
            "settling_band_rad": band,
            "settling_min_dwell_s": SETTLING_MIN_DWELL_S,
            "settling_time": ("s from the window start until "
                              + ("the target error max_i |q_i - target_q_i| (every joint at "
                                 "its target)" if point_to_point else "|e|")
                              + " stays <= band to the window end, for at least the minimum "
                              "dwell; null = not settled"),
            "hf_cutoff_hz": cutoff_hz,
            "hf_share_u": "power of the linearly detrended u above the cut-off over all "
                          "non-DC power, FFT periodogram",
            "tv_u": "sum |u[k+1] - u[k]| at the recorded interval (N·m)",
            "q1_drift": "max |q1 - q1(0)| over the run (rad)",
            "drift": "max |qi - qi(0)| of every recorded joint (rad)",
            "final_abs_error": f"max |e| over the last {FINAL_WINDOW_S:g} s of the run (rad)",
            "torque_limit_share": (f"share of the samples with |u| >= (1 - "
                                   f"{TORQUE_LIMIT_TOLERANCE:g}) tau_max, tau_max = "
                                   f"{float(tau_max):g} N·m"),
            "units": {name: unit for name, (_title, unit) in METRIC_INFO.items()},
            "verdict": VERDICT_RULE,
        },
        "windows": per_window,
        "q1_drift": drift.get("q1"),
        "drift": drift,
        "final_abs_error": float(np.max(np.abs(e[final]))) if final.any() else math.nan,
        "torque_limit_share": torque_limit_share(u, tau_max),
    }
    metrics["verdict"] = verdict(metrics)
    return metrics


def metric_names(scenario) -> list[str]:
    """The dotted names (``windows.after_12s.rms_error``, ``drift.q2``) of the numbers
    :func:`compute_metrics` gives a completed run of ``scenario`` (Scenario or dict), known
    before it runs from its stop time, events and recorded signals (a sweep checks its
    ``metrics`` against them before starting a cluster)."""
    data = _scenario_dict(scenario)
    experiment = data["experiment"]
    spans = ["whole", *(name for name, _, _ in windows(0.0, float(experiment["stop_time"]),
                                                       event_times(data)))]
    # Without experiment.record every output is recorded, the plant's joint angles too.
    record = experiment.get("record")
    joints = [i for i in (1, 2, 3) if record is None or f"plant.q{i}" in record]
    whole_run = [name for name in METRIC_INFO if name not in WINDOW_METRICS]
    return (["controlled_joint", "end_time", *whole_run]
            + [f"windows.{span}.{name}" for span in spans
               for name in ("start", "end", *WINDOW_METRICS)]
            + [f"drift.q{i}" for i in joints])


def _drift(q) -> float:
    q = np.asarray(q, dtype=float)
    return float(np.max(np.abs(q - q[0])))


def _json_safe(value):
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_metrics(metrics: dict, out_dir) -> Path:
    """Write ``metrics.json`` into ``out_dir`` (whole, then renamed); NaN becomes null."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "metrics.json"
    partial = out_dir / ".metrics.json.partial"
    partial.write_text(json.dumps(_json_safe(metrics), indent=1))
    partial.replace(path)
    return path
