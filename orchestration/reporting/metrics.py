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
- ``tv_u`` (N·m): total variation Σ|u[k+1] - u[k]| of ``controller.tau1_cmd`` at the
  recorded interval (record at the controller's sample period to see every switch).
- ``max_abs_u``, ``rms_u`` (N·m).
- ``hf_share_u`` (-): share of u's power above :data:`HF_CUTOFF_HZ`, from the FFT
  periodogram of the linearly detrended u (DC excluded); chattering puts power there, a
  smooth torque tracking the ~0.16 Hz reference has almost none.

and, for the whole run only, the drift of the internal joint 1, ``q1_drift`` = max |q1 -
q1(0)| (rad), which the paper never shows (``drift`` gives the same for every joint: a
braked joint's drift is its slip).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

SETTLING_BAND_RAD = 0.02
SETTLING_MIN_DWELL_S = 1.0
HF_CUTOFF_HZ = 10.0
TORQUE_SIGNAL = "controller.tau1_cmd"
ERROR_SIGNAL = "controller.e"
REFERENCE_SIGNAL = "controller.q_ref"
CONTROLLED_JOINT_DEFAULT = 3
WINDOW_METRICS = ("rms_error", "max_abs_error", "iae", "settling_time", "tv_u",
                  "max_abs_u", "rms_u", "hf_share_u")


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
                   end=None) -> dict:
    """Every metric of :data:`WINDOW_METRICS` on one window's samples (``end``: the
    window's end time, default its last sample)."""
    time, e, u = _as_array("time", time), _as_array("e", e), _as_array("u", u)
    if not (time.size == e.size == u.size):
        raise ValueError(f"time, e and u lengths differ: {time.size}, {e.size}, {u.size}")
    return {
        "rms_error": rms(e),
        "max_abs_error": float(np.max(np.abs(e))) if e.size else math.nan,
        "iae": iae(time, e),
        "settling_time": settling_time(time, e, band, end=end),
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


def controlled_joint(scenario) -> int:
    """Joint tracked by the controller: its ``mode`` parameter when 1-3, else 3.

    Mode 0 (point-to-point supervisor) moves every joint in turn; ``controller.e`` is then
    the error of whichever joint is being positioned, and joint 3 is reported as the
    reference joint.
    """
    params = (_scenario_dict(scenario).get("components", {}).get("controller", {})
              .get("parameters", {}))
    mode = int(params.get("mode", CONTROLLED_JOINT_DEFAULT))
    return mode if mode in (1, 2, 3) else CONTROLLED_JOINT_DEFAULT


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
        JSON-serialisable: ``controlled_joint``, ``status``, ``end_time``, ``definitions``
        (band, cut-off, methods), ``windows`` (name -> start, end and every metric, with
        ``"whole"`` first), ``q1_drift``.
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
                                             end=b)}
    drift = {f"q{i}": _drift(signals[f"plant.q{i}"]) for i in (1, 2, 3)
             if f"plant.q{i}" in signals and len(signals[f"plant.q{i}"])}
    return {
        "controlled_joint": joint,
        "status": get("status", "ok"),
        "end_time": end,
        "definitions": {
            "error": f"e = q{joint} - q_ref (rad), from {ERROR_SIGNAL}",
            "torque": f"u = {TORQUE_SIGNAL} (N·m)",
            "settling_band_rad": band,
            "settling_min_dwell_s": SETTLING_MIN_DWELL_S,
            "settling_time": "s from the window start until |e| stays <= band to the "
                             "window end, for at least the minimum dwell; null = not "
                             "settled",
            "hf_cutoff_hz": cutoff_hz,
            "hf_share_u": "power of the linearly detrended u above the cut-off over all "
                          "non-DC power, FFT periodogram",
            "tv_u": "sum |u[k+1] - u[k]| at the recorded interval (N·m)",
            "q1_drift": "max |q1 - q1(0)| over the run (rad)",
            "drift": "max |qi - qi(0)| of every recorded joint (rad)",
        },
        "windows": per_window,
        "q1_drift": drift.get("q1"),
        "drift": drift,
    }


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
