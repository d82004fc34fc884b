"""The one progress line of every long job on stderr: a run's simulated time, a sweep's
runs."""

from __future__ import annotations

import math
import sys
import time

WIDTH = 30
# Redraw at most this often (s): drawing is cheap but terminals are not.
MIN_INTERVAL_S = 0.1
# Off a terminal (a log file) a line is written at every this-many-th of the total.
LOG_LINES = 20


class ProgressLine:
    """How far a job is: a bar, ``done/total`` in its unit, elapsed time, ETA and a note.

    On a terminal the line is redrawn in place (at most every :data:`MIN_INTERVAL_S`, and
    at the end, which ends the line); elsewhere a new line is written at every
    :data:`LOG_LINES`-th of the total, so a log holds about that many. Time counts from
    :meth:`start`, else from the first update (set-up time is not in the ETA).

    Parameters
    ----------
    label : str
        What progresses (a scenario's name, ``sweep <name>``).
    total : float
        ``done`` at 100 %.
    unit : str
        Of ``done`` and ``total`` (``s``, ``runs``).
    stream : file, optional
        Default ``sys.stderr``.
    enabled : bool
        False draws nothing (``--quiet``).
    """

    def __init__(self, label: str, total: float, unit: str = "", stream=None,
                 enabled: bool = True):
        self.label, self.total, self.unit, self.enabled = label, total, unit, enabled
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.started = None
        self.last_draw = -math.inf
        self.logged = 0  # LOG_LINES-ths of the total written off a terminal
        self.drawn = 0  # length of the line drawn on a terminal
        self.open = False

    def start(self) -> None:
        """Count the elapsed time (and the ETA) from now."""
        self.started = time.perf_counter()

    @property
    def elapsed_s(self) -> float:
        """Seconds since :meth:`start` or the first update (0 before either)."""
        return 0.0 if self.started is None else time.perf_counter() - self.started

    def update(self, done: float, note: str = "") -> None:
        """Show ``done`` of the total, and ``note`` after it (a failure count, a rate)."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.started is None:
            self.started = now
        fraction = min(1.0, done / self.total) if self.total > 0 else 1.0
        finished = fraction >= 1.0
        if self.tty:
            if now - self.last_draw < MIN_INTERVAL_S and not finished:
                return
        elif int(fraction * LOG_LINES) <= self.logged:
            return
        self.last_draw = now
        elapsed = now - self.started
        eta = elapsed * (1.0 - fraction) / fraction if fraction > 0 else math.nan
        filled = int(WIDTH * fraction)
        unit = f" {self.unit}" if self.unit else ""
        text = (f"{self.label} [{'#' * filled}{'.' * (WIDTH - filled)}] "
                f"{100 * fraction:5.1f}%  {done:g}/{self.total:g}{unit}{note}, "
                f"{_duration(elapsed)} elapsed, ETA {_duration(eta)}")
        if self.tty:
            # Padded to blank the end of a longer line drawn before.
            self.stream.write(f"\r{text:<{self.drawn}}")
            self.drawn = max(self.drawn, len(text))
            self.open = not finished
            if finished:
                self.stream.write("\n")
        else:
            self.stream.write(f"{text}\n")
            self.logged = int(fraction * LOG_LINES)
        self.stream.flush()

    def finish(self) -> None:
        """End a line left open on a terminal by an interruption (or by a job ending short
        of its total)."""
        if self.open:
            self.stream.write("\n")
            self.stream.flush()
            self.open = False


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "--"
    if seconds < 60.0:
        return f"{seconds:.1f} s"
    return time.strftime("%H:%M:%S", time.gmtime(seconds))
