"""A one-line progress bar on stderr for long runs (only drawn on a terminal)."""

from __future__ import annotations

import sys
import time

WIDTH = 30
# Redraw at most this often (s): drawing is cheap but terminals are not.
MIN_INTERVAL_S = 0.1


class ProgressBar:
    """Progress of a simulation in simulated seconds, with wall time and an ETA.

    Call the bar as ``bar(t, stop_time)``; :meth:`close` ends the line.

    Parameters
    ----------
    stop_time : float
        Simulated seconds at 100 %.
    stream : file, optional
        Default ``sys.stderr``; nothing is drawn unless it is a terminal (or ``force``).
    label : str
    force : bool
        Draw even when the stream is not a terminal.
    """

    def __init__(self, stop_time: float, stream=None, label: str = "simulating",
                 force: bool = False):
        self.stop_time = stop_time
        self.stream = sys.stderr if stream is None else stream
        self.label = label
        self.enabled = force or bool(getattr(self.stream, "isatty", lambda: False)())
        self.started = None  # set by the first update, so set-up time is not in the ETA
        self.last_draw = -MIN_INTERVAL_S
        self.drawn = False

    def __call__(self, t: float, stop_time: float | None = None) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.started is None:
            self.started = now
        total = stop_time or self.stop_time
        if now - self.last_draw < MIN_INTERVAL_S and t < total:
            return
        self.last_draw = now
        fraction = min(1.0, t / total) if total > 0 else 1.0
        elapsed = now - self.started
        eta = elapsed * (1 - fraction) / fraction if fraction > 0 else float("nan")
        filled = int(WIDTH * fraction)
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (WIDTH - filled)}] "
                          f"{100 * fraction:5.1f}%  t = {t:.3f}/{total:g} s  "
                          f"{elapsed:.1f} s elapsed, ETA {eta:.1f} s ")
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        """End the bar's line (if one was drawn)."""
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()
            self.drawn = False
