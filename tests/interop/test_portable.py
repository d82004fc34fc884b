"""Each FMU runs on its own: copied to another folder and simulated by a Python that has
only fmpy (the host) and the FMUs' ``resources/requirements.txt`` installed, and neither this
repository nor pythonfmu, it gives the same results as in the development environment.

The runtime environment is a virtual environment made with ``python -m venv`` and pip in the
session's temporary folder (removed with it).
"""

import json
import shutil
import subprocess
import sys
import textwrap
import zipfile

import fmpy
import pytest

pytestmark = pytest.mark.slow


# Run by both interpreters. It must not import anything of this repository.
DRIVER = textwrap.dedent('''
    import importlib.util, json, sys
    from fmpy import read_model_description, simulate_fmu

    report = {"before": {m: importlib.util.find_spec(m) is not None
                         for m in ("passive_arm", "pythonfmu")},
              "results": {}, "origins": {}}
    for path in sys.argv[1:]:
        md = read_model_description(path)
        outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        log = []
        try:
            result = simulate_fmu(path, output=outputs, validate=False, debug_logging=True,
                                  logger=lambda *args: log.append(args[-1].decode()))
        except Exception as error:
            sys.exit(f"{md.modelName}: {error}: " + " | ".join(log))
        report["results"][md.modelName] = {n: result[n].tolist() for n in result.dtype.names}
    # The FMUs put their resources folder on sys.path and imported their own copies.
    report["origins"] = {name: getattr(module, "__file__", None)
                         for name, module in sys.modules.items()
                         if name.startswith("passive_arm") or name == "pythonfmu"}
    print(json.dumps(report))
''')


def _requirements(fmu_paths) -> list[str]:
    lines = set()
    for path in fmu_paths.values():
        with zipfile.ZipFile(path) as archive:
            text = archive.read("resources/requirements.txt").decode()
        lines.update(line.strip() for line in text.splitlines() if line.strip())
    return sorted(lines)


@pytest.fixture(scope="module")
def runtime_python(tmp_path_factory, fmu_paths):
    """A venv with fmpy and the FMUs' runtime requirements only."""
    requirements = [f"fmpy=={fmpy.__version__}", *_requirements(fmu_paths)]
    venv = tmp_path_factory.mktemp("runtime") / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    install = subprocess.run([str(python), "-m", "pip", "install", "--quiet",
                              "--disable-pip-version-check", *requirements],
                             capture_output=True, text=True)
    if install.returncode != 0:
        pytest.skip(f"pip could not install {requirements}: {install.stderr[-500:]}")
    return python


def _drive(python, fmus, folder):
    script = folder / "driver.py"
    script.write_text(DRIVER)
    run = subprocess.run([str(python), "-I", str(script), *map(str, fmus)], cwd=folder,
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]
    return json.loads(run.stdout.splitlines()[-1])


def test_copied_fmus_run_with_only_their_runtime_requirements(runtime_python, fmu_paths,
                                                              tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    copies = [shutil.copy2(p, elsewhere / p.name) for p in fmu_paths.values()]
    isolated = _drive(runtime_python, copies, elsewhere)
    assert isolated["before"] == {"passive_arm": False, "pythonfmu": False}
    # Each FMU imported its own package (and entry module), nothing under the installed name.
    roots = {name.split(".")[0].removesuffix("_slave") for name in isolated["origins"]
             if name.startswith("passive_arm")}
    assert all(root.startswith("passive_arm_fmu_") for root in roots), roots
    assert len(roots) == len(copies)
    for module, origin in isolated["origins"].items():
        assert origin is not None and "site-packages" not in origin, (module, origin)
    here = _drive(sys.executable, list(fmu_paths.values()), tmp_path)
    assert here["before"]["passive_arm"] and here["before"]["pythonfmu"]
    assert set(isolated["results"]) == set(fmu_paths)
    assert isolated["results"] == here["results"]
