"""passive-arm: FMI co-simulation of a three-link passive manipulator with brakes.

The one import package of the distribution. Its repository folders map onto it:
``orchestration/`` is this package (the jobs below and the command line on top),
``plant/``, ``controller/`` and ``fmus/`` are :mod:`passive_arm.plant`,
:mod:`passive_arm.controller` and :mod:`passive_arm.fmus`.

- :mod:`passive_arm.plant`, :mod:`passive_arm.controller`: physics and control, no FMI.
- :mod:`passive_arm.fmus`: the FMUs (the only place importing pythonfmu) and their build.
- :mod:`passive_arm.engine`: FMI access, scenarios, the co-simulation master, results.
- :mod:`passive_arm.studies`: the run pipeline, the paper reproduction, actuator
  comparison, sweeps.
- :mod:`passive_arm.interop`: SSP, container FMU, exports for other tools.
- :mod:`passive_arm.reporting`: metrics, figures, reports, animation.
- :mod:`passive_arm.devtools`: developer tools (benchmark, reference regeneration).
- :mod:`passive_arm.cli`: the ``passive-arm`` command (``python -m passive_arm``), imported
  by nothing else.
"""

__version__ = "0.1.0"
