"""Studies built on the engine: the one pipeline from a scenario to a run folder
(:mod:`.pipeline`), the paper reproduction (:mod:`.paper`), the actuator comparison
(:mod:`.actuators`) and parameter sweeps on Dask (:mod:`.sweep_file`, :mod:`.sweep`,
:mod:`.sweep_worker`)."""
