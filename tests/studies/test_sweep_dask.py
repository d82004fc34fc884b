"""Sweeps on Dask through the real FMUs: parallel equals serial, resume, failures.

Short co-simulations (0.3 s simulated, the payload event moved to 0.15 s). One module
cluster of 2 worker processes is shared (submitted to by address, so the FMUs travel as
an uploaded bundle); the embedded-cluster path runs in the CLI subprocess.
"""

import csv
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from passive_arm.studies.sweep import _resolve, read_rows, run_sweep
from passive_arm.studies.sweep_file import SweepFileError, expand_runs, sweep_from_table
from passive_arm.studies.sweep_worker import FmuFolder, RunRequest, execute_run
from support.toys import build_toys

pytestmark = pytest.mark.slow

SHORT = ["experiment.stop_time=0.3", "events.0.time=0.15"]
METRICS = ["windows.whole.rms_error", "windows.after_0.15s.rms_error", "windows.whole.tv_u",
           "windows.whole.max_abs_u"]
KILL_GAMMA = 0.666


def tiny(**extra):
    return sweep_from_table({"set": SHORT, "metrics": METRICS, **extra}, name="tiny")


@pytest.fixture(scope="module")
def scheduler():
    import dask
    from distributed import LocalCluster

    # A task is failed after killing 2 workers (the default 4 would cost 4 restarts); as in
    # the sweep's own cluster, a worker holds one task at a time.
    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0}):
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
    with cluster:
        yield cluster.scheduler_address


@pytest.fixture(scope="module")
def laws_by_payload(tmp_path_factory, fmu_dir, scheduler):
    """A 4-run sweep (2 laws x 2 payloads) on the module cluster."""
    sweep = tiny(group="scenario", grid={"scenario": ["paper_csmc", "paper_afsc"],
                                         "events.0.plant.payload_mass": [0.0, 1.85]})
    out = tmp_path_factory.mktemp("laws")
    summary = run_sweep(sweep, out, scheduler=scheduler, fmu_dir=fmu_dir)
    return sweep, out, summary


def serial(sweep, spec, fmu_dir):
    return execute_run(RunRequest(spec.run_id, _resolve(sweep, spec), sweep.metrics),
                       FmuFolder(path=str(fmu_dir)))


def test_parallel_sweep_equals_serial_runs(laws_by_payload, fmu_dir):
    sweep, out, summary = laws_by_payload
    rows = {row["run_id"]: row for row in read_rows(out / "sweep.csv")}
    specs = expand_runs(sweep)
    assert summary.runs == summary.executed == len(rows) == len(specs) == 4
    assert summary.failed == 0
    for spec in specs:
        row, alone = rows[spec.run_id], serial(sweep, spec, fmu_dir)
        assert row["status"] == alone["status"] == "ok", (row["error"], alone["error"])
        for metric in METRICS:
            assert float(row[metric]) == alone["metrics"][metric], (spec, metric)
    by_point = {(r["scenario"], r["events.0.plant.payload_mass"]): r for r in rows.values()}
    after = "windows.after_0.15s.rms_error"
    # The event override reaches the plant: a heavier payload changes the tracking.
    assert by_point["paper_afsc", "0.0"][after] != by_point["paper_afsc", "1.85"][after]
    # ... and the base scenario does too: the laws differ.
    assert by_point["paper_afsc", "0.0"][after] != by_point["paper_csmc", "0.0"][after]


def test_outputs_summary_figures_and_record(laws_by_payload):
    sweep, out, summary = laws_by_payload
    record = json.loads((out / "sweep.json").read_text())
    assert record["status"] == "complete" and record["executed"] == 4
    assert record["runs_per_minute"] > 0 and record["versions"]["distributed"]
    assert set(record["fmus"]) >= {"SlidingController", "PassiveArm"}
    assert record["sweep"]["parameters"] == sweep.parameters
    figures = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert figures == sorted(f"{m.replace('.', '_')}__vs__events_0_plant_payload_mass.png"
                             for m in METRICS)
    lines = summary.table.splitlines()
    assert lines[0].split()[:3] == ["scenario", "runs", "failed"]
    assert lines[-1].startswith("lost: completed runs with the verdict")
    assert [line.split()[:3] for line in lines[2:-1:len(METRICS)]] == [
        ["paper_csmc", "2", "0"], ["paper_afsc", "2", "0"]]
    assert record["summary"]["paper_afsc"]["metrics"][METRICS[0]]["n"] == 2


def test_every_run_has_its_run_folder(laws_by_payload):
    sweep, out, _summary = laws_by_payload
    for row in read_rows(out / "sweep.csv"):
        folder = out / "runs" / row["run_id"]
        assert sorted(p.name for p in folder.iterdir()) == ["metrics.json", "run.json"]
        record = json.loads((folder / "run.json").read_text())
        assert record["status"] == row["status"]
        metrics = json.loads((folder / "metrics.json").read_text())
        assert repr(metrics["windows"]["whole"]["rms_error"]) == row["windows.whole.rms_error"]


def test_resume_after_truncation_completes_without_duplicates(laws_by_payload, scheduler,
                                                             fmu_dir, tmp_path):
    sweep, out, _ = laws_by_payload
    complete = (out / "sweep.csv").read_text().splitlines(keepends=True)
    # The first two runs survive, the third was being written when the sweep died.
    (tmp_path / "sweep.csv").write_text("".join(complete[:3]) + complete[3][:20])
    summary = run_sweep(sweep, tmp_path, scheduler=scheduler, resume=True, fmu_dir=fmu_dir)
    assert summary.executed == 2 and summary.runs == 4
    resumed = read_rows(tmp_path / "sweep.csv")
    assert len(resumed) == len({r["run_id"] for r in resumed}) == 4
    original = {r["run_id"]: r for r in read_rows(out / "sweep.csv")}
    for row in resumed:
        assert {m: row[m] for m in METRICS} == {m: original[row["run_id"]][m]
                                                for m in METRICS}
    again = run_sweep(sweep, tmp_path, scheduler=scheduler, resume=True, fmu_dir=fmu_dir)
    assert again.executed == 0 and len(read_rows(tmp_path / "sweep.csv")) == 4


SEEDS_SWEEP = (
    # Runs long enough (1 s simulated) that the signal lands between the first rows and
    # the last.
    'scenario = "paper_afsc"\nset = ["experiment.stop_time=1", "events.0.time=0.5"]\n'
    'metrics = ["windows.whole.rms_error"]\n'
    '[grid]\n"controller.gamma" = [0.07, 0.5]\n'
    '[repetitions]\ncount = 6\nparameter = "plant.disturbance_seed"\n')


def _signalled_cli_sweep(tmp_path, fmu_dir, signum):
    """A CLI sweep (embedded cluster, one worker to start quickly) sent ``signum`` on its
    whole process group, as a terminal's Ctrl-C is, once two rows are written."""
    sweep_file = tmp_path / "seeds.toml"
    sweep_file.write_text(SEEDS_SWEEP)
    out = tmp_path / "out"
    process = subprocess.Popen(
        [sys.executable, "-m", "passive_arm.cli", "sweep", str(sweep_file), "--workers",
         "1", "--out", str(out), "--fmu-dir", str(fmu_dir), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    csv_path = out / "sweep.csv"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and process.poll() is None:
            if csv_path.is_file() and len(csv_path.read_text().splitlines()) >= 3:
                break
            time.sleep(0.02)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signum)
        try:
            _, stderr = process.communicate(timeout=60)
        finally:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()
    return sweep_file, out, process.returncode, stderr.decode()


def _resumes(sweep_file, out, scheduler, fmu_dir):
    csv_path = out / "sweep.csv"
    before = read_rows(csv_path)
    assert 2 <= len(before) < 12
    summary = run_sweep(sweep_file, out, scheduler=scheduler, resume=True, fmu_dir=fmu_dir)
    after = read_rows(csv_path)
    assert summary.runs == len(after) == len({r["run_id"] for r in after}) == 12
    assert summary.executed == 12 - len(before) and summary.failed == 0
    assert after[:len(before)] == before


def test_killed_cli_sweep_resumes(tmp_path, scheduler, fmu_dir):
    sweep_file, out, code, stderr = _signalled_cli_sweep(tmp_path, fmu_dir, signal.SIGKILL)
    assert code == -signal.SIGKILL, stderr[-2000:]
    _resumes(sweep_file, out, scheduler, fmu_dir)


def test_ctrl_c_stops_a_cli_sweep_in_one_line_and_it_resumes(tmp_path, scheduler, fmu_dir):
    sweep_file, out, code, stderr = _signalled_cli_sweep(tmp_path, fmu_dir, signal.SIGINT)
    assert code == 130, stderr[-2000:]
    # No traceback from the workers: they ignore the terminal's Ctrl-C and are shut down.
    assert "Traceback" not in stderr and "CancelledError" not in stderr
    (line,) = [ln for ln in stderr.splitlines() if "interrupted" in ln]
    assert line.startswith(f"passive-arm sweep: interrupted; partial results in {out}")
    assert "--resume" in line
    assert json.loads((out / "sweep.json").read_text())["status"] == "interrupted"
    _resumes(sweep_file, out, scheduler, fmu_dir)


def test_failing_runs_are_rows_and_the_rest_finish(tmp_path, scheduler, fmu_dir):
    sweep = tiny(scenario="paper_afsc",
                 list={"controller.gamma": [0.07, float("nan"), 0.07],
                       "controller.lambda_s": [1.0, 1.0, -2.0]})
    summary = run_sweep(sweep, tmp_path, scheduler=scheduler, fmu_dir=fmu_dir)
    rows = {(r["controller.gamma"], r["controller.lambda_s"]): r
            for r in read_rows(tmp_path / "sweep.csv")}
    assert summary.runs == 3 and summary.failed == 2
    assert rows["0.07", "1.0"]["status"] == "ok"
    assert rows["nan", "1.0"]["status"] == "failed"
    assert "gamma" in rows["nan", "1.0"]["error"]
    assert rows["0.07", "-2.0"]["status"] == "failed"
    assert "lambda" in rows["0.07", "-2.0"]["error"]
    assert rows["nan", "1.0"][METRICS[0]] == ""
    unknown = tiny(scenario="paper_afsc", metrics=["windows.whole.no_such_metric"])
    # Refused before any run (and before a cluster would start), with what runs compute.
    with pytest.raises(SweepFileError, match=r"(?s)'windows.whole.no_such_metric' is not "
                                             r"computed by any run.*windows.whole.rms_error"):
        run_sweep(unknown, tmp_path / "unknown", scheduler=scheduler, fmu_dir=fmu_dir)
    assert not (tmp_path / "unknown" / "sweep.csv").exists()


def kill_marked_runs(request, fmu_source):
    """Task that takes its worker process down for the marked gamma (a native crash)."""
    if request.scenario.components["controller"].parameters["gamma"] == KILL_GAMMA:
        os._exit(13)
    return execute_run(request, fmu_source)


def test_worker_deaths_retry_then_fail_the_run(tmp_path, scheduler, fmu_dir):
    sweep = tiny(scenario="paper_afsc", grid={"controller.gamma": [0.07, KILL_GAMMA, 0.3]})
    summary = run_sweep(sweep, tmp_path, scheduler=scheduler, fmu_dir=fmu_dir,
                        task=kill_marked_runs)
    with (tmp_path / "sweep.csv").open(newline="") as handle:
        rows = {r["controller.gamma"]: r for r in csv.DictReader(handle)}
    assert summary.runs == 3 and summary.failed == 1
    assert rows["0.07"]["status"] == rows["0.3"]["status"] == "ok"
    assert rows[str(KILL_GAMMA)]["status"] == "failed"
    assert "KilledWorker" in rows[str(KILL_GAMMA)]["error"]
    assert Path(tmp_path / "figures").is_dir()


def test_a_run_over_its_time_limit_is_a_failed_row(tmp_path, scheduler, fmu_dir):
    toys = build_toys(tmp_path / "models", tmp_path / "toys")
    scenario = tmp_path / "with_a_hanging_part.toml"
    scenario.write_text(textwrap.dedent(f"""\
        extends = "paper_afsc"
        connections = ["controller.tau1_cmd -> faulty.u"]
        [components.faulty]
        fmu = "{toys['ToyFaulty']}"
        """))
    sweep = tiny(scenario=str(scenario), timeout_s=3.0,
                 list={"faulty.hang_time": [1e9, 0.1]})
    started = time.perf_counter()
    summary = run_sweep(sweep, tmp_path / "out", scheduler=scheduler, fmu_dir=fmu_dir)
    rows = {r["faulty.hang_time"]: r for r in read_rows(tmp_path / "out" / "sweep.csv")}
    assert rows["1000000000.0"]["status"] == "ok"
    assert rows["0.1"]["status"] == "failed"
    assert "timed out" in rows["0.1"]["error"] and "3 s" in rows["0.1"]["error"]
    assert summary.runs == 2 and time.perf_counter() - started < 60.0
