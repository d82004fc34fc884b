"""``passive-arm export-ssp`` and ``export-fmu`` write what other tools load."""

import re
import zipfile
from pathlib import Path

from fmpy import read_model_description
from fmpy.util import read_csv
from fmpy.ssp.ssd import read_ssd

from passive_arm.cli import main
from passive_arm.interop.ssp import SCENARIO_RESOURCE


def test_export_ssp_and_fmu_from_the_command_line(tmp_path, capsys):
    fmu_dir = tmp_path / "fmus"
    ssp = tmp_path / "paper.ssp"
    assert main(["export-ssp", "paper_afsc", "--out", str(ssp), "--fmu-dir", str(fmu_dir),
                 "--set", "controller.gamma=0.2"]) == 0
    ssd = read_ssd(str(ssp))
    controller = next(e for e in ssd.system.elements if e.name == "controller")
    bound = {p.name: p.value for b in controller.parameterBindings
             for s in b.parameterValues for p in s.parameters}
    assert float(bound["gamma"]) == 0.2
    with zipfile.ZipFile(ssp) as archive:
        assert {SCENARIO_RESOURCE, "resources/PassiveArm.fmu",
                "resources/SlidingController.fmu"} <= set(archive.namelist())
    fmu = tmp_path / "ClosedLoop.fmu"
    assert main(["export-fmu", "paper_afsc", "--out", str(fmu), "--fmu-dir",
                 str(fmu_dir), "--set", "experiment.stop_time=6"]) == 2  # event at 12 s
    assert main(["export-fmu", "paper_afsc", "--out", str(fmu), "--fmu-dir",
                 str(fmu_dir)]) == 0
    out = capsys.readouterr().out
    assert "plant.payload_mass = 1.85" in out
    md = read_model_description(str(fmu))
    assert float(md.defaultExperiment.stopTime) == 24.0
    assert float(md.defaultExperiment.stepSize) == 0.001
    inputs = {v.name: float(v.start) for v in md.modelVariables if v.causality == "input"}
    assert inputs["plant.payload_mass"] == 0.0
    assert "plant.tau1" not in inputs  # fed by the controller inside the container
    # The README's events.csv is what `fmpy simulate --input-file` reads: a header naming
    # the container's free inputs.
    readme = (Path(__file__).parents[2] / "README.md").read_text()
    block = re.search(r"```text\n(time,.*?)```", readme, re.S)[1]
    (tmp_path / "events.csv").write_text(block)
    events = read_csv(str(tmp_path / "events.csv"))
    assert list(events.dtype.names) == ["time", *inputs]
    assert events["plant.payload_mass"][-1] == 1.85 and events["time"][-1] == 12.0


def test_exports_write_under_the_output_folder_and_refuse_a_folder_as_out(
        fmu_dir, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["export-ssp", "paper_afsc", "--fmu-dir", str(fmu_dir)]) == 0
    assert (tmp_path / "passive-arm-out" / "paper-afsc.ssp").is_file()
    folder = tmp_path / "already_a_folder"
    folder.mkdir()
    capsys.readouterr()
    for command in ("export-ssp", "export-fmu"):
        assert main([command, "paper_afsc", "--out", str(folder), "--fmu-dir",
                     str(fmu_dir)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert "is a folder" in err[-1] and len([e for e in err if "error" in e]) == 1
        assert list(folder.iterdir()) == []
    assert not list(tmp_path.glob("**/*.partial"))


def test_quiet_exports_print_one_line_naming_the_file(fmu_dir, tmp_path, capsys):
    for command, name in (("export-fmu", "ClosedLoop.fmu"), ("export-ssp", "paper.ssp")):
        for quiet in ([], ["--quiet"]):
            assert main([command, "paper_afsc", "--out", str(tmp_path / name), "--fmu-dir",
                         str(fmu_dir), "--set", "experiment.scheme=jacobi", *quiet]) == 0
            lines = capsys.readouterr().out.splitlines()
            # The last line names the file; --quiet leaves only it.
            assert f"-> {tmp_path / name}" in lines[-1]
            assert len(lines) == (1 if quiet or command == "export-ssp" else 2), lines
