"""A process that draws the figures of runs beside the co-simulation.

Drawing a run's figures takes matplotlib's import (about 0.3 s) and about 0.1 s a figure,
all of it CPU-bound Python. A :class:`FigureWorker` is a separate interpreter that imports
matplotlib as soon as it starts, while the co-simulation runs on the other core, and then
draws each run's figures while the caller writes its ``results.csv`` and metrics. The
worker is a fresh interpreter (``forkserver``, or ``spawn`` where that is not available),
never a fork of a process holding FMU libraries. It ignores Ctrl-C: the caller handles the
interruption and shuts the worker down.
"""

from __future__ import annotations

import multiprocessing
import signal
from concurrent.futures import Future, ProcessPoolExecutor


def _start() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    import passive_arm.reporting.plots  # noqa: F401 - matplotlib, before the first job


def _ready() -> bool:
    return True


def _draw(function_name: str, *args, **kwargs):
    from passive_arm.reporting import animation, plots

    function = {"figures": plots.write_figures, "overlays": plots.write_overlays,
                "animation": animation.write_animation}
    return function[function_name](*args, **kwargs)


class FigureWorker:
    """Worker processes drawing figures (a context manager; :meth:`close` ends them).

    Parameters
    ----------
    processes : int
        One for a single run (the co-simulation has the other core); a study whose
        figures outnumber its runs' time takes one per core.
    """

    def __init__(self, processes: int = 1):
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("forkserver" if "forkserver" in methods
                                              else "spawn")
        self._pool = ProcessPoolExecutor(processes, mp_context=context, initializer=_start)
        # Start the processes (and their imports) now, not at the first figure.
        for _ in range(processes):
            self._pool.submit(_ready)

    def figures(self, result, folder, label=None) -> Future:
        """:func:`passive_arm.reporting.plots.write_figures` in the worker."""
        return self._pool.submit(_draw, "figures", result, folder, label=label)

    def overlays(self, results, folder) -> Future:
        """:func:`passive_arm.reporting.plots.write_overlays` in the worker."""
        return self._pool.submit(_draw, "overlays", results, folder)

    def animation(self, result, path, label="") -> Future:
        """:func:`passive_arm.reporting.animation.write_animation` in the worker."""
        return self._pool.submit(_draw, "animation", result, path, label=label)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
