"""FMUs that coexist in one host process: every FMU carries its code under a name unique to
its sources, so FMUs of one build, of two builds, and other people's pythonfmu FMUs with
modules named ``plant`` or ``controller`` never shadow each other.

Each case runs in a fresh Python process driving fmpy's ``simulate_fmu`` on the ``.fmu``
files (which unzips each into a temporary folder and deletes it after the run, so a module
imported from an earlier FMU's folder is gone when a later FMU needs it).
"""

import json
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from pythonfmu.builder import FmuBuilder

from passive_arm.devtools.references import compare
from passive_arm.fmus.build import ModelSource, SourceTree, build_fmu, discover_models

DRIVER = textwrap.dedent("""
    import json, sys
    from fmpy import read_model_description, simulate_fmu

    results = {}
    for path in sys.argv[1:]:
        md = read_model_description(path)
        outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        result = simulate_fmu(path, output=outputs, validate=False)
        results[path] = {n: result[n].tolist() for n in result.dtype.names}
    print(json.dumps(results))
""")

THIRD_PARTY_SCRIPT = textwrap.dedent('''
    from pythonfmu import Fmi2Causality, Fmi2Slave, Real
    from pythonfmu.default_experiment import DefaultExperiment

    from plant.gain import GAIN
    from controller import OFFSET


    class ThirdParty(Fmi2Slave):
        default_experiment = DefaultExperiment(start_time=0.0, stop_time=0.05,
                                               step_size=0.01)

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.u = 2.0
            self.y = 0.0
            self.register_variable(Real("u", causality=Fmi2Causality.input))
            self.register_variable(Real("y", causality=Fmi2Causality.output))

        def do_step(self, current_time, step_size):
            self.y = GAIN * self.u + OFFSET
            return True
''')


def _drive(fmus, cwd) -> dict:
    done = subprocess.run([sys.executable, "-c", DRIVER, *map(str, fmus)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.splitlines()[-1])


def _as_structured(columns: dict) -> np.ndarray:
    names = list(columns)
    return np.rec.fromarrays([np.asarray(columns[n], float) for n in names], names=names)


def _references() -> dict:
    return {m.model_identifier: m.reference for m in discover_models()}


def test_every_fmu_of_a_build_runs_after_the_others_in_one_process(fmu_paths, tmp_path):
    results = _drive(fmu_paths.values(), tmp_path)
    references = _references()
    for name, path in fmu_paths.items():
        assert compare(_as_structured(results[str(path)]), references[name]) == [], name


@pytest.fixture(scope="module")
def second_build(tmp_path_factory):
    """IdealActuator built from a copy of the sources whose core and default differ: the
    torque limit defaults to 10 N·m and the reported power is doubled."""
    root = tmp_path_factory.mktemp("second_tree")
    installed = SourceTree.installed()
    tree = SourceTree(*(shutil.copytree(p, root / p.name) for p in
                        (installed.plant, installed.controller, installed.fmus)))
    model = tree.fmus / "models" / "ideal_actuator.py"
    core = tree.plant / "actuators" / "ideal.py"
    text = core.read_text()
    for old, new in (('positive("tau_max", 100.0', 'positive("tau_max", 10.0'),
                     ("self.power = self.tau * omega", "self.power = 2.0 * self.tau * omega")):
        assert old in text
        text = text.replace(old, new)
    core.write_text(text)
    return build_fmu(ModelSource(model), root / "fmus", tree)


@pytest.mark.parametrize("order", ["installed first", "changed first"])
def test_two_builds_with_different_cores_each_run_their_own_code(fmu_paths, second_build,
                                                                order, tmp_path):
    first = fmu_paths["IdealActuator"]
    fmus = [first, second_build] if order == "installed first" else [second_build, first]
    results = _drive(fmus, tmp_path)
    mine, theirs = results[str(first)], results[str(second_build)]
    # Default experiment: command 50 N·m at 0.5 rad/s.
    assert mine["tau"][-1] == 50.0 and mine["power"][-1] == 25.0
    assert theirs["tau"][-1] == 10.0 and theirs["power"][-1] == 10.0


@pytest.fixture(scope="module")
def third_party_fmu(tmp_path_factory):
    """A pythonfmu FMU of someone else, built with pythonfmu's own builder, whose resources
    hold a package ``plant`` and a module ``controller``."""
    source = tmp_path_factory.mktemp("third_party")
    script = source / "thirdparty.py"
    script.write_text(THIRD_PARTY_SCRIPT)
    (source / "plant").mkdir()
    (source / "plant" / "__init__.py").write_text("")
    (source / "plant" / "gain.py").write_text("GAIN = 3.0\n")
    (source / "controller.py").write_text("OFFSET = 0.5\n")
    sys.path.insert(0, str(source))
    try:
        return FmuBuilder.build_FMU(script, dest=source / "out",
                                    project_files=[source / "plant", source / "controller.py"])
    finally:
        sys.path.remove(str(source))
        for name in ("thirdparty", "plant", "plant.gain", "controller"):
            sys.modules.pop(name, None)


@pytest.mark.parametrize("third_party_first", [True, False])
def test_our_fmus_beside_a_third_party_fmu_with_plant_and_controller_modules(
        fmu_paths, third_party_fmu, third_party_first, tmp_path):
    ours = [fmu_paths["PassiveArm"], fmu_paths["SlidingController"]]
    fmus = [third_party_fmu, *ours] if third_party_first else [*ours, third_party_fmu]
    results = _drive(fmus, tmp_path)
    assert results[str(third_party_fmu)]["y"][-1] == 3.0 * 2.0 + 0.5
    references = _references()
    for path in ours:
        assert compare(_as_structured(results[str(path)]),
                       references[path.stem]) == [], path.stem
