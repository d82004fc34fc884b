"""The paper's claims as computed rules, and the Markdown report of a reproduction.

Each claim of the paper about the adaptive fuzzy sliding controller (AFSC) is a
:class:`Claim`: the paper's words, a rule stated in words, and a function of the metrics
(:mod:`passive_arm.reporting.metrics`) of an AFSC run and of the conventional sliding controller
(CSMC) run that decides it. Verdicts and the numbers that decide them are computed, never
written by hand; a claim whose rule fails is reported NOT REPRODUCED with those numbers.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from passive_arm.controller.digital import PARAMETERS as CONTROLLER_PARAMETERS
from passive_arm.controller.sliding import LAW, LAWS
from passive_arm.reporting.metrics import FINAL_WINDOW_S, VERDICT_RULE

REPRODUCED = "REPRODUCED"
NOT_REPRODUCED = "NOT REPRODUCED"

CHATTER_HF_SHARE_MAX = 0.05
"""Largest share of the torque's power above the cut-off for a chattering-free torque."""
CHATTER_TV_RATIO_MAX = 0.1
"""Largest ratio tv_u(AFSC) / tv_u(CSMC) for "chattering eliminated"."""
PAYLOAD_PEAK_ERROR_MAX_RAD = 0.1
"""Largest |e| after the payload change for "robust" (a tenth of the 1 rad initial error)."""

CONTROLLER_FMU = "SlidingController"
CHOICE_NAMES = {CONTROLLER_FMU: {
    p.name: (p, tuple(law.label for law in LAWS) if p is LAW else p.choices)
    for p in CONTROLLER_PARAMETERS if p.choices is not None}}
"""FMU -> enumerated parameter -> (its declaration, the meaning of each allowed value; a
law by its name in reports)."""

PAPER_FIGURES = {
    5: ("csmc", "tracking", "Dynamic tracking of joint 3 by CSMC with payload change at "
        "time = 12 sec and unstructured uncertainty"),
    6: ("csmc", "torque", "Input torque for dynamic tracking of joint 3 by CSMC with payload "
        "change and unstructured uncertainty"),
    7: ("csmc", "sliding_surface", "Sliding surface for dynamic tracking of joint 3 by CSMC "
        "with payload change and unstructured uncertainty"),
    8: ("csmc", "tracking_error", "Tracking error for dynamic tracking of joint 3 by CSMC "
        "with payload change and unstructured uncertainty"),
    9: ("afsc", "tracking", "Dynamic tracking of joint 3 by ASFC with payload change at "
        "time = 12 sec and unstructured uncertainty"),
    10: ("afsc", "theta", "Parameter vector update for dynamic tracking of joint 3 by ASFC "
         "with payload change and unstructured uncertainty"),
    11: ("afsc", "torque", "Input torque for dynamic tracking of joint 3 by ASFC with "
         "payload change and unstructured uncertainty"),
    12: ("afsc", "sliding_surface", "Sliding surface for dynamic tracking of joint 3 by ASFC "
         "with payload change and unstructured uncertainty"),
    13: ("afsc", "tracking_error", "Tracking error for dynamic tracking of joint 3 by ASFC "
         "with payload change and unstructured uncertainty"),
}
"""Paper figure number -> (role of the run it shows, figure file stem, the paper's caption)."""
OVERLAY_PREFIX = "overlay_"
"""File name prefix of the figures overlaying every run."""
OWN_CAPTIONS = {
    "abs_error_log": "Not in the paper: |e| of paper figs 8 and 13 on a log scale, where "
                     "an error of 1e-4 rad shows beside one of 0.1 rad.",
    "torque_zoom": "Not in the paper: a short stretch of the torques of paper figs 6 and "
                   "11, where single controller samples, and chattering, show.",
    "joint1": "Not in the paper, which never shows joint 1: the internal dynamics.",
    "internal_joints": "Not in the paper: the joints not tracked (joint 1: the internal "
                       "dynamics; a braked joint's motion is its slip).",
    "brakes": "Not in the paper: the brake commands.",
}
"""Captions of the figures (by file stem, overlay prefix removed) no paper figure shows."""


@dataclass
class RunEntry:
    """One run of a report.

    Attributes
    ----------
    label : str
        Row name (e.g. "CSMC", "AFSC (paper constants)").
    role : str
        What the run stands for in the claims: "csmc", "boundary_layer", "afsc",
        "afsc_tuned" or "extra".
    metrics : dict
        :func:`passive_arm.reporting.metrics.compute_metrics` output.
    scenario : dict
        The resolved scenario (``Scenario.to_dict()``).
    folder : str
        The run's folder, relative to the report.
    figures : list of str
        Figure files, relative to the report.
    status : str
    error : str
    wall_time_s : float
    """

    label: str
    role: str
    metrics: dict
    scenario: dict
    folder: str = ""
    figures: list = field(default_factory=list)
    status: str = "ok"
    error: str = ""
    wall_time_s: float = math.nan

    @property
    def controller_parameters(self) -> dict:
        """The controller component's parameters in the run's scenario."""
        return self.scenario.get("components", {}).get("controller", {}).get(
            "parameters", {})


def whole(metrics: dict) -> dict:
    """The whole-run window of a metrics dict."""
    return metrics["windows"]["whole"]


def after_last_event(metrics: dict) -> dict:
    """The last window (after the last event); the whole run if there are no events."""
    names = [n for n in metrics["windows"] if n != "whole"]
    return metrics["windows"][names[-1] if names else "whole"]


def after_name(metrics: dict) -> str:
    """Name of the window :func:`after_last_event` returns."""
    names = [n for n in metrics["windows"] if n != "whole"]
    return names[-1] if names else "whole"


def fmt(value, digits=4) -> str:
    """A number for the report: ``never`` for None (not settled), ``n/a`` for NaN."""
    if value is None:
        return "never"
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int):
        return str(value)
    if not math.isfinite(value):
        return "n/a"
    if value != 0.0 and (abs(value) >= 1e5 or abs(value) < 1e-3):
        return f"{value:.{digits - 1}e}"
    return f"{value:.{digits}g}"


def _seconds(value) -> str:
    """A time for a verdict: ``never`` for None, else "<value> s"."""
    return "never" if value is None else f"{fmt(value)} s"


def _settle(value) -> float:
    return math.inf if value is None else float(value)


def _status_note(entry_metrics: dict, label: str) -> str:
    status = entry_metrics.get("status", "ok")
    if status == "ok":
        return ""
    return f" ({label} run {status} at t = {fmt(entry_metrics.get('end_time'))} s)"


@dataclass(frozen=True)
class Claim:
    """A claim of the paper and the rule that decides it.

    ``judge(afsc, csmc, afsc_parameters)`` takes the metrics of the AFSC and CSMC runs and
    the AFSC run's controller parameters, and returns ``(holds, numbers)``.
    """

    key: str
    paper: str
    rule: str
    judge: Callable[[dict, dict, dict], tuple[bool, str]]


def _chattering(afsc, csmc, _params):
    hf = whole(afsc)["hf_share_u"]
    tv_a, tv_c = whole(afsc)["tv_u"], whole(csmc)["tv_u"]
    ratio = tv_a / tv_c if tv_c > 0 else math.inf
    holds = (hf is not None and math.isfinite(hf) and hf <= CHATTER_HF_SHARE_MAX
             and ratio <= CHATTER_TV_RATIO_MAX and afsc.get("status") == "ok")
    return holds, (f"hf_share_u = {fmt(hf)} (CSMC {fmt(whole(csmc)['hf_share_u'])}); "
                   f"tv_u = {fmt(tv_a)} vs CSMC {fmt(tv_c)} N·m, ratio {fmt(ratio)}"
                   + _status_note(afsc, "AFSC"))


def _lower_torque(afsc, csmc, _params):
    wa, wc = whole(afsc), whole(csmc)
    holds = (wa["rms_u"] < wc["rms_u"] and wa["max_abs_u"] < wc["max_abs_u"]
             and afsc.get("status") == "ok")
    return holds, (f"rms_u = {fmt(wa['rms_u'])} vs {fmt(wc['rms_u'])} N·m; max_abs_u = "
                   f"{fmt(wa['max_abs_u'])} vs {fmt(wc['max_abs_u'])} N·m"
                   + _status_note(afsc, "AFSC"))


def _better_tracking(afsc, csmc, _params):
    wa, wc = whole(afsc), whole(csmc)
    aa, ac = after_last_event(afsc), after_last_event(csmc)
    holds = (wa["rms_error"] < wc["rms_error"] and aa["rms_error"] < ac["rms_error"]
             and afsc.get("status") == "ok")
    return holds, (f"rms_error whole = {fmt(wa['rms_error'])} vs {fmt(wc['rms_error'])} "
                   f"rad; {after_name(afsc)} = {fmt(aa['rms_error'])} vs "
                   f"{fmt(ac['rms_error'])} rad" + _status_note(afsc, "AFSC"))


def _faster_settling(afsc, csmc, _params):
    sa, sc = whole(afsc)["settling_time"], whole(csmc)["settling_time"]
    holds = _settle(sa) < _settle(sc) and afsc.get("status") == "ok"
    band = afsc.get("definitions", {}).get("settling_band_rad")
    return holds, (f"settling_time (|e| <= {fmt(band)} rad to the end) = {_seconds(sa)} vs "
                   f"CSMC {_seconds(sc)}" + _status_note(afsc, "AFSC"))


def _robust_payload(afsc, _csmc, _params):
    after = after_last_event(afsc)
    settle, peak = after["settling_time"], after["max_abs_error"]
    holds = (settle is not None and peak <= PAYLOAD_PEAK_ERROR_MAX_RAD
             and afsc.get("status") == "ok")
    band = afsc.get("definitions", {}).get("settling_band_rad")
    return holds, (f"{after_name(afsc)}: max_abs_error = {fmt(peak)} rad, back inside "
                   f"{fmt(band)} rad after: {_seconds(settle)}" + _status_note(afsc, "AFSC"))


def _k_zero(afsc, _csmc, params):
    k = float(params.get("k_robust", math.nan))
    settle = whole(afsc)["settling_time"]
    holds = k == 0.0 and afsc.get("status") == "ok" and settle is not None
    return holds, (f"k_robust = {fmt(k)}; run {afsc.get('status')}; settling_time = "
                   f"{_seconds(settle)}")


CLAIMS = (
    Claim("chattering", "the chattering is eliminated",
          f"AFSC's share of torque power above the cut-off <= {CHATTER_HF_SHARE_MAX:g} and "
          f"tv_u(AFSC) <= {CHATTER_TV_RATIO_MAX:g} x tv_u(CSMC), whole run", _chattering),
    Claim("lower_torque", "input torque smooth and its magnitude lower than CSMC's",
          "rms_u and max_abs_u of AFSC both below CSMC's, whole run", _lower_torque),
    Claim("better_tracking", "tracking performance better than the CSMC's",
          "rms_error of AFSC below CSMC's over the whole run and after the payload change",
          _better_tracking),
    Claim("faster_settling", "a faster settling time is achieved",
          "settling_time of AFSC (whole run, band as in the metrics) shorter than CSMC's; "
          "never settling counts as infinite", _faster_settling),
    Claim("robust_payload", "robust to the payload change (structured uncertainty)",
          f"after the payload change, AFSC's peak |e| <= {PAYLOAD_PEAK_ERROR_MAX_RAD:g} rad "
          "and |e| returns inside the settling band and stays there to the end",
          _robust_payload),
    Claim("k_zero", "performs satisfactorily even when k is set to zero",
          "the AFSC run has k_robust = 0, completes, and settles inside the band",
          _k_zero),
)


def judge_claims(afsc: RunEntry | dict, csmc: RunEntry | dict,
                 afsc_parameters: dict | None = None) -> list[dict]:
    """Every claim's verdict for one AFSC run against the CSMC run.

    Parameters
    ----------
    afsc, csmc : RunEntry or dict
        Runs (or their metrics dicts).
    afsc_parameters : dict, optional
        The AFSC controller's parameters (taken from the entry when it is a RunEntry).

    Returns
    -------
    list of dict
        ``key``, ``paper``, ``rule``, ``verdict`` (:data:`REPRODUCED` or
        :data:`NOT_REPRODUCED`) and ``numbers`` per claim of :data:`CLAIMS`.
    """
    if isinstance(afsc, RunEntry):
        afsc_parameters = afsc.controller_parameters if afsc_parameters is None \
            else afsc_parameters
        afsc = afsc.metrics
    if isinstance(csmc, RunEntry):
        csmc = csmc.metrics
    verdicts = []
    for claim in CLAIMS:
        holds, numbers = claim.judge(afsc, csmc, afsc_parameters or {})
        verdicts.append({"key": claim.key, "paper": claim.paper, "rule": claim.rule,
                         "verdict": REPRODUCED if holds else NOT_REPRODUCED,
                         "numbers": numbers})
    return verdicts


METRIC_COLUMNS = (
    ("verdict", None, "verdict"),
    ("rms e (rad)", "whole", "rms_error"),
    ("rms e after (rad)", "after", "rms_error"),
    ("max abs e after (rad)", "after", "max_abs_error"),
    ("IAE (rad·s)", "whole", "iae"),
    ("settling (s)", "whole", "settling_time"),
    ("re-settling after (s)", "after", "settling_time"),
    ("tv_u (N·m)", "whole", "tv_u"),
    ("max abs u (N·m)", "whole", "max_abs_u"),
    ("rms u (N·m)", "whole", "rms_u"),
    ("u power > cut-off", "whole", "hf_share_u"),
    ("q1 drift (rad)", None, "q1_drift"),
    (f"max abs e last {FINAL_WINDOW_S:g} s (rad)", None, "final_abs_error"),
    ("u at limit", None, "torque_limit_share"),
)


def metrics_row(entry: RunEntry) -> list[str]:
    """One metrics-table row of a run (cells as text)."""
    cells = [entry.label]
    for _title, window, key in METRIC_COLUMNS:
        if window is None:
            value = entry.metrics.get(key)
        else:
            w = whole(entry.metrics) if window == "whole" else after_last_event(entry.metrics)
            value = w[key]
        cells.append(fmt(value))
    cells.append(fmt(entry.wall_time_s, 3))
    return cells


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in rows]
    return lines


def metrics_table(entries: list[RunEntry]) -> list[str]:
    """The metrics table (Markdown lines), one row per run."""
    header = ["run"] + [t for t, _w, _k in METRIC_COLUMNS] + ["wall (s)"]
    return _table(header, [metrics_row(e) for e in entries])


def claims_table(csmc: RunEntry, afsc_runs: list[RunEntry]) -> list[str]:
    """The claims table: one row per claim, a verdict column per AFSC run."""
    verdicts = [judge_claims(a, csmc) for a in afsc_runs]
    header = ["paper's claim", "rule"] + [a.label for a in afsc_runs]
    rows = []
    for i, claim in enumerate(CLAIMS):
        rows.append([f"{claim.paper}", claim.rule]
                    + [f"**{v[i]['verdict']}**: {v[i]['numbers']}" for v in verdicts])
    return _table(header, rows)


def _parameters(entry: RunEntry, component: str) -> dict:
    return entry.scenario.get("components", {}).get(component, {}).get("parameters", {})


def parameter_text(entry: RunEntry, component: str, key: str) -> str:
    """A parameter's value as the report shows it: an enumeration by its meaning and code
    (``law`` 2 as "AFSC (2)", :data:`CHOICE_NAMES`), a number by :func:`fmt`."""
    value = _parameters(entry, component)[key]
    fmu = entry.scenario.get("components", {}).get(component, {}).get("fmu")
    enumeration = CHOICE_NAMES.get(fmu, {}).get(key)
    if enumeration is None:
        return fmt(value, 8)
    declared, meanings = enumeration
    code = declared.check(value)
    return f"{meanings[declared.allowed.index(code)]} ({code})"


def parameter_lines(entries: list[RunEntry], component: str) -> list[str]:
    """A component's parameters: those shared by every run on one line, a table of the
    ones that differ (``(default)`` where a run leaves the FMU's default)."""
    keys = []
    for e in entries:
        keys += [k for k in _parameters(e, component) if k not in keys]
    shared, differing = [], []
    for key in keys:
        values = [_parameters(e, component).get(key) for e in entries]
        (shared if all(v == values[0] and v is not None for v in values)
         else differing).append(key)
    lines = [f"{component} parameters" + (" (all runs)" if len(entries) > 1 else "")
             + ": " + ", ".join(f"{k} = {parameter_text(entries[0], component, k)}"
                                for k in shared), ""]
    if differing:
        rows = [[key] + [parameter_text(e, component, key)
                         if key in _parameters(e, component) else "(default)"
                         for e in entries] for key in differing]
        lines += _table([f"{component} parameter"] + [e.label for e in entries], rows)
        lines.append("")
    return lines


def figure_caption(role: str, figure: str) -> str:
    """Which paper figure (:data:`PAPER_FIGURES`) a figure of a run in ``role`` stands for,
    or what it shows that the paper does not.

    Parameters
    ----------
    role : str
        A run's role (:class:`RunEntry`), or ``"overlay"`` for a figure of every run.
    figure : str
        The figure's file (its stem names the quantity).
    """
    quantity = Path(figure).stem.removeprefix(OVERLAY_PREFIX)
    shown = {r: n for n, (r, q, _caption) in PAPER_FIGURES.items() if q == quantity}
    if not shown:
        return OWN_CAPTIONS.get(quantity, "Not in the paper.")
    both = " and ".join(f"{n} ({r.upper()})" for r, n in shown.items())
    if role == "overlay":
        return f"Paper figs {both} on one axis, with every run of the table."
    if role in shown:
        return f'Paper fig. {shown[role]}: "{PAPER_FIGURES[shown[role]][2]}."'
    if role == "afsc_tuned" and "afsc" in shown:
        return (f"The quantity of paper fig. {shown['afsc']} (AFSC), with the tuned set, "
                "which the paper does not use.")
    if role == "boundary_layer":
        return (f"Not in the paper, which simulates no boundary layer: the quantity of "
                f"paper figs {both}.")
    return f"Beyond the paper, in the form of paper figs {both}."


def _figure_block(title: str, figures: list[str], role: str,
                  notes: dict | None = None) -> list[str]:
    """A run's figures, each with its caption (:func:`figure_caption`) and, from
    ``notes`` (figure -> text), what its numbers say about it."""
    lines = [f"**{title}**", ""]
    for f in figures:
        note = (notes or {}).get(f)
        lines += [f"![{Path(f).stem}]({f})", "",
                  f"*{figure_caption(role, f)}*" + (f" {note}" if note else ""), ""]
    return lines


def _torque_overlay_notes(entries: list[RunEntry], overlay_figures) -> dict:
    """Where the torque overlay is, which runs chatter (their band would hide the smooth
    torques) and where to see each trace."""
    chattering = [e.label for e in entries
                  if (whole(e.metrics)["hf_share_u"] or 0.0) > CHATTER_HF_SHARE_MAX]
    torque = [f for f in overlay_figures if Path(f).stem == f"{OVERLAY_PREFIX}torque"]
    zoom = [f for f in overlay_figures if Path(f).stem == f"{OVERLAY_PREFIX}torque_zoom"]
    if not (chattering and torque):
        return {}
    return {torque[0]: f"The torque of {', '.join(chattering)} chatters (power share above "
                       f"the cut-off > {CHATTER_HF_SHARE_MAX:g}): its band covers the "
                       "smooth torques' range, so it is drawn underneath them"
                       + (f"; the zoom `{zoom[0]}` below shows each trace apart." if zoom
                          else ".")}


def write_report(out_dir, entries: list[RunEntry], overlay_figures: list[str] = (),
                 extras: list[RunEntry] = (), extra_findings: dict | None = None,
                 title: str = "Paper reproduction", preamble: list[str] = (),
                 scenario_description: str | None = None, sensing: list[str] = ()) -> Path:
    """Write ``report.md`` and ``claims.json`` (the verdicts per AFSC run, for scripts)
    into ``out_dir``, each whole, then renamed.

    Parameters
    ----------
    out_dir : path
    entries : list of RunEntry
        The paper's controllers on the paper scenario; one of role "csmc" and at least one
        of role "afsc" or "afsc_tuned" for the claims.
    overlay_figures : list of str
        Overlay figures, relative to ``out_dir``.
    extras : list of RunEntry
        Runs beyond the paper (other scenarios), reported in their own table.
    extra_findings : dict, optional
        Label of an extra run -> list of computed finding lines.
    title : str
    preamble : list of str
        Lines placed under the title (generation details).
    scenario_description : str, optional
        The common scenario's description (default: the first run's).
    sensing : list of str
        The claims under realistic sensing, one line per claim (their own section after
        the claims table; none when empty).

    Returns
    -------
    Path
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    base = entries[0].scenario
    exp = base.get("experiment", {})
    lines = [f"# {title}", "", *preamble, ""]
    description = exp.get("description", "") if scenario_description is None \
        else scenario_description
    lines += ["## Scenario", "", " ".join(description.split()), ""]
    lines += [f"- stop time {fmt(exp.get('stop_time'))} s, communication step "
              f"{fmt(exp.get('step'))} s, scheme {exp.get('scheme')}, order "
              f"{' -> '.join(exp.get('order', []))}, recorded every "
              f"{fmt(exp.get('record_interval'))} s"]
    for ev in base.get("events", []):
        sets = ", ".join(f"{k} = {fmt(v)}" for k, v in ev["set"].items())
        lines.append(f"- event at t = {fmt(ev['time'])} s: {sets}")
    lines += ["", *parameter_lines(entries, "plant"), *parameter_lines(entries, "controller")]
    lines += ["## Controllers", ""]
    for e in entries:
        desc = e.scenario.get("experiment", {}).get("description", "").strip()
        lines += [f"- **{e.label}** (`{e.folder}/`): {desc}"]
    lines += ["", "## Metrics", ""]
    defs = entries[0].metrics.get("definitions", {})
    after = after_name(entries[0].metrics)
    lines += [f"Whole run unless marked *after* (window `{after}`, from the last event to "
              f"the end). Settling band |e| <= {fmt(defs.get('settling_band_rad'))} rad; "
              f"settling times are from the window's start and need at least "
              f"{fmt(defs.get('settling_min_dwell_s'))} s inside the band before the "
              f"window's end; `never` = not settled. Torque power cut-off "
              f"{fmt(defs.get('hf_cutoff_hz'))} Hz ({defs.get('hf_share_u', '')}). tv_u: "
              f"{defs.get('tv_u', '')}. u at limit: {defs.get('torque_limit_share', '')}. "
              f"Verdict: {VERDICT_RULE}.", ""]
    lines += metrics_table(entries) + [""]
    failed = [e for e in entries if e.status != "ok"]
    for e in failed:
        cause = e.error.strip().splitlines()[0] if e.error else ""
        lines += [f"- {e.label}: run {e.status}: {cause}"]
    csmc = next((e for e in entries if e.role == "csmc"), None)
    afsc_runs = [e for e in entries if e.role in ("afsc", "afsc_tuned")]
    lines += ["", "## The paper's claims", ""]
    if csmc is None or not afsc_runs:
        lines += ["No CSMC and AFSC runs to compare; claims not judged.", ""]
    else:
        lines += ["Each rule is applied to the metrics above, for each AFSC set against the "
                  "CSMC run; the numbers after the verdict are those the rule compares.", ""]
        for a in afsc_runs:
            judged = judge_claims(a, csmc)
            held = [v["key"] for v in judged if v["verdict"] == REPRODUCED]
            lines.append(f"- {a.label}: {len(held)} of {len(judged)} claims reproduced"
                         + (f" ({', '.join(held)})" if held else ""))
        lines.append("")
        lines += claims_table(csmc, afsc_runs) + [""]
        if sensing:
            lines += ["### Under realistic sensing", "", *sensing, ""]
    if extras:
        lines += ["## Beyond the paper", ""]
        lines += metrics_table(list(extras)) + [""]
        paper_definitions = entries[0].metrics.get("definitions", {})
        for e in extras:
            definitions = e.metrics.get("definitions", {})
            lines += [f"- {e.label}: {key}: {definitions[key]}"
                      for key in ("error", "settling_time")
                      if definitions.get(key) != paper_definitions.get(key)]
        lines.append("")
        for e in extras:
            desc = e.scenario.get("experiment", {}).get("description", "").strip()
            lines += [f"### {e.label}", "", desc, ""]
            if e.status != "ok" and e.error:
                lines += [f"Run {e.status} at t = {fmt(e.metrics.get('end_time'))} s: "
                          f"`{e.error.strip().splitlines()[0]}`", ""]
            for finding in (extra_findings or {}).get(e.label, []):
                lines.append(f"- {finding}")
            lines += [""] + _figure_block(e.label, e.figures, e.role)
    lines += ["## Figures", ""]
    if base.get("events"):
        lines += ["Dashed vertical lines mark the scenario's events, named in each figure's "
                  "legend: " + "; ".join(
                      f"t = {fmt(ev['time'])} s: "
                      + ", ".join(f"{k} = {fmt(v)}" for k, v in ev["set"].items())
                      for ev in base["events"]) + ".", ""]
    if overlay_figures:
        lines += _figure_block("All controllers on one axis", list(overlay_figures),
                               "overlay", _torque_overlay_notes(entries, overlay_figures))
    for e in entries:
        lines += _figure_block(e.label, e.figures, e.role)
    if csmc is not None:
        claims = {a.label: judge_claims(a, csmc) for a in afsc_runs}
        partial = out_dir / ".claims.json.partial"
        partial.write_text(json.dumps(claims, indent=1))
        partial.replace(out_dir / "claims.json")
    path = out_dir / "report.md"
    partial = out_dir / ".report.md.partial"
    partial.write_text("\n".join(lines) + "\n")
    partial.replace(path)
    return path
