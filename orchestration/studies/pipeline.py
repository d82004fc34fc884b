"""The one pipeline from a scenario to a run folder: scenario -> system -> FMUs -> results
-> metrics and figures.

:func:`run_to_folder` loads the scenario (a file, a shipped name, or a loaded
:class:`~passive_arm.engine.scenario.Scenario`) with its overrides, runs it through the
master and writes the run folder: ``results.csv`` and ``run.json``
(:mod:`passive_arm.engine.results`), ``metrics.json``
(:func:`passive_arm.reporting.metrics.write_metrics`) and the figures
(:mod:`passive_arm.reporting.plots`, optionally the animation). ``passive-arm run``, the
paper and actuator studies and every sweep run use it.

The folder is written as one set: everything goes into a new folder beside it, which then
takes the place of the previous run's folder, so a reused output folder never mixes the
files of two runs (a failed rerun leaves no stale ``metrics.json`` or figure of the run
before it). A folder that exists and is not a run folder (no ``run.json``) is never
replaced; that is an error.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from passive_arm.engine.results import RUN_FILE, RunResult, write_run
from passive_arm.engine.scenario import Scenario, load_scenario

RESULTS = "results"
METRICS = "metrics"
FIGURES = "figures"
ANIMATION = "animation"
ALL_OUTPUTS = (RESULTS, METRICS, FIGURES)
"""What a run folder holds besides ``run.json`` (always written)."""


@dataclass
class RunFolder:
    """A run and the folder it was written to.

    Attributes
    ----------
    scenario : Scenario
        The resolved scenario that ran.
    result : RunResult
    folder : Path
    metrics : dict or None
        ``metrics.json``'s content; None when not asked for or not computable.
    metrics_error : str or None
        Why the metrics could not be computed (e.g. a system without the controller's
        signals).
    figures : list of Path
        Figures (and animation) written.
    """

    scenario: Scenario
    result: RunResult
    folder: Path
    metrics: dict | None = None
    metrics_error: str | None = None
    figures: list = field(default_factory=list)
    _pending: tuple | None = None

    @property
    def ok(self) -> bool:
        return self.result.ok

    def complete(self) -> "RunFolder":
        """Wait for the figures still being drawn and put the folder in place (a folder
        written with ``defer``); returns self."""
        if self._pending is None:
            return self
        drawing, staging = self._pending
        try:
            for figures in drawing:
                figures = figures.result() if hasattr(figures, "result") else figures
                self.figures += figures if isinstance(figures, list) else [figures]
            _swap_in(staging, self.folder)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
        finally:
            self._pending = None
        self.figures = [self.folder / Path(p).relative_to(staging) for p in self.figures]
        return self


def _check_replaceable(folder: Path) -> None:
    if folder.exists() and not (folder.is_dir() and ((folder / RUN_FILE).is_file()
                                                     or not any(folder.iterdir()))):
        raise ValueError(f"output folder {folder} exists and is not a run folder (no "
                         f"{RUN_FILE}); choose another --out, it is not replaced")


def _swap_in(staging: Path, folder: Path) -> None:
    """Put ``staging`` in the place of ``folder`` (replacing a previous run's folder)."""
    if folder.exists():
        retired = Path(tempfile.mkdtemp(prefix=f".{folder.name}.old-", dir=folder.parent))
        folder.rename(retired / folder.name)
        staging.rename(folder)
        shutil.rmtree(retired, ignore_errors=True)
    else:
        staging.rename(folder)


def write_outputs(result: RunResult, folder: Path, outputs=ALL_OUTPUTS,
                  label: str | None = None, figure_worker=None,
                  defer: bool = False) -> RunFolder:
    """Write a finished run's folder (as one set, see the module docstring).

    The figures are drawn by ``figure_worker`` (a
    :class:`~passive_arm.reporting.figure_worker.FigureWorker`) while the rest is written,
    or here when there is none. With ``defer`` the folder is put in place by
    :meth:`RunFolder.complete`, so the caller can run the next co-simulation meanwhile.
    """
    from passive_arm.reporting.metrics import compute_metrics, write_metrics

    folder = Path(folder)
    _check_replaceable(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    written = RunFolder(Scenario.from_dict(result.scenario), result, folder)
    staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.new-", dir=folder.parent))
    try:
        written._pending = (_draw(result, staging, outputs, label, figure_worker), staging)
        write_run(result, staging, results=RESULTS in outputs)
        if METRICS in outputs:
            try:
                written.metrics = compute_metrics(result, result.scenario)
            except ValueError as exc:  # e.g. a system without the controller's signals
                written.metrics_error = str(exc)
            else:
                write_metrics(written.metrics, staging)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return written if defer else written.complete()


def _draw(result, staging, outputs, label, worker) -> list:
    """Start (with a worker) or draw the figures; futures or lists of paths."""
    if len(result.time) <= 1:
        return []
    jobs = []
    if FIGURES in outputs:
        if worker is not None:
            jobs.append(worker.figures(result, staging, label=label))
        else:
            from passive_arm.reporting.plots import write_figures

            jobs.append(write_figures(result, staging, label=label))
    if ANIMATION in outputs:
        path = staging / "arm.gif"
        if worker is not None:
            jobs.append(worker.animation(result, path, label=label or ""))
        else:
            from passive_arm.reporting.animation import write_animation

            jobs.append(write_animation(result, path, label=label or ""))
    return jobs


def run_to_folder(scenario, out_dir, fmu_dir, overrides=(), outputs=ALL_OUTPUTS,
                  label: str | None = None, progress=False, build: bool = True,
                  figure_worker=None, defer: bool = False) -> RunFolder:
    """Run one scenario and write its run folder.

    Parameters
    ----------
    scenario : Scenario, str or Path
        A loaded scenario, or a scenario file / shipped name for
        :func:`~passive_arm.engine.scenario.load_scenario`.
    out_dir : path
        The run folder (replaced if it holds a previous run).
    fmu_dir : path
        FMU build folder (stale FMUs of this repository are rebuilt there with ``build``).
    overrides : sequence of str
        ``key=value`` overrides, applied when ``scenario`` is loaded here.
    outputs : collection of str
        What to write besides ``run.json``: any of :data:`RESULTS`, :data:`METRICS`,
        :data:`FIGURES`, :data:`ANIMATION`.
    label : str, optional
        Name of the run in figure titles.
    progress : bool or callable
        As for :func:`passive_arm.engine.master.run`.
    build : bool
        Build stale FMUs first.
    figure_worker : FigureWorker, optional
        Draws the figures (a study running many runs passes one); without it, a run that
        writes figures starts its own for the duration of the call.
    defer : bool
        With a ``figure_worker``: return while the figures are being drawn; the folder is
        put in place by :meth:`RunFolder.complete`.

    Returns
    -------
    RunFolder
        A failed run (an FMU error) is a RunFolder whose result says "failed"; its partial
        results are written like any others.

    Raises
    ------
    RunInterrupted
        After Ctrl-C or SIGTERM, once the run's folder (status "interrupted") is written;
        its ``folder`` attribute names it.
    """
    from passive_arm.engine.master import RunInterrupted, recorded_interruptions, run

    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario, overrides)
    elif overrides:
        raise ValueError("overrides apply when the scenario is loaded; got a loaded "
                         "scenario and overrides")
    _check_replaceable(Path(out_dir))
    own_worker = None
    if figure_worker is None and ({FIGURES, ANIMATION} & set(outputs)):
        from passive_arm.reporting.figure_worker import FigureWorker

        # Started before the co-simulation: its imports overlap the run.
        figure_worker = own_worker = FigureWorker()
    try:
        try:
            result = run(scenario, fmu_dir, progress=progress, build=build)
        except RunInterrupted as interruption:
            # What the run recorded is written like a failed run's (status "interrupted"),
            # a further Ctrl-C waiting, then the interruption goes on to the caller.
            with recorded_interruptions():
                interruption.folder = write_outputs(interruption.result, out_dir, outputs,
                                                    label, figure_worker).folder
            raise
        return write_outputs(result, out_dir, outputs, label, figure_worker,
                             defer=defer and own_worker is None)
    finally:
        if own_worker is not None:
            own_worker.close()
