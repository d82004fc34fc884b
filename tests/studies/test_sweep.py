"""Sweep files: validation errors naming the key, run expansion, run ids, results file."""

import csv
import json
import math
import time

import pytest

from passive_arm.engine.scenario import load_scenario

from passive_arm.engine.system import resolve_fmus
from passive_arm.studies.sweep import (_open_results, best_point, format_summary,
                                       parameter_label, summarise, value_label,
                                       write_figures)
from passive_arm.studies.sweep_file import (SweepFileError, csv_columns, expand_runs,
                                            load_sweep, run_id, sweep_from_table)

BASE = {"scenario": "paper_afsc", "metrics": ["windows.whole.rms_error"]}


def table(**extra):
    return {**BASE, **extra}


@pytest.mark.parametrize("bad, named", [
    (table(metric=["x"]), "metric"),
    ({"metrics": ["m"]}, "scenario"),
    ({"scenario": "paper"}, "metrics"),
    (table(metrics=[]), "metrics"),
    (table(metrics="windows.whole.iae"), "metrics"),
    (table(set=["controller.gamma"]), "controller.gamma"),
    (table(grid={"controller.gamma": []}), "grid.controller.gamma"),
    (table(grid={"controller.gamma": [[1, 2]]}), "grid.controller.gamma"),
    (table(grid={"plant.m3": {"start": 1, "stop": 2}}), "grid.plant.m3"),
    (table(grid={"plant.m3": {"start": 1, "stop": 2, "num": 3, "scale": "cubic"}}),
     "scale"),
    (table(grid={"plant.m3": {"start": 0, "stop": 2, "num": 3, "scale": "log"}}),
     "grid.plant.m3"),
    (table(list={"a.x": [1, 2], "a.y": [1, 2, 3]}), "a.y"),
    (table(random={"draws": 3, "plant.m3": {"distribution": "gamma", "k": 1}}),
     "random.plant.m3.distribution"),
    (table(random={"draws": 3, "plant.m3": {"distribution": "uniform", "low": 1}}),
     "random.plant.m3"),
    (table(random={"draws": 3, "plant.m3": {"distribution": "uniform", "low": 2,
                                            "high": 1}}), "random.plant.m3"),
    (table(random={"draws": 3, "plant.m3": {"distribution": "normal", "mean": 1,
                                            "std": 0}}), "random.plant.m3.std"),
    (table(random={"draws": 3, "plant.m3": {"distribution": "loguniform", "low": 0,
                                            "high": 1}}), "random.plant.m3.low"),
    (table(random={"plant.m3": {"distribution": "uniform", "low": 0, "high": 1}}),
     "random.draws"),
    (table(random={"draws": 0, "plant.m3": {"distribution": "uniform", "low": 0,
                                            "high": 1}}), "random.draws"),
    (table(random={"draws": 2}), "random.draws"),
    (table(random={"draws": 2, "plant.m3": [1, 2]}), "random.plant.m3"),
    (table(grid={"controller.gamma": [1]}, list={"controller.gamma": [2]}),
     "controller.gamma"),
    (table(group="controller.law"), "group"),
    (table(repetitions={"count": 3}), "repetitions.parameter"),
    (table(repetitions={"count": 0, "parameter": "plant.disturbance_seed"}), "count"),
    (table(repetitions={"count": 2, "parameter": "p.s", "seeds": 3}), "seeds"),
    (table(grid={"status": [1]}), "status"),
    (table(grid={"windows.whole.rms_error": [1]}), "windows.whole.rms_error"),
    (table(seed=1.5), "seed"),
    (table(retries=-1), "retries"),
    (table(grid={"scenario": ["paper_csmc"]}), "scenario"),
])
def test_validation_error_names_the_key(bad, named):
    with pytest.raises(SweepFileError, match=named.replace(".", r"\.")):
        sweep_from_table(bad)


def test_load_sweep_file_errors(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text("scenario = \n")
    with pytest.raises(SweepFileError, match="broken.toml.*TOML"):
        load_sweep(broken)
    with pytest.raises(SweepFileError, match="no_such_sweep"):
        load_sweep(tmp_path / "no_such_sweep.toml")
    wrong = tmp_path / "wrong.toml"
    wrong.write_text('scenario = "paper"\nmetrics = ["x"]\n[grid]\n"plant.m3" = 1.0\n')
    with pytest.raises(SweepFileError, match=r"wrong\.toml.*grid\.plant\.m3"):
        load_sweep(wrong)


@pytest.mark.parametrize("name", ["payload_robustness", "afsc_gain_tuning"])
def test_shipped_sweeps_load_and_resolve(name):
    sweep = load_sweep(name)
    runs = expand_runs(sweep)
    assert len({r.run_id for r in runs}) == len(runs) > 1
    first = runs[0]
    scenario = load_scenario(sweep.base_scenario(first.parameters), first.overrides(sweep))
    for key, value in first.parameters.items():
        if key.startswith("controller."):
            assert scenario.components["controller"].parameters[key.split(".")[1]] == value


def test_grid_list_random_repetitions_expand():
    sweep = sweep_from_table(table(
        grid={"controller": {"gamma": [0.1, 0.2]}, "plant.m3": {"start": 0.5, "stop": 1.5,
                                                                "num": 3}},
        list={"controller.mf_width_1": [0.3, 0.6], "controller.mf_width_2": [0.4, 0.8]},
        random={"draws": 4, "plant.friction_viscous": {"distribution": "uniform",
                                                       "low": 0.0, "high": 0.1},
                "controller.k_robust": {"distribution": "choice", "values": [0.0]}},
        repetitions={"count": 2, "parameter": "plant.disturbance_seed", "first": 5},
        group="controller.gamma", seed=3))
    runs = expand_runs(sweep)
    assert len(runs) == 2 * 3 * 2 * 4 * 2
    assert sweep.parameters == ["controller.gamma", "plant.m3", "controller.mf_width_1",
                                "controller.mf_width_2", "plant.friction_viscous",
                                "controller.k_robust", "plant.disturbance_seed"]
    assert {r.parameters["plant.m3"] for r in runs} == {0.5, 1.0, 1.5}
    assert {(r.parameters["controller.mf_width_1"], r.parameters["controller.mf_width_2"])
            for r in runs} == {(0.3, 0.4), (0.6, 0.8)}
    assert {(r.repetition, r.parameters["plant.disturbance_seed"]) for r in runs} == {
        (0, 5), (1, 6)}
    assert {r.group for r in runs} == {"0.1", "0.2"}
    friction = sorted({r.parameters["plant.friction_viscous"] for r in runs})
    assert len(friction) == 4 and all(0.0 <= f <= 0.1 for f in friction)
    again = expand_runs(sweep)
    assert [r.run_id for r in again] == [r.run_id for r in runs]
    reseeded = expand_runs(sweep_from_table({**BASE, "seed": 4, "random": {
        "draws": 4, "plant.friction_viscous": {"distribution": "uniform", "low": 0.0,
                                               "high": 0.1}}}))
    assert friction != sorted({r.parameters["plant.friction_viscous"] for r in reseeded})


def test_run_ids_do_not_depend_on_file_order():
    forward = sweep_from_table(table(grid={"a.x": [1, 2, 3], "a.y": ["u", "v"]}))
    backward = sweep_from_table(table(grid={"a.y": ["v", "u"], "a.x": [3, 2, 1]}))
    assert {r.run_id for r in expand_runs(forward)} == {r.run_id
                                                        for r in expand_runs(backward)}
    other_set = sweep_from_table(table(grid={"a.x": [1, 2, 3], "a.y": ["u", "v"]},
                                       set=["experiment.stop_time=1"]))
    assert not ({r.run_id for r in expand_runs(forward)}
                & {r.run_id for r in expand_runs(other_set)})
    assert run_id(forward, {"a.x": 1}, 0) != run_id(forward, {"a.x": 1}, 1)


def test_repeated_choice_draws_run_once():
    sweep = sweep_from_table(table(random={"draws": 20, "a.x": {
        "distribution": "choice", "values": [1, 2]}}))
    assert sorted(r.parameters["a.x"] for r in expand_runs(sweep)) == [1, 2]


def test_event_overrides_reach_the_scenario():
    scenario = load_scenario("paper", [("events.0.plant.payload_mass", 3.0),
                                       "events.0.time=6", "experiment.stop_time=7"])
    assert scenario.events[0].time == 6.0
    assert scenario.events[0].values["plant.payload_mass"] == 3.0
    with pytest.raises(ValueError, match=r"events\.3\.time.*i < 1"):
        load_scenario("paper", [("events.3.time", 1.0)])
    with pytest.raises(ValueError, match=r"events\.0\.plant\.m3.*payload_mass"):
        load_scenario("paper", [("events.0.plant.m3", 1.0)])


@pytest.mark.parametrize("parameter, label", [
    ("events.0.plant.payload_mass",
     "payload added to the end-effector mass m3, plant.payload_mass from t = 12 s (kg)"),
    ("plant.m3", "end-effector mass at the tip, without payload, plant.m3 (kg)"),
    ("controller.gamma", "AFSC adaptation constant, dtheta/dt = gamma S phi(S), "
                         "controller.gamma (1/s2)"),
    ("experiment.step", "communication step, experiment.step (s)"),
    ("events.0.time", "time of event 0, events.0.time (s)"),
    ("scenario", "base scenario"),
    ("plant.not_a_variable", "plant.not_a_variable"),
])
def test_figure_axes_name_parameters_by_their_model_description(fmu_dir, parameter, label):
    scenario = load_scenario("paper_afsc")
    files = resolve_fmus(scenario, fmu_dir, build=False)
    assert parameter_label(parameter, scenario, files) == label


def test_enumerated_group_values_are_named_and_the_table_states_the_rule():
    scenario = load_scenario("paper_afsc")
    assert value_label("controller.law", "2", scenario) == "AFSC (2)"
    assert value_label("controller.law", "9", scenario) == "9"
    assert value_label("controller.gamma", "2", scenario) == "2"
    sweep = sweep_from_table(table(group="controller.law", grid={"controller.law": [0, 2]}))
    rows = [{"run_id": spec.run_id, "group": spec.group, "status": "ok", "verdict": "tracked",
             "windows.whole.rms_error": "0.1"} for spec in expand_runs(sweep)]
    lines = format_summary(sweep, summarise(sweep, rows), scenario).splitlines()
    assert [line.split()[:3] for line in lines[2:4]] == [["CSMC", "(0)", "1"],
                                                         ["AFSC", "(2)", "1"]]
    assert lines[-1].startswith("lost: completed runs with the verdict 'control lost' "
                                "(verdict rule: failed:")


def test_sweep_figures_label_metrics_and_parameters(fmu_dir, tmp_path, monkeypatch):
    from passive_arm.reporting import sweep_plots

    drawn = []
    monkeypatch.setattr(sweep_plots, "plot_metric",
                        lambda series, path, **labels: drawn.append((series, labels)))
    sweep = sweep_from_table(table(group="controller.law", grid={
        "controller.law": [0, 2], "events.0.plant.payload_mass": [0.0, 1.85]}))
    rows = [{"run_id": spec.run_id, "group": spec.group, "status": "ok",
             "windows.whole.rms_error": "0.1",
             **{k: str(v) for k, v in spec.parameters.items()}}
            for spec in expand_runs(sweep)]
    write_figures(sweep, rows, tmp_path, fmu_dir)
    (series, labels), = drawn
    assert labels["y_label"] == "RMS tracking error over the whole run (rad)"
    assert labels["x_label"] == ("payload added to the end-effector mass m3, "
                                 "plant.payload_mass from t = 12 s (kg)")
    assert labels["title"].startswith("sweep: RMS tracking error over the whole run")
    assert list(series) == ["CSMC (0)", "AFSC (2)"]


def test_long_sweep_titles_are_wrapped_not_cut(tmp_path, monkeypatch):
    from matplotlib.axes import Axes

    from passive_arm.reporting.sweep_plots import plot_metric

    titles = []
    original = Axes.set_title
    monkeypatch.setattr(Axes, "set_title", lambda ax, text, **kw: titles.append(text)
                        or original(ax, text, **kw))
    title = "sweep: " + "a long metric name " * 12 + "end-effector"
    plot_metric({"all": [(0.0, 1.0), (1.0, 2.0)]}, tmp_path / "f.png", title=title,
                x_label="x (s)", y_label="y (rad)")
    (drawn,) = titles
    assert drawn.replace("\n", " ") == title and drawn.count("\n") >= 2
    assert "end-effector" in drawn.splitlines()[-1]


def write_csv(path, sweep, rows):
    columns = csv_columns(sweep)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({c: row.get(c, "") for c in columns})


def test_best_point_averages_repetitions_and_skips_failures(tmp_path):
    sweep = sweep_from_table(table(grid={"controller.gamma": [0.1, 0.2]},
                                   repetitions={"count": 2, "parameter": "p.seed"}))
    (tmp_path / "sweep.json").write_text(json.dumps({"sweep": {
        "metrics": list(sweep.metrics), "parameters": sweep.parameters,
        "repetition_parameter": "p.seed"}}))
    metric = sweep.metrics[0]
    rows = [
        {"run_id": "a", "controller.gamma": "0.1", "p.seed": "0", metric: "1.0",
         "status": "ok"},
        {"run_id": "b", "controller.gamma": "0.1", "p.seed": "1", metric: "3.0",
         "status": "ok"},
        {"run_id": "c", "controller.gamma": "0.2", "p.seed": "0", metric: "2.5",
         "status": "ok"},
        {"run_id": "d", "controller.gamma": "0.2", "p.seed": "1", metric: "0.1",
         "status": "failed"},
        {"run_id": "e", "controller.gamma": "0.2", "p.seed": "2", metric: "nan",
         "status": "ok"},
    ]
    write_csv(tmp_path / "sweep.csv", sweep, rows)
    best = best_point(tmp_path / "sweep.csv", metric)
    assert best["parameters"] == {"controller.gamma": "0.1"}
    assert best["value"] == 2.0 and best["runs"] == 2 and best["run_ids"] == ["a", "b"]
    worst = best_point(tmp_path / "sweep.csv", metric, minimise=False)
    assert worst["parameters"] == {"controller.gamma": "0.2"} and worst["value"] == 2.5
    with pytest.raises(ValueError, match="tv_u"):
        best_point(tmp_path / "sweep.csv", "tv_u")
    summary = summarise(sweep, [{**r, "group": "all"} for r in rows])
    assert summary["all"]["runs"] == 5 and summary["all"]["failed"] == 1
    assert summary["all"]["metrics"][metric]["n"] == 3
    assert math.isclose(summary["all"]["metrics"][metric]["mean"], 6.5 / 3)


def test_results_file_refuses_overwrite_drops_partial_row_and_checks_columns(tmp_path):
    sweep = sweep_from_table(table(grid={"controller.gamma": [0.1]}))
    path = tmp_path / "sweep.csv"
    write_csv(path, sweep, [{"run_id": "r1", "status": "ok"}])
    with path.open("a") as handle:
        handle.write("r2,all,0,0.1,0.5,o")  # killed while writing
    with pytest.raises(FileExistsError, match="resume"):
        _open_results(path, csv_columns(sweep), resume=False)
    handle, _writer, done = _open_results(path, csv_columns(sweep), resume=True)
    handle.close()
    assert done == {"r1"}
    assert path.read_text().endswith("\n") and "r2" not in path.read_text()
    other = sweep_from_table(table(grid={"controller.K": [0.1]}))
    with pytest.raises(ValueError, match="controller.K"):
        _open_results(path, csv_columns(other), resume=True)


@pytest.mark.parametrize("extra, named", [
    (dict(grid={"plant": {"m3": {"start": 0.5, "stop": 1.0, "num": 100_000_000}}}),
     "range of 100000000 points"),
    (dict(repetitions={"count": 1_000_000_000, "parameter": "plant.disturbance_seed"}),
     "1000000000 runs"),
    (dict(grid={"plant.m3": [0.5, 0.6]}, list={"plant.m2": list(range(6_000))}),
     "12000 runs"),
])
def test_a_sweep_of_too_many_runs_is_refused_before_they_are_listed(extra, named):
    started = time.perf_counter()
    with pytest.raises(SweepFileError, match=named):
        sweep_from_table(table(**extra))
    assert time.perf_counter() - started < 1.0


def test_max_runs_and_timeout_are_sweep_file_keys():
    sweep = sweep_from_table(table(list={"plant.m2": list(range(20))}, max_runs=20,
                                   timeout_s=5))
    assert sweep.run_count == 20 and sweep.timeout_s == 5.0
    with pytest.raises(SweepFileError, match="max_runs = 19"):
        sweep_from_table(table(list={"plant.m2": list(range(20))}, max_runs=19))
    with pytest.raises(SweepFileError, match="timeout_s"):
        sweep_from_table(table(timeout_s=-1))


def test_a_second_writer_of_one_sweep_folder_is_refused(tmp_path):
    from passive_arm.studies.sweep import FolderLock, run_sweep

    with FolderLock(tmp_path):
        with pytest.raises(FileExistsError, match="another command is writing"):
            run_sweep(sweep_from_table(table()), tmp_path)
    assert not (tmp_path / "sweep.csv").exists()


@pytest.mark.parametrize("extra, message", [
    (dict(metrics=["windows.whole.rms_eror"]),
     "metric 'windows.whole.rms_eror' is not computed by any run of the sweep (did you "
     "mean 'windows.whole.rms_error'?); computed: controlled_joint, end_time, "),
    (dict(metrics=["windows.after_12s.rms_error"],
          set=["experiment.stop_time=14"], grid={"events.0.time": [12.0, 6.0]}),
     "metric 'windows.after_12s.rms_error' is not computed by the run with events.0.time "
     "= 6.0 (did you mean 'windows.after_6s.rms_error'?)"),
])
def test_an_unknown_metric_is_refused_before_anything_runs(tmp_path, capsys, extra, message):
    from passive_arm.cli import main

    path = tmp_path / "typo.toml"
    path.write_text("\n".join(f"{k} = {json.dumps(v)}" for k, v in table(**extra).items()
                              if k != "grid")
                    + "".join(f'\n[grid]\n"{k}" = {json.dumps(v)}'
                              for k, v in extra.get("grid", {}).items()))
    started = time.perf_counter()
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--fmu-dir",
                 str(tmp_path / "fmus")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"passive-arm sweep: error: {message}"), err
    # No FMU built, no cluster started, nothing written.
    assert time.perf_counter() - started < 5.0
    assert not (tmp_path / "fmus").exists() and not (tmp_path / "out" / "sweep.csv").exists()


def test_the_cli_says_resume_and_that_nothing_was_left(tmp_path, capsys, monkeypatch):
    from passive_arm.cli import main
    from passive_arm.studies import sweep as sweep_module

    def exists(_sweep, out_dir, **_options):
        raise sweep_module.SweepExists(out_dir / "sweep.csv")

    monkeypatch.setattr(sweep_module, "run_sweep", exists)
    assert main(["sweep", "payload_robustness", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (f"passive-arm sweep: error: {tmp_path / 'sweep.csv'} exists; pass --resume "
                   "to complete it, or choose another output folder (--out)")

    def done(_sweep, out_dir, **_options):
        return sweep_module.SweepSummary(runs=45, failed=0, executed=0, wall_time_s=0.5,
                                         runs_per_minute=math.nan, out_dir=out_dir,
                                         table="THE TABLE")

    monkeypatch.setattr(sweep_module, "run_sweep", done)
    for quiet in ([], ["--quiet"]):
        assert main(["sweep", "payload_robustness", "--resume", "--out", str(tmp_path),
                     *quiet]) == 0
        out = capsys.readouterr().out.splitlines()
        assert out == [*(["THE TABLE"] if not quiet else []),
                       f"nothing left to run: all 45 runs are in sweep.csv; results in "
                       f"{tmp_path}"]


def test_a_misspelt_sweep_name_gets_a_suggestion():
    with pytest.raises(SweepFileError, match=r"'payload_robustnes' not found \(did you mean "
                                             r"'payload_robustness'\?\)"):
        load_sweep("payload_robustnes")
