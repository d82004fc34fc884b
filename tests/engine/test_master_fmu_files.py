"""A corrupt or foreign FMU file is named in a one-line error (exit 2) before anything is
loaded, in `run` and both exports: loading some of them crashed the process."""

import re
import sys
import zipfile

import pytest

from passive_arm.cli import main
from passive_arm.engine.fmi import FmuFileError, model_description

SCENARIO = '''
extends = "paper_afsc"
[components.plant]
fmu = "{fmu}"
'''


@pytest.mark.parametrize("content", ["not a zip", "zip without model description"])
def test_corrupt_fmu_is_named(tmp_path, capsys, monkeypatch, content):
    fmu = tmp_path / "Broken.fmu"
    if content == "not a zip":
        fmu.write_text("garbage")
    else:
        with zipfile.ZipFile(fmu, "w") as archive:
            archive.writestr("resources/readme.txt", "no modelDescription.xml here")
    with pytest.raises(FmuFileError, match="Broken.fmu cannot be read"):
        model_description(fmu)
    scenario = tmp_path / "broken.toml"
    scenario.write_text(SCENARIO.format(fmu=fmu))
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(scenario), "--quiet", "--fmu-dir", str(tmp_path / "fmus")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Broken.fmu cannot be read" in err[0]


def _rewritten(source, target, keep=lambda name: True, change=lambda name, data: data):
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w") as new:
        for name in old.namelist():
            if keep(name):
                new.writestr(name, change(name, old.read(name)))
    return target


def _in_description(pattern, replacement):
    def change(name, data):
        return re.sub(pattern, replacement, data, flags=re.S) \
            if name == "modelDescription.xml" else data
    return change


DAMAGES = {
    "resources removed": (dict(keep=lambda n: not n.startswith("resources/")),
                          "without resources/slavemodule.txt"),
    "entry module removed": (dict(keep=lambda n: not (n.startswith("resources/") and
                                                        n.endswith("_slave.py"))),
                             "the module slavemodule.txt names"),
    "binaries removed": (dict(keep=lambda n: not n.startswith("binaries/")),
                         "has no binary binaries/linux64/PassiveArm.so"),
    "wrong model identifier": (dict(change=_in_description(
        rb'modelIdentifier="PassiveArm"', b'modelIdentifier="Other"')),
        "has no binary binaries/linux64/Other.so"),
    "no co-simulation": (dict(change=_in_description(
        rb"<CoSimulation[^>]*?/>|<CoSimulation.*?</CoSimulation>", b"")),
        "no co-simulation interface"),
    "no guid": (dict(change=_in_description(rb'guid="[^"]*"', b'guid=""')), "no guid"),
}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="linux64 binary names")
@pytest.mark.parametrize("damage", list(DAMAGES))
@pytest.mark.parametrize("command", ["run", "export-ssp", "export-fmu"])
def test_a_damaged_or_foreign_fmu_is_named_in_one_line(fmu_paths, tmp_path, capsys,
                                                        monkeypatch, damage, command):
    options, message = DAMAGES[damage]
    fmu = _rewritten(fmu_paths["PassiveArm"], tmp_path / "Damaged.fmu", **options)
    scenario = tmp_path / "damaged.toml"
    scenario.write_text(SCENARIO.format(fmu=fmu))
    monkeypatch.chdir(tmp_path)
    out = {"run": [], "export-ssp": ["--out", "x.ssp"], "export-fmu": ["--out", "x.fmu"]}
    assert main([command, str(scenario), "--fmu-dir", str(fmu_paths["PassiveArm"].parent),
                 *out[command]]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Damaged.fmu" in err[0] and message in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["Damaged.fmu", "damaged.toml"]
