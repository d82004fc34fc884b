"""An FMU's own copy of the cores does not shadow the installed package in its host."""

import subprocess
import sys
import textwrap

from fmus.build import build_all

HOST = textwrap.dedent("""
    import sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = sys.argv[1]
    md = read_model_description(path)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="a")
    slave.instantiate()  # imports the model script and `fmus` from the FMU's resources
    import fmus.build  # the installed package's build, not in the FMU's partial copy
    print(fmus.build.__name__)
""")


def test_loading_an_fmu_first_keeps_the_installed_build_importable(tmp_path):
    fmu = build_all(tmp_path / "fmus", names=["IdealActuator"])["IdealActuator"]
    done = subprocess.run([sys.executable, "-c", HOST, str(fmu)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "fmus.build"
