"""Smoke test of ``passive-arm bench --quick``: it runs every case with tiny sizes, writes
bench.json with the expected keys and prints the table. No timing is asserted (speed is
what the benchmark reports, not what a test on a shared machine can check)."""

import json
import math

import pytest

from passive_arm.devtools.bench import CASE_DESCRIPTIONS, summarise
from passive_arm.cli import main

TARGETS = {"paper wall <= 0.8 s (RTF >= 30)", "master / plain loop <= 3",
           "master / libcosim <= 1", "sweep 2 workers / 1 worker >= 1.7",
           "paper peak RSS < 200 MB", "long run RSS flat (growth <= extra record + 10 MB)",
           "whole `passive-arm run` process <= 2.5 s",
           "native paper wall <= 0.16 s (RTF >= 150)", "native sweep, 2 workers >= 400 runs/min",
           "native `passive-arm paper` process <= 10 s"}


@pytest.mark.slow
@pytest.mark.libcosim
def test_bench_quick_writes_bench_json(tmp_path, capsys):
    out = tmp_path / "bench"
    code = main(["bench", "--quick", "--repeat", "1", "--no-sweep", "--out", str(out),
                 "--fmu-dir", str(tmp_path / "fmus")])
    assert code == 0
    report = json.loads((out / "bench.json").read_text())
    assert set(report) >= {"machine", "settings", "cases", "sweeps", "derived", "targets"}
    assert set(report["cases"]) == set(CASE_DESCRIPTIONS)
    for name, case in report["cases"].items():
        assert "error" not in case, (name, case)
        assert case["peak_rss_mb"] > 0.0
    for name in ("paper", "paper_ideal", "plain", "dc_motor", "route", "cli"):
        walls = report["cases"][name]["walls_s"]
        assert len(walls) == 1 and walls[0] > 0.0
    assert report["cases"]["paper"]["actuator"] == "direct"
    assert report["cases"]["dc_motor"]["actuator"] == "dc_motor"
    # The plain loop steps the same cores in the same order as the master.
    assert report["cases"]["plain"]["max_abs_q3_difference_to_master_rad"] < 1e-12
    assert set(report["cases"]["profile"]["fmu_calls_s"]) == {"plant", "controller"}
    derived = report["derived"]
    assert derived["paper_wall_s"] > 0.0
    assert set(derived["fmu_us_per_step"]) == {"plant", "controller"}
    # The route case fails by itself when the stubbed plant moves (FMUs not stubbed).
    assert report["cases"]["route"]["status"] == "ok"
    assert derived["route_us_per_step"] > 0.0
    assert {t["target"] for t in report["targets"]} == TARGETS
    # A --quick bench's short runs judge no target.
    assert {t["met"] for t in report["targets"]} == {None}
    native = report["cases"]["profile_native"]
    assert set(native["fmu_calls_s"]) == {"plant", "controller"}
    assert report["cases"]["libcosim_native"]["load_s"][0] > 0.0
    printed = capsys.readouterr().out
    assert "targets: (not judged: --quick runs are short)" in printed
    assert "bench.json" in printed


def test_summarise_derives_ratios_and_verdicts():
    cases = {"paper": {"walls_s": [1.0, 2.0, 3.0], "steps": 1000, "simulated_s": 24.0,
                       "peak_rss_mb": 150.0},
             "plain": {"walls_s": [0.5]}, "libcosim": {"walls_s": [4.0]},
             "route": {"walls_s": [0.25], "steps": 1000},
             "profile": {"steps": 1000, "timed_loop_s": [3.0],
                         "fmu_calls_s": {"plant": [1.0], "controller": [0.5]}},
             "memory_short": {"peak_rss_mb": 100.0, "recorded_mb": 1.0},
             "memory_long": {"peak_rss_mb": 150.0, "recorded_mb": 2.0},
             "cli": {"walls_s": [2.0, 3.0, 2.4]},
             "paper_native": {"walls_s": [0.1, 0.2, 0.12], "steps": 1000, "simulated_s": 24.0},
             "profile_native": {"steps": 1000, "timed_loop_s": [0.2],
                                "fmu_calls_s": {"plant": [0.03], "controller": [0.02]}},
             "paper_study_native": {"walls_s": [12.0]}}
    sweeps = {"1": {"runs_per_minute": 10.0}, "2": {"runs_per_minute": 18.0},
              "2-native": {"runs_per_minute": 500.0}}
    summary = summarise(cases, sweeps)
    derived = summary["derived"]
    assert derived["paper_wall_s"] == 2.0
    assert derived["paper_real_time_factor"] == 12.0
    assert derived["master_over_plain"] == 4.0
    assert derived["master_over_libcosim"] == 0.5
    assert math.isclose(derived["master_overhead_us_per_step"], 3000.0 - 1500.0)
    assert math.isclose(derived["fmi_and_master_us_per_step"], 2000.0 - 500.0)
    assert math.isclose(derived["sweep_speedup_2_over_1"], 1.8)
    assert math.isclose(derived["route_us_per_step"], 250.0)
    assert math.isclose(derived["design_floor_s"], 0.75)
    assert math.isclose(derived["target_us_per_step"], 24.0 / 1000 / 30.0 * 1e6)
    verdicts = {t["target"]: t["met"] for t in summary["targets"]}
    assert verdicts == {"paper wall <= 0.8 s (RTF >= 30)": False,
                        "master / plain loop <= 3": False, "master / libcosim <= 1": True,
                        "sweep 2 workers / 1 worker >= 1.7": True,
                        "paper peak RSS < 200 MB": True,
                        "long run RSS flat (growth <= extra record + 10 MB)": False,
                        "whole `passive-arm run` process <= 2.5 s": True,
                        "native paper wall <= 0.16 s (RTF >= 150)": True,
                        "native sweep, 2 workers >= 400 runs/min": True,
                        "native `passive-arm paper` process <= 10 s": False}
    assert derived["native_over_python"] == 2.0 / 0.12
    assert math.isclose(derived["native_master_us_per_step"], 120.0 - 50.0)
    quick = summarise(cases, sweeps, quick=True)
    assert {t["met"] for t in quick["targets"]} == {None}
