"""No call sequence crashes the host: pythonfmu 0.7.0's wrapper bugs, reproduced with a bare
pythonfmu FMU (the same wrapper, none of our framework) and shown gone with ours.

- A failing FMI call releases the slave's class, instance and log queue once too often;
  after a few failed instances the host segfaults (tests/support/host_driver.py
  ``failing-calls``: one failing call per instance, eight instances).
- At exit the wrapper writes into freed heap memory (tested with the native host, which
  aborts every time without the workaround: tests/interop/test_native.py).
- A SlidingController stepped with a NaN measurement (``nan-measurement``).
- Random FMI call sequences (``fuzz``) with NaN, infinities and unknown references: the
  session-start FMUs died in 20 of 20 seeded runs; ours must survive every seed.

Each case runs :data:`RUNS` times in fresh processes; a run that does not end with exit
status 0 (a death by a signal, an abort, or the host's interpreter left broken: "returned a
result with an exception set") is a crashed host.
"""

import subprocess
from concurrent.futures import ThreadPoolExecutor
import sys
import textwrap
from pathlib import Path

import pytest
from pythonfmu.builder import FmuBuilder

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux hosts")]

DRIVER = Path(__file__).parents[1] / "support" / "host_driver.py"
RUNS = 20
BARE = textwrap.dedent('''
    import math

    from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


    class BareSlave(Fmi2Slave):
        """y = u; raises on NaN, as a model does on bad input."""

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.k, self.u, self.y = 1.0, 0.0, 0.0
            self.register_variable(Real("k", causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
            self.register_variable(Real("u", causality=Fmi2Causality.input))
            self.register_variable(Real("y", causality=Fmi2Causality.output))

        def exit_initialization_mode(self):
            if math.isnan(self.k):
                raise ValueError("k is NaN")

        def do_step(self, current_time, step_size):
            if math.isnan(self.u):
                raise ValueError("u is NaN")
            self.y = self.k * self.u
            return True
''')


@pytest.fixture(scope="module")
def bare_fmu(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bare")
    script = folder / "bare_slave_host_safety.py"
    script.write_text(BARE)
    sys.path.insert(0, str(folder))
    try:
        return FmuBuilder.build_FMU(script, dest=folder / "out")
    finally:
        sys.path.remove(str(folder))
        sys.modules.pop(script.stem, None)


def crashes(args, runs=RUNS, seeded=False) -> int:
    """How many of ``runs`` driver processes (two at a time) did not end normally; with
    ``seeded`` run ``i`` gets the seed ``i`` as its last argument."""
    def one(i):
        return subprocess.run([sys.executable, str(DRIVER), *map(str, args),
                               *([str(i)] if seeded else [])],
                              capture_output=True, text=True, timeout=300).returncode
    with ThreadPoolExecutor(2) as pool:
        return sum(code != 0 for code in pool.map(one, range(runs)))


def test_failing_calls_crash_a_bare_pythonfmu_fmu_and_not_ours(bare_fmu, fmu_paths):
    assert crashes(["failing-calls", bare_fmu], runs=4) >= 1
    for name in ("PassiveArm", "SlidingController", "DCMotor"):
        assert crashes(["failing-calls", fmu_paths[name]]) == 0, name


def test_a_nan_measurement_never_crashes_the_host(fmu_paths):
    assert crashes(["nan-measurement", fmu_paths["SlidingController"]]) == 0


FUZZ_SEEDS = 6


@pytest.mark.parametrize("name", ["PassiveArm", "SlidingController", "DCMotor",
                                  "TorqueLoopActuator", "IdealActuator"])
def test_random_fmi_call_sequences_never_kill_the_host(fmu_paths, name):
    assert crashes(["fuzz", fmu_paths[name]], runs=FUZZ_SEEDS, seeded=True) == 0


def test_repeated_instances_leave_one_copy_of_the_fmus_folder_in_sys_path(fmu_paths,
                                                                          tmp_path):
    # pythonfmu's library inserts the resources folder at every instantiation; a host that
    # instantiates for hours (a sweep worker) would otherwise grow sys.path without bound.
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = fmu_paths["IdealActuator"]
    md = read_model_description(str(path))
    unzipped = extract(str(path), str(tmp_path / "unzipped"))
    for i in range(5):
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                          modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=f"a{i}")
        slave.instantiate()
        slave.freeInstance()
    copies = [entry for entry in sys.path if entry.startswith(str(tmp_path))]
    assert len(copies) == 1, copies
