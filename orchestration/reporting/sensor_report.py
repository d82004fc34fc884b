"""The sensor study's figures and report (``passive-arm sensors``), and the lines the paper
report gains on its claims under realistic sensing.

From the runs of :mod:`passive_arm.studies.sensors` (metrics on the true tracking error,
:mod:`passive_arm.studies.sensing`): one figure per controller with its true error and
torque for the drawn sensor settings (:func:`write_figures`), and ``report.md``
(:func:`write_report`) with the metrics per controller and setting, the six claims of the
paper decided again by :func:`passive_arm.reporting.report.judge_claims` for every setting,
and findings computed from the numbers (:func:`findings`). :func:`claim_change_lines` is the
paper report's "under realistic sensing" section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from passive_arm.engine.results import write_whole
from passive_arm.reporting.metrics import HF_CUTOFF_HZ
from passive_arm.reporting.plots import envelope, save_figure
from passive_arm.reporting.report import (CHATTER_HF_SHARE_MAX, CLAIMS, REPRODUCED,
                                          after_last_event, after_name, fmt, judge_claims,
                                          whole)

FIGSIZE_IN = (8.0, 7.5)
ZOOM_S = 0.25
"""Length of the zoomed torque panel (s): single controller samples are visible."""
AFSC_ROLES = ("afsc", "afsc_tuned")
REFERENCE_KEYS = ("direct", "ideal")
SPEED_ESTIMATES = {0: "filtered", 1: "plain"}
"""EncoderSensor's speed_estimate values."""


def counts_text(counts: int) -> str:
    return "2^20" if counts == 2 ** 20 else str(counts)


def describe_sensor(scenario: dict, short: bool = False) -> str:
    """The sensing of a resolved scenario in words (from its ``sensor`` component);
    ``short``: the numbers only."""
    component = scenario.get("components", {}).get("sensor")
    if component is None:
        return "no sensor (the plant's exact values)"
    p = component.get("parameters", {})
    if component.get("fmu") != "EncoderSensor" and "counts_per_rev_3" not in p:
        return f"{component.get('fmu')}"
    counts = sorted({int(p.get(f"counts_per_rev_{i}", 4096)) for i in (1, 2, 3)})
    estimate = SPEED_ESTIMATES.get(int(p.get("speed_estimate", 0)), "?")
    speed = (f"speed by a filtered difference ({fmt(float(p.get('speed_cutoff', 10.0)))} Hz)"
             if estimate == "filtered" else "speed by a plain difference")
    rate = component.get("step_multiple", 1) * scenario["experiment"]["step"]
    noise = float(p.get("noise_std", 0.0))
    delay = int(p.get("delay_samples", 0))
    if short:
        return (f"{'/'.join(counts_text(c) for c in counts)} counts/rev, "
                + (f"{fmt(float(p.get('speed_cutoff', 10.0)))} Hz filtered speed"
                   if estimate == "filtered" else "plain-difference speed")
                + f", {rate * 1e3:g} ms sampling, "
                + (f"{noise:g} rad noise" if noise else "no noise") + ", "
                + (f"{delay}-sample delay" if delay else "no delay"))
    return (f"EncoderSensor: {'/'.join(counts_text(c) for c in counts)} counts per "
            f"revolution, {speed}, sampled every {rate * 1e3:g} ms, "
            + (f"noise {noise:g} rad std" if noise else "no noise") + ", "
            + (f"{delay} sample{'s' if delay > 1 else ''} ({delay * rate * 1e3:g} ms) of "
               "delay" if delay else "no delay"))


@dataclass
class Layout:
    """Which settings of a study answer which question (setting keys), for the findings.

    Attributes
    ----------
    resolutions : tuple of int
        Counts per revolution of the grid.
    grid : dict
        Speed estimate ("filtered", "plain") -> (clean keys, noisy-and-delayed keys), one
        per resolution.
    base : str
        The clean filtered setting at the realistic resolution.
    variants : list of (str, str)
        (what changes, key) against ``base``.
    cutoffs : list of (float, str)
        (cut-off Hz, key) at the realistic resolution, ``base``'s among them.
    counts, noise, delay, cutoff :
        The realistic resolution, noise std (rad), delay (samples) and cut-off (Hz).
    """

    resolutions: tuple
    grid: dict
    base: str
    variants: list
    cutoffs: list
    counts: int
    noise: float
    delay: int
    cutoff: float


@dataclass
class SensorRun:
    """One controller × sensor setting run."""

    law: str
    role: str
    setting: object
    scenario: dict
    folder: str
    status: str
    error: str
    metrics: dict
    wall_time_s: float


@dataclass
class FigureData:
    """What the figures draw of one run: time, true tracking error, torque."""

    time: np.ndarray
    error: np.ndarray
    torque: np.ndarray


# -- figures ----------------------------------------------------------------------------------

def write_figures(data: dict, settings: list, laws, out_dir: Path) -> list[Path]:
    """One figure per controller: true error and torque over the run, and the torque over
    :data:`ZOOM_S` s from three quarters of the run (after the payload change, settled); a
    line per drawn setting, one legend below the panels."""
    paths = []
    for spec in laws:
        mine = [(s, data[spec.label, s.key]) for s in settings if (spec.label, s.key) in data]
        if not mine:
            continue
        fig = Figure(figsize=FIGSIZE_IN, layout="constrained")
        axes = fig.subplots(3, 1)
        end = min(float(d.time[-1]) for _, d in mine)
        start = 0.75 * end
        window = (start, min(end, start + ZOOM_S))
        for setting, d in mine:
            # The references (no sensor, ideal) in black, drawn over the encoders.
            # The encoders half transparent: the clean one stays visible under the noisy.
            style = ({"color": "black", "zorder": 3} if setting.key in REFERENCE_KEYS
                     else {"alpha": 0.75})
            axes[0].plot(*envelope(d.time, d.error), linewidth=0.7, label=setting.label,
                         **style)
            axes[1].plot(*envelope(d.time, d.torque), linewidth=0.7, label=setting.label,
                         **style)
            mask = (d.time >= window[0]) & (d.time <= window[1])
            axes[2].plot(d.time[mask], d.torque[mask], linewidth=0.8,
                         drawstyle="steps-pre", label=setting.label, **style)
        titles = ("true tracking error e = q3 - q_ref (rad)", "torque command tau1 (N·m)",
                  f"tau1 (N·m), {window[0]:g}-{window[1]:g} s")
        for ax, title in zip(axes, titles):
            ax.set_ylabel(title, fontsize=8)
            ax.grid(True, alpha=0.3)
        axes[0].set_yscale("symlog", linthresh=1e-3)
        axes[-1].set_xlabel("time (s)")
        axes[0].set_title(f"{spec.label}: sensing at {mine[-1][0].label.split(',')[0]}",
                          fontsize=10)
        axes[0].set_xlim(axes[1].get_xlim())
        # Below the panels, where it hides no data.
        fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center",
                   ncols=min(len(mine), 2), fontsize=8)
        paths.append(save_figure(fig, Path(out_dir) / f"{spec.role}_sensors.png"))
    return paths


# -- tables -----------------------------------------------------------------------------------

def _table(header, rows) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |"
              for row in rows), ""]


METRICS_HEADER = ["sensing", "status", "rms e (rad)", "rms e after (rad)",
                  "max abs e after (rad)", "settling (s)", "tv_u (N·m)", "max abs u (N·m)",
                  "rms u (N·m)", "u power > cut-off", "controller's rms e (rad)",
                  "angle error rms (rad)", "speed error rms (rad/s)"]


def metrics_row(run: SensorRun) -> list[str]:
    w, a, m = whole(run.metrics), after_last_event(run.metrics), run.metrics["measured"]
    return [run.setting.label, run.status, fmt(w["rms_error"]), fmt(a["rms_error"]),
            fmt(a["max_abs_error"]), fmt(w["settling_time"]), fmt(w["tv_u"]),
            fmt(w["max_abs_u"]), fmt(w["rms_u"]), fmt(w["hf_share_u"]),
            fmt(m["rms_error"]), fmt(m["angle_rms"]), fmt(m["speed_rms"])]


def verdicts(runs: list[SensorRun]) -> dict:
    """(setting key, AFSC label) -> the claims' verdicts of that AFSC run against the CSMC
    run of the same setting (settings without both are left out)."""
    by = {(r.role, r.setting.key): r for r in runs}
    judged = {}
    for run in runs:
        csmc = by.get(("csmc", run.setting.key))
        if run.role in AFSC_ROLES and csmc is not None:
            params = run.scenario["components"]["controller"]["parameters"]
            judged[run.setting.key, run.law] = judge_claims(run.metrics, csmc.metrics,
                                                            params)
    return judged


def held(verdict_list) -> list[str]:
    return [v["key"] for v in verdict_list if v["verdict"] == REPRODUCED]


def claims_rows(judged: dict, settings: list, label: str) -> list[list[str]]:
    rows = []
    for setting in settings:
        v = judged.get((setting.key, label))
        if v is None:
            continue
        rows.append([setting.label, *("yes" if x["verdict"] == REPRODUCED else "no"
                                      for x in v), f"{len(held(v))} of {len(v)}"])
    return rows


# -- findings ---------------------------------------------------------------------------------

def _get(by, role, key):
    run = by.get((role, key))
    return run if run is not None and run.status == "ok" else None


def _series(by, role, keys, read) -> str:
    return " / ".join(fmt(read(by[role, k])) if _get(by, role, k) else "failed"
                      for k in keys)


def findings(runs: list[SensorRun], layout: Layout, identical: dict) -> list[str]:
    """Sentences computed from the numbers: what each sensor setting changes."""
    by = {(r.role, r.setting.key): r for r in runs}
    keys = {r.setting.key for r in runs}
    laws = list(dict.fromkeys((r.law, r.role) for r in runs))
    lines = []
    if identical:
        worst = max(identical.values())
        lines.append(f"- The IdealSensor FMU in the loop against the direct connection: "
                     f"largest difference over every shared recorded signal "
                     f"{fmt(worst)} over the runs of {', '.join(identical)} ("
                     + ("bit-identical" if worst == 0.0 else "NOT identical") + ").")
    counts = "/".join(counts_text(c) for c in layout.resolutions)

    def after_rms(r):
        return after_last_event(r.metrics)["rms_error"]

    def hf(r):
        return whole(r.metrics)["hf_share_u"]

    def speed_error(r):
        return r.metrics["measured"]["speed_rms"]

    reference = "ideal" if "ideal" in keys else "direct"
    for speed, (clean, noisy) in layout.grid.items():
        if not set(clean) <= keys:
            continue
        what = (f"the filtered difference ({fmt(layout.cutoff)} Hz)" if speed == "filtered"
                else "the plain difference")
        lines.append(f"- Speed by {what}, {counts} counts: RMS speed error "
                     f"{_series(by, 'csmc', clean, speed_error)} rad/s (CSMC runs).")
        for law, role in laws:
            if _get(by, role, reference) is None:
                continue
            ref = by[role, reference]
            lines.append(
                f"  - {law}: RMS true error after the payload change "
                f"{fmt(after_rms(ref))} rad with the {reference} sensor, "
                f"{_series(by, role, clean, after_rms)} rad clean, "
                f"{_series(by, role, noisy, after_rms)} rad with noise {layout.noise:g} rad "
                f"and a {layout.delay}-sample delay; torque power above "
                f"{HF_CUTOFF_HZ:g} Hz {fmt(hf(ref))}, {_series(by, role, clean, hf)} "
                f"clean, {_series(by, role, noisy, hf)} with noise and delay.")
    lag = _lag_line(by, layout, keys)
    if lag:
        lines.append(lag)
    encoders = list(dict.fromkeys(r.setting for r in runs
                                  if r.setting.key not in REFERENCE_KEYS))
    for law, role in laws:
        if role not in AFSC_ROLES:
            continue
        free = [s.label for s in encoders if _get(by, role, s.key)
                and hf(by[role, s.key]) <= CHATTER_HF_SHARE_MAX]
        lines.append(f"- {law}: torque chattering-free (power above {HF_CUTOFF_HZ:g} Hz "
                     f"<= {CHATTER_HF_SHARE_MAX:g}) in {len(free)} of {len(encoders)} "
                     "encoder settings" + (f": {'; '.join(free)}." if free else "."))
    base = layout.base
    if base in keys:
        for what, key in layout.variants:
            if key not in keys:
                continue
            parts = [f"{law} {fmt(after_rms(by[role, base]))} -> "
                     f"{fmt(after_rms(by[role, key]))} rad (HF share "
                     f"{fmt(hf(by[role, base]))} -> {fmt(hf(by[role, key]))})"
                     for law, role in laws if _get(by, role, base) and _get(by, role, key)]
            lines.append(f"- At {layout.counts} counts, filtered, {what}: RMS true error "
                         "after the payload change " + "; ".join(parts) + ".")
        cut_keys = [k for _, k in layout.cutoffs]
        if set(cut_keys) <= keys:
            lines.append(
                f"- The cut-off trades speed ripple for lag (at {layout.counts} counts, "
                f"{'/'.join(fmt(c) for c, _ in layout.cutoffs)} Hz): RMS speed error "
                f"{_series(by, 'csmc', cut_keys, speed_error)} rad/s; CSMC's RMS true "
                f"error after the payload change {_series(by, 'csmc', cut_keys, after_rms)} "
                f"rad; torque power above {HF_CUTOFF_HZ:g} Hz, AFSC paper constants "
                f"{_series(by, 'afsc', cut_keys, hf)}, tuned "
                f"{_series(by, 'afsc_tuned', cut_keys, hf)}.")
    return lines


def _lag_line(by, layout: Layout, keys) -> str:
    """The filtered difference's lag as the CSMC's error floor: its group delay 1/(2π f_c)
    times the reference's peak acceleration A ω², over λ, against the measured peaks; whether
    the two finest resolutions' peaks show the floor (the finer within a factor 2 of the
    coarser) is decided from them."""
    clean = layout.grid.get("filtered", ([], []))[0]
    pairs = [(c, by.get(("csmc", k))) for c, k in zip(layout.resolutions, clean) if k in keys]
    pairs = [(c, r) for c, r in pairs if r is not None and r.status == "ok"]
    if len(pairs) < 2:
        return ""
    params = pairs[0][1].scenario["components"]["controller"]["parameters"]
    amplitude = float(params.get("ref_amplitude", math.nan))
    omega = float(params.get("ref_frequency", math.nan))
    lam = float(params.get("lambda_s", math.nan))
    delay = 1.0 / (2.0 * math.pi * layout.cutoff)
    floor = delay * amplitude * omega ** 2 / lam
    peaks = [after_last_event(r.metrics)["max_abs_error"] for _, r in pairs]
    (coarse, _), (fine, _) = pairs[-2:]
    levelled = peaks[-1] >= 0.5 * peaks[-2]
    trend = (f"stops falling with resolution ({counts_text(coarse)} -> {counts_text(fine)} "
             f"counts: max |e| after the payload change {fmt(peaks[-2])} -> "
             f"{fmt(peaks[-1])} rad)" if levelled else
             f"still falls with resolution ({counts_text(coarse)} -> {counts_text(fine)} "
             f"counts: {fmt(peaks[-2])} -> {fmt(peaks[-1])} rad), no floor reached")
    return (f"- With the filtered difference the CSMC's error {trend}. The estimate of the "
            f"floor: the filter's group delay 1/(2 pi f_c) = {fmt(delay * 1e3)} ms lags the "
            f"measured speed by about {fmt(delay * amplitude * omega ** 2)} rad/s at the "
            f"reference's peak acceleration A w^2 = {fmt(amplitude * omega ** 2)} rad/s2, "
            f"which S = e' + lambda e turns into |e| of about {fmt(floor)} rad (lambda = "
            f"{fmt(lam)} 1/s); measured max |e| after the payload change: "
            f"{' / '.join(fmt(p) for p in peaks)} rad at "
            f"{'/'.join(counts_text(c) for c, _ in pairs)} counts.")


# -- the claims: the study's table and the paper report's lines ------------------------------

def claim_change_lines(baseline: dict, sensed: dict, sensing: str) -> list[str]:
    """One line per claim: does its verdict change from ``baseline`` to ``sensed``?

    ``baseline`` and ``sensed`` map an AFSC run's label to its verdicts
    (:func:`~passive_arm.reporting.report.judge_claims`); ``sensing`` names the sensor
    settings.
    """
    lines = []
    for i, claim in enumerate(CLAIMS):
        parts, changed = [], False
        for label, before in baseline.items():
            after = sensed.get(label)
            if after is None:
                parts.append(f"{label}: not run")
                continue
            b, a = before[i]["verdict"], after[i]["verdict"]
            changed |= a != b
            parts.append(f"{label} {b} -> {a}"
                         + (f" ({after[i]['numbers']})" if a != b else ""))
        lines.append(f"- *{claim.paper}*: " + ("verdict CHANGES" if changed else "unchanged")
                     + f" with {sensing}: " + "; ".join(parts) + ".")
    return lines


def write_report(out_dir: Path, runs: list[SensorRun], settings: list, figures: list[str],
                 identical: dict, description: str, preamble: str, layout: Layout,
                 realistic: tuple[str, dict], fragments: list[str]) -> Path:
    """Write ``report.md``.

    ``realistic`` is the realistic sensor fragment's name and its resolved ``sensor``
    component: the setting whose claim changes are listed with their numbers.
    """
    fragment, realistic_sensor = realistic
    laws = list(dict.fromkeys((r.law, r.role) for r in runs))
    first = runs[0].metrics if runs else {}
    defs = first.get("definitions", {})
    realistic_text = describe_sensor({"components": {"sensor": realistic_sensor},
                                      "experiment": runs[0].scenario["experiment"]}) \
        if runs else ""
    lines = ["# Sensors: the paper's claims with the measurements a real arm has", "",
             preamble, "",
             "Scenario: the paper's (`paper_csmc`, `paper_boundary_layer`, `paper_afsc`, "
             "`paper_afsc_tuned`) with the sensor of each row between the plant and the "
             "controller's q1..3, qd1..3 inputs (`--set sensor=<fragment>` and "
             "`sensor.<parameter>=...`; shipped fragments: "
             + ", ".join(f"`{f}`" for f in fragments) + ").", "",
             " ".join(description.split()), "",
             f"Realistic sensing (fragment `{fragment}`): {realistic_text}.", "",
             "## Definitions", "",
             "Every metric and claim is computed on the **true** tracking error e = q3 - "
             "q_ref, the plant's angle at each controller sample minus the reference then; "
             "the controller's own e (from the measured angle) is the column *controller's "
             "rms e*. Angle and speed errors: the sensor's outputs at each sample against "
             "the plant's values then (controlled joint). *after*: window "
             f"`{after_name(first) if first else ''}` (from the payload change to the end). "
             f"Settling band {fmt(defs.get('settling_band_rad'))} rad; torque power "
             f"cut-off {fmt(defs.get('hf_cutoff_hz'))} Hz. Each encoder reads "
             "delta floor(q / delta) (delta = 2 pi / counts): a mean error of -delta/2.",
             "", "## Sensor settings", "",
             *_table(["setting", "sensing"],
                     [[s.label, next((describe_sensor(r.scenario) for r in runs
                                      if r.setting.key == s.key), "")]
                      for s in settings]),
             "## Metrics", ""]
    for law, role in laws:
        mine = [r for r in runs if r.role == role]
        lines += [f"### {law}", "", *_table(METRICS_HEADER, [metrics_row(r) for r in mine])]
    failed = [r for r in runs if r.status != "ok"]
    if failed:
        lines += ["Failed runs:", "", *(f"- {r.law} + {r.setting.label}: "
                                        f"{r.error.strip().splitlines()[0] if r.error else ''}"
                                        for r in failed), ""]
    judged = verdicts(runs)
    lines += ["## The paper's claims under each sensing", "",
              "Each claim decided again by the paper report's rule "
              "(`passive_arm.reporting.report.CLAIMS`) on the true-error metrics, the AFSC "
              "run against the CSMC run of the same sensing; yes = REPRODUCED.", ""]
    header = ["sensing", *(c.key for c in CLAIMS), "reproduced"]
    for law, role in laws:
        if role in AFSC_ROLES:
            lines += [f"### {law}", "", *_table(header, claims_rows(judged, settings, law))]
    lines += ["Claims: " + "; ".join(f"`{c.key}`: {c.paper} ({c.rule})" for c in CLAIMS),
              ""]
    reference = "ideal" if any(s.key == "ideal" for s in settings) else "direct"
    baseline = {law: judged[reference, law] for law, role in laws
                if (reference, law) in judged}
    realistic_key = next((s.key for s in settings
                          if s.key not in REFERENCE_KEYS
                          and any(r.setting.key == s.key
                                  and r.scenario["components"].get("sensor")
                                  == realistic_sensor for r in runs)), None)
    if realistic_key is not None and baseline:
        sensed = {law: judged[realistic_key, law] for law in baseline
                  if (realistic_key, law) in judged}
        lines += [f"Under the realistic sensing against the {reference} sensor, with the "
                  "numbers of the changed verdicts:", "",
                  *claim_change_lines(baseline, sensed, f"`{fragment}`"), ""]
    lines += ["## What changes (computed)", "", *findings(runs, layout, identical), ""]
    lines += ["## Figures", "",
              "Per controller: the true error, the torque command, and the torque over "
              f"{ZOOM_S:g} s from three quarters of the run (after the payload change, "
              "settled; single controller samples visible), with the ideal sensor and the "
              "filtered-speed encoder at the realistic resolution, clean and with the "
              "realistic noise and delay.", "", *(f"![{Path(f).stem}]({f})" for f in figures),
              ""]
    return write_whole(Path(out_dir) / "report.md", "\n".join(lines))
