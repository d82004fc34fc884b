"""The run pipeline: a scenario becomes a run folder written as one set."""

import json

import pytest

from passive_arm.studies.pipeline import ALL_OUTPUTS, RESULTS, run_to_folder

SHORT = ["experiment.stop_time=0.2", "events.0.time=0.1"]


def _files(folder):
    return sorted(p.name for p in folder.iterdir())


def test_a_run_folder_holds_results_metrics_and_figures(fmu_dir, tmp_path):
    run = run_to_folder("paper_afsc", tmp_path / "run", fmu_dir, SHORT)
    assert run.ok and run.folder == tmp_path / "run"
    files = _files(run.folder)
    assert {"results.csv", "run.json", "metrics.json", "tracking.png"} <= set(files)
    assert json.loads((run.folder / "metrics.json").read_text()) == json.loads(
        json.dumps(run.metrics).replace("NaN", "null"))
    assert all(p.parent == run.folder for p in run.figures)
    # Nothing else beside the folder: the staging folder took its place.
    assert _files(tmp_path) == ["run"]


def test_a_failing_rerun_leaves_nothing_of_the_previous_run(fmu_dir, tmp_path):
    folder = tmp_path / "run"
    first = run_to_folder("paper_afsc", folder, fmu_dir, SHORT)
    assert first.ok and any(name.endswith(".png") for name in _files(folder))
    # Set centres out of order: the controller fails at initialisation, before any sample.
    failed = run_to_folder("paper_afsc", folder, fmu_dir,
                           [*SHORT, "controller.mf_center_2=-5.0"])
    assert not failed.ok
    files = _files(folder)
    assert not any(name.endswith(".png") for name in files), files
    assert json.loads((folder / "run.json").read_text())["status"] == "failed"
    # metrics.json is written one way: the failed run's own, undefined metrics.
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["status"] == "failed"
    assert metrics["windows"]["whole"]["rms_error"] is None
    assert _files(tmp_path) == ["run"]


def test_outputs_choose_what_is_written(fmu_dir, tmp_path):
    run = run_to_folder("paper_afsc", tmp_path / "run", fmu_dir, SHORT, outputs=(RESULTS,))
    assert _files(run.folder) == ["results.csv", "run.json"]
    assert run.metrics is None and run.figures == []
    assert set(ALL_OUTPUTS) == {"results", "metrics", "figures"}


def test_a_folder_that_is_not_a_run_folder_is_never_replaced(fmu_dir, tmp_path):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("my own file")
    with pytest.raises(ValueError, match="not a run folder"):
        run_to_folder("paper_afsc", folder, fmu_dir, SHORT)
    assert _files(folder) == ["notes.txt"]
