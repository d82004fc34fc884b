"""Figures of a sweep: each metric against each varied parameter, one line per group.

Where several runs share a group and a parameter value (other parameters or seeds varied),
the line is their mean and the shaded band their min-max. Figures are drawn with
matplotlib's object API on the Agg canvas (no pyplot state, no display needed).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from matplotlib.figure import Figure

from passive_arm.studies.sweep import Sweep, group_order, parse_number, group_values

# A positive parameter spanning more than this ratio is drawn on a log axis.
LOG_AXIS_RATIO = 50.0


def _file_stem(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "_", name).strip("_")


def plotted_parameters(sweep: Sweep) -> list[str]:
    """Parameters figures are drawn against: every varied one but the group, the
    repetition seed and the [list] parameters after the first (they move in lockstep with
    it); the group itself when nothing else varies."""
    lockstep = list(sweep.zipped)[1:]
    names = [p for p in sweep.parameters
             if p not in (sweep.group, sweep.repetition_parameter, *lockstep)]
    return names or ([sweep.group] if sweep.group else [])


def _axis(sweep: Sweep, parameter: str, rows: list[dict]):
    """x positions for a parameter's CSV texts, and tick labels when it is categorical."""
    texts = [row[parameter] for row in rows]
    if all(math.isfinite(parse_number(t)) for t in texts):
        return {t: parse_number(t) for t in texts}, None
    order = group_values(sweep, parameter)
    labels = order + sorted(set(texts) - set(order))
    return {t: float(labels.index(t)) for t in texts}, labels


def plot_metric(sweep: Sweep, rows: list[dict], metric: str, parameter: str,
                path: Path) -> Path:
    """One figure: ``metric`` against ``parameter``, a line per group; saved as PNG."""
    figure = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = figure.add_subplot()
    ok = [row for row in rows if row["status"] == "ok" and math.isfinite(parse_number(row[metric]))]
    positions, labels = _axis(sweep, parameter, ok)
    groups: dict[str, list[dict]] = {}
    for row in ok:
        groups.setdefault(row["group"], []).append(row)
    for name in group_order(sweep, groups):
        by_x: dict[float, list[float]] = {}
        for row in groups[name]:
            by_x.setdefault(positions[row[parameter]], []).append(parse_number(row[metric]))
        xs = sorted(by_x)
        means = [sum(by_x[x]) / len(by_x[x]) for x in xs]
        (drawn,) = ax.plot(xs, means, marker="o", markersize=4, label=name)
        if any(len(v) > 1 for v in by_x.values()):
            ax.fill_between(xs, [min(by_x[x]) for x in xs], [max(by_x[x]) for x in xs],
                            color=drawn.get_color(), alpha=0.2, linewidth=0)
    if labels is not None:
        ax.set_xticks(range(len(labels)), labels)
    elif positions and min(positions.values()) > 0 and (
            max(positions.values()) / min(positions.values()) > LOG_AXIS_RATIO):
        ax.set_xscale("log")
    ax.set_xlabel(parameter)
    ax.set_ylabel(metric)
    failed = sum(row["status"] != "ok" for row in rows)
    ax.set_title(f"{sweep.name}: {metric} vs {parameter}"
                 + (f" ({failed} failed runs not shown)" if failed else ""), fontsize=10)
    if groups:
        ax.legend(title=sweep.group, fontsize=8)
    ax.grid(True, alpha=0.3)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.partial.png")
    figure.savefig(partial, dpi=110)
    partial.replace(path)
    return path


def plot_sweep(sweep: Sweep, rows: list[dict], out_dir: Path) -> list[Path]:
    """Every metric against every plotted parameter, into ``out_dir``; the PNG paths."""
    out_dir = Path(out_dir)
    return [plot_metric(sweep, rows, metric, parameter,
                        out_dir / f"{_file_stem(metric)}__vs__{_file_stem(parameter)}.png")
            for metric in sweep.metrics for parameter in plotted_parameters(sweep)]
