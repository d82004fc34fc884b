"""Figures of a sweep: a metric against a varied parameter, one line per group.

Where several runs share a group and a parameter value (other parameters or seeds varied),
the line is their mean and the shaded band their min-max. Figures are drawn with
matplotlib's object API on the Agg canvas (no pyplot state, no display needed). The sweep
(:mod:`passive_arm.studies.sweep`) prepares the points; nothing here reads a sweep file.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

# A positive parameter spanning more than this ratio is drawn on a log axis.
LOG_AXIS_RATIO = 50.0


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
    legend_title : str, optional
    categories : list of str, optional
        The x values of a categorical parameter, in axis order.
    """
    figure = Figure(figsize=(6.4, 4.2), layout="constrained")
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
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.set_title(title, fontsize=10)
    if series:
        ax.legend(title=legend_title, fontsize=8)
    ax.grid(True, alpha=0.3)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.partial.png")
    figure.savefig(partial, dpi=110)
    partial.replace(path)
    return path

