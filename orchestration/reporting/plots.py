"""Figures of runs in the paper's form, and overlays of several controllers.

For one run (:func:`write_figures`): tracking of the controlled joint (paper figs 5, 9),
input torque (6, 11), sliding surface (7, 12), tracking error (8, 13), the fuzzy output
centres θ (10, AFSC only) and the internal joint 1 (and joint 2), which the paper never
shows; which paper figure each one stands for is the report's caption
(:data:`passive_arm.reporting.report.PAPER_FIGURES`). For several runs
(:func:`write_overlays`): the same quantities, one line per controller on one axis, plus a
short zoom of the torque where chattering is visible.

Matplotlib's object API with the Agg canvas: no pyplot state, no display needed. Every
file is written whole, then renamed. Events are dashed vertical lines, named in the legend
with what they set. Under the point-to-point supervisor every figure names the joint
controlled in each stretch of the run (:func:`~passive_arm.reporting.metrics.controlled_segments`),
and the error is drawn in that joint's colour. Runs keep one colour in every figure drawn
with one :func:`run_colours` map.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from passive_arm.controller.fuzzy import SET_LABELS
from passive_arm.engine.fmi import variable_metadata
from passive_arm.reporting.metrics import (controlled_joint, controlled_segments,
                                           is_point_to_point, total_variation)
from passive_arm.reporting.report import OVERLAY_PREFIX

FIGSIZE_IN = (8.0, 3.6)
DPI = 110
TORQUE_ZOOM_S = 0.5
TITLE_FONTSIZE = 10
CHARACTER_WIDTH_EM = 0.6
"""Mean width of a title character (DejaVu Sans), in font sizes: how many fit a line."""
PALETTE = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
           "tab:pink", "tab:gray", "tab:olive", "tab:cyan")
JOINT_COLOURS = {1: PALETTE[0], 2: PALETTE[1], 3: PALETTE[2]}
"""Colour of each joint's angle, and of the error while that joint is controlled."""
UNKNOWN_JOINT_COLOUR = "0.3"
SEGMENT_LABEL_ROOM = 0.12
"""Share of the y range added above the data for the names of the joints controlled."""

THETA_SIGNALS = tuple(f"controller.theta_{i}" for i in range(1, 6))
LOG_FLOOR = 1e-8
ENVELOPE_BINS = 2000
"""A line of more samples is drawn as the minimum and maximum of this many bins: about two
points per pixel column of a figure, so it looks the same and renders many times faster."""


def envelope(t, y, bins: int = ENVELOPE_BINS):
    """The samples of ``(t, y)`` a figure needs: in each of about ``bins`` equal runs of
    samples, the smallest and largest value, in the order they occur (every sample when
    there are fewer than ``2 bins``)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    if t.size <= 2 * bins:
        return t, y
    width = t.size // bins
    runs = y[:bins * width].reshape(bins, width)
    start = np.arange(bins) * width
    low, high = start + runs.argmin(axis=1), start + runs.argmax(axis=1)
    keep = np.column_stack([np.minimum(low, high), np.maximum(low, high)]).ravel()
    keep = np.concatenate([keep, np.arange(bins * width, t.size)])
    return t[keep], y[keep]


def _get(result, name, default=None):
    if isinstance(result, dict):
        return result.get(name, default)
    return getattr(result, name, default)


def run_colours(keys) -> dict:
    """One colour per run, in the order of ``keys`` (cycling after ten).

    Build the map once from every run of a study, failed ones included, and draw every
    figure and panel with it: a run then keeps its colour wherever it appears, whichever
    other runs a panel leaves out.
    """
    return {key: PALETTE[i % len(PALETTE)] for i, key in enumerate(dict.fromkeys(keys))}


def wrap_title(title: str, width_in: float, fontsize: float = TITLE_FONTSIZE) -> str:
    """``title`` broken into lines that fit a figure ``width_in`` inches wide (a long
    title would otherwise be cut at the figure's edge); a hyphenated word
    ("end-effector") stays on one line."""
    return textwrap.fill(title, int(width_in * 72.0 / (CHARACTER_WIDTH_EM * fontsize)),
                         break_on_hyphens=False)


def event_labels(result) -> list[tuple[float, str]]:
    """``(time, text)`` of each event time of the run's scenario: what it sets, with the
    unit from the FMU's model description (e.g. "t = 12 s: plant.payload_mass = 1.85
    kg")."""
    scenario = _get(result, "scenario") or {}
    files = {name: fmu["file"] for name, fmu in (_get(result, "fmus") or {}).items()}
    sets: dict[float, list[str]] = {}
    for event in scenario.get("events", []):
        for name, value in event["set"].items():
            unit = variable_metadata(files, name)[0]
            sets.setdefault(float(event["time"]), []).append(
                f"{name} = {value}" + (f" {unit}" if unit not in ("", "1") else ""))
    return [(t, f"t = {t:g} s: " + ", ".join(texts)) for t, texts in sorted(sets.items())]


def error_name(scenario) -> str:
    """What the recorded tracking error ``controller.e`` is, for titles."""
    if is_point_to_point(scenario):
        return "e = q_j - q_ref of the joint j being positioned"
    return f"e = q{controlled_joint(scenario)} - q_ref"


def save_figure(fig: Figure, path: Path) -> Path:
    """Render a figure to PNG, written whole (temporary name, then renamed)."""
    FigureCanvasAgg(fig)
    partial = path.with_name(f".{path.name}.partial")
    fig.savefig(partial, format="png", dpi=DPI)
    partial.replace(path)
    return path


def _new_axes(title, ylabel):
    fig = Figure(figsize=FIGSIZE_IN, layout="constrained")
    ax = fig.add_subplot()
    ax.set_title(wrap_title(title, FIGSIZE_IN[0]), fontsize=TITLE_FONTSIZE)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return fig, ax


def mark_events(ax, events, named: bool = True):
    """Dashed vertical lines at the ``(time, text)`` of :func:`event_labels`, named in the
    legend (``named``; of several panels, one names them)."""
    for t, text in events:
        ax.axvline(t, color="0.4", linestyle="--", linewidth=0.8,
                   label=text if named else None)


def layer_by_variation(lines) -> None:
    """Put the most varying of ``(total variation, line)`` underneath: the band of a
    chattering torque would otherwise cover the smooth traces (the legend keeps the order
    the lines were drawn in)."""
    for rank, (_variation, line) in enumerate(sorted(lines, key=lambda v: -v[0])):
        line.set_zorder(2.0 + 0.01 * rank)


def _mark_segments(ax, segments):
    """Name the joint controlled in each stretch, at the top of the axes, and mark where
    the point-to-point supervisor switches joint."""
    if segments:
        # Room above the data for the names.
        low, high = ax.get_ylim()
        ax.set_ylim(low, high + SEGMENT_LABEL_ROOM * (high - low))
    top = ax.get_xaxis_transform()  # x in data, y in axes coordinates
    for k, (start, end, joint) in enumerate(segments):
        if k:
            ax.axvline(start, color="0.6", linestyle=":", linewidth=0.8)
        ax.text(0.5 * (start + end), 0.97,
                f"joint {joint} controlled" if joint else "joint not recorded",
                transform=top, ha="center", va="top", fontsize=7,
                color=JOINT_COLOURS.get(joint, UNKNOWN_JOINT_COLOUR))


def _plot_by_segment(ax, t, y, segments, label, **style):
    """``y`` drawn in the colour of the joint controlled in each stretch; ``label(joint)``
    names a joint's first stretch in the legend."""
    named = set()
    for k, (start, end, joint) in enumerate(segments):
        # Half-open stretches, the last closed: the sample of a switch is the new joint's.
        mask = (t >= start) & ((t <= end) if k == len(segments) - 1 else (t < end))
        ax.plot(*envelope(t[mask], y[mask]), color=JOINT_COLOURS.get(joint, UNKNOWN_JOINT_COLOUR),
                label=None if joint in named else label(joint), **style)
        named.add(joint)


def _title_suffix(result):
    status = _get(result, "status", "ok")
    return "" if status == "ok" else f" [run {status} at t = {_get(result, 'time')[-1]:.3g} s]"


def _has(signals, *names):
    return all(n in signals for n in names)


def _is_adaptive(signals):
    if not _has(signals, *THETA_SIGNALS):
        return False
    return any(np.any(np.asarray(signals[n]) != 0.0) for n in THETA_SIGNALS)


def write_figures(result, out_dir, label: str | None = None) -> list[Path]:
    """Write one run's figures as PNG into ``out_dir``.

    Parameters
    ----------
    result : RunResult or mapping
        ``time``, ``signals`` and optionally ``status``, ``scenario``.
    out_dir : path
        Folder to write into (created).
    label : str, optional
        Controller name for the titles (default: the scenario's experiment name).

    Returns
    -------
    list of Path
        The files written; figures whose signals were not recorded are skipped.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    scenario = _get(result, "scenario")
    if label is None:
        label = ((scenario or {}).get("experiment", {}).get("name", "run")
                 if isinstance(scenario, dict) else "run")
    t = np.asarray(_get(result, "time"), dtype=float)
    sig = _get(result, "signals")
    joint = controlled_joint(scenario)
    events = event_labels(result)
    point_to_point = is_point_to_point(scenario)
    segments = controlled_segments(t, sig, scenario) if point_to_point else []
    suffix = _title_suffix(result)
    written = []

    def single(fname, title, ylabel, curves, drawstyle="default", by_segment=None):
        """``curves``: (signal, legend, style); ``by_segment``: a signal drawn in the
        colour of the joint controlled, ``(signal, legend of a joint)``."""
        fig, ax = _new_axes(f"{title}, {label}{suffix}", ylabel)
        for name, legend, style in curves:
            ax.plot(*envelope(t, sig[name]), style, linewidth=0.8, label=legend,
                    drawstyle=drawstyle)
        if by_segment is not None:
            name, legend = by_segment
            _plot_by_segment(ax, t, np.asarray(sig[name], float), segments, legend,
                             linewidth=0.8, drawstyle=drawstyle)
        mark_events(ax, events)
        _mark_segments(ax, segments)
        if len(ax.get_legend_handles_labels()[1]) > 1 or events:
            ax.legend(fontsize=8, loc="best")
        written.append(save_figure(fig, out_dir / fname))

    q_name = f"plant.q{joint}"
    params = ((scenario or {}).get("components", {}).get("controller", {})
              .get("parameters", {})) if isinstance(scenario, dict) else {}
    if point_to_point and _has(sig, "plant.q1", "plant.q2", "plant.q3"):
        fig, ax = _new_axes(f"Joints, their targets (dotted) and the reference of the "
                            f"joint being positioned (dashed), {label}{suffix}",
                            "angle (rad)")
        for i in (1, 2, 3):
            ax.plot(*envelope(t, sig[f"plant.q{i}"]), linewidth=0.9, label=f"q{i}",
                    color=JOINT_COLOURS[i])
            ax.axhline(float(params.get(f"target_q{i}", 0.0)), color=JOINT_COLOURS[i],
                       linestyle=":", linewidth=0.9)
        if "controller.q_ref" in sig:
            _plot_by_segment(ax, t, np.asarray(sig["controller.q_ref"], float), segments,
                             lambda j: f"q_ref of q{j}", linestyle="--", linewidth=0.7)
        _mark_segments(ax, segments)
        ax.legend(fontsize=8, loc="best")
        written.append(save_figure(fig, out_dir / "tracking.png"))
    elif _has(sig, q_name, "controller.q_ref"):
        single("tracking.png", f"Tracking of joint {joint}", "angle (rad)",
               [(q_name, f"q{joint}", "-"), ("controller.q_ref", "q_ref", "--")])
    if _has(sig, "controller.tau1_cmd"):
        single("torque.png", "Input torque", "τ1 (N·m)",
               [("controller.tau1_cmd", "tau1_cmd", "-")], drawstyle="steps-post")
    if _has(sig, "controller.S"):
        single("sliding_surface.png", "Sliding surface S = ė + λe", "S (rad/s)",
               [("controller.S", "S", "-")])
    if _has(sig, "controller.e"):
        if point_to_point:
            single("tracking_error.png", f"Tracking error {error_name(scenario)}",
                   "e (rad)", [], by_segment=("controller.e", lambda j: f"e = q{j} - q_ref"))
        else:
            single("tracking_error.png", f"Tracking error {error_name(scenario)}",
                   "e (rad)", [("controller.e", "e", "-")])
    if _is_adaptive(sig):
        single("theta.png", "Fuzzy output centres θ (update of eq. 4.15.2)", "θ (rad/s²)",
               [(n, SET_LABELS[i], "-") for i, n in enumerate(THETA_SIGNALS)])
    brakes = [n for n in ("controller.brake2_cmd", "controller.brake3_cmd") if n in sig]
    if brakes and any(np.ptp(np.asarray(sig[n], float)) > 0 for n in brakes):
        single("brakes.png", "Brake commands (1 engaged, 0 released)", "command (-)",
               [(n, n.split(".")[1], "-") for n in brakes], drawstyle="steps-post")
    internal = [(f"plant.q{i}", f"q{i}", "-") for i in (1, 2, 3)
                if i != joint and f"plant.q{i}" in sig]
    if internal and not point_to_point:
        single("internal_joints.png", "Joints not tracked (joint 1: internal dynamics)",
               "angle (rad)", internal)
    return written


def write_overlays(results: dict, out_dir, prefix: str = OVERLAY_PREFIX) -> list[Path]:
    """Overlay several runs, one line per run, one figure per quantity.

    Parameters
    ----------
    results : dict
        Label -> RunResult (or mapping), in the order of the legend.
    out_dir : path
        Folder to write into (created).
    prefix : str
        File name prefix.

    Returns
    -------
    list of Path
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if not results:
        return []
    first = next(iter(results.values()))
    scenario = _get(first, "scenario")
    joint = controlled_joint(scenario)
    events = event_labels(first)
    colours = run_colours(results)
    written = []

    def overlay(fname, title, ylabel, name, window=None, reference=None, log_abs=False,
                drawstyle="default"):
        fig, ax = _new_axes(title, ylabel)
        lines = []
        if log_abs:
            ax.set_yscale("log")
        if reference is not None:
            t, sig = _get(first, "time"), _get(first, "signals")
            if reference in sig:
                ax.plot(*envelope(t, sig[reference]), "k--", linewidth=0.8, label="q_ref")
        for label, res in results.items():
            t = np.asarray(_get(res, "time"), float)
            sig = _get(res, "signals")
            if name not in sig:
                continue
            y = np.asarray(sig[name], float)
            if log_abs:
                # The floor keeps exact zeros (e at t = 0 of a perfect start) drawable.
                y = np.maximum(np.abs(y), LOG_FLOOR)
            if window is not None:
                mask = (t >= window[0]) & (t <= window[1])
                t, y = t[mask], y[mask]
            status = _get(res, "status", "ok")
            line, = ax.plot(*envelope(t, y), linewidth=0.8, alpha=0.85,
                            drawstyle=drawstyle, color=colours[label],
                            label=label if status == "ok" else f"{label} ({status})")
            lines.append((total_variation(y), line))
        if not lines:
            return
        layer_by_variation(lines)
        if window is None:
            mark_events(ax, events)
        ax.legend(fontsize=8, loc="best")
        written.append(save_figure(fig, out_dir / f"{prefix}{fname}"))

    overlay("tracking.png", f"Tracking of joint {joint}", "angle (rad)", f"plant.q{joint}",
            reference="controller.q_ref")
    overlay("tracking_error.png", f"Tracking error {error_name(scenario)}", "e (rad)",
            "controller.e")
    overlay("abs_error_log.png", f"|e|, {error_name(scenario)}, log scale", "|e| (rad)",
            "controller.e", log_abs=True)
    overlay("torque.png", f"Input torque (the most varying trace is drawn underneath; "
            f"the {TORQUE_ZOOM_S:g} s zoom shows each)", "τ1 (N·m)", "controller.tau1_cmd",
            drawstyle="steps-post")
    if events:
        zoom = (events[0][0] + 1.0, events[0][0] + 1.0 + TORQUE_ZOOM_S)
    else:
        t_end = float(_get(first, "time")[-1])
        zoom = (max(0.0, t_end - TORQUE_ZOOM_S), t_end)
    overlay("torque_zoom.png", f"Input torque, {TORQUE_ZOOM_S:g} s zoom from "
            f"t = {zoom[0]:g} s", "τ1 (N·m)", "controller.tau1_cmd", window=zoom,
            drawstyle="steps-post")
    overlay("sliding_surface.png", "Sliding surface S", "S (rad/s)", "controller.S")
    overlay("joint1.png", "Joint 1 (internal dynamics, never shown in the paper)",
            "q1 (rad)", "plant.q1")
    return written
