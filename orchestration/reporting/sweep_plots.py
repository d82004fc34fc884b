"""Figures of a sweep: a metric against a varied parameter, one line per group.

Where several runs share a group and a parameter value (other parameters or seeds varied),
the line is their mean and the shaded band their min-max. Figures are drawn with
matplotlib's object API on the Agg canvas (no pyplot state, no display needed). The sweep
(:mod:`passive_arm.studies.sweep`) prepares the points; nothing here reads a sweep file.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from passive_arm.reporting.plots import wrap_title

# A positive parameter spanning more than this ratio is drawn on a log axis.
LOG_AXIS_RATIO = 50.0
FIGSIZE_IN = (6.4, 4.2)
TITLE_FONTSIZE = 10
LABEL_FONTSIZE = 10
LEGEND_FONTSIZE = 8


def plot_metric(series: dict, path: Path, title: str, x_label: str, y_label: str,
                legend_title: str | None = None, categories: list[str] | None = None
                ) -> Path:
    """One figure, saved as PNG.

    Parameters
    ----------
    series : dict
        Line name -> list of ``(x, y)`` points, drawn in the order given; ``x`` a number,
        or one of ``categories``.
    path : Path
    title, x_label, y_label : str
        Wrapped onto several lines when long.
    legend_title : str, optional
    categories : list of str, optional
        The x values of a categorical parameter, in axis order.
    """
    figure = Figure(figsize=FIGSIZE_IN, layout="constrained")
    ax = figure.add_subplot()
    xs_all = []
    for name, points in series.items():
        by_x: dict[float, list[float]] = {}
        for x, y in points:
            position = float(categories.index(x)) if categories is not None else float(x)
            by_x.setdefault(position, []).append(y)
        xs = sorted(by_x)
        xs_all += xs
        means = [sum(by_x[x]) / len(by_x[x]) for x in xs]
        (drawn,) = ax.plot(xs, means, marker="o", markersize=4, label=name)
        if any(len(v) > 1 for v in by_x.values()):
            ax.fill_between(xs, [min(by_x[x]) for x in xs], [max(by_x[x]) for x in xs],
                            color=drawn.get_color(), alpha=0.2, linewidth=0)
    if categories is not None:
        ax.set_xticks(range(len(categories)), categories)
    elif xs_all and min(xs_all) > 0 and max(xs_all) / min(xs_all) > LOG_AXIS_RATIO:
        ax.set_xscale("log")
    # Wrapped to the axes they run along (the y label along the height), never cut.
    width, height = FIGSIZE_IN
    ax.set_xlabel(wrap_title(x_label, width, LABEL_FONTSIZE), fontsize=LABEL_FONTSIZE)
    ax.set_ylabel(wrap_title(y_label, height, LABEL_FONTSIZE), fontsize=LABEL_FONTSIZE)
    ax.set_title(wrap_title(title, width, TITLE_FONTSIZE), fontsize=TITLE_FONTSIZE)
    if series:
        ax.legend(title=legend_title and wrap_title(legend_title, width / 2, LEGEND_FONTSIZE),
                  fontsize=LEGEND_FONTSIZE, title_fontsize=LEGEND_FONTSIZE)
    ax.grid(True, alpha=0.3)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.partial.png")
    figure.savefig(partial, dpi=110)
    partial.replace(path)
    return path


