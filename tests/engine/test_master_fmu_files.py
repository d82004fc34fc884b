"""A corrupt FMU file is named in a one-line error, before any step."""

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
