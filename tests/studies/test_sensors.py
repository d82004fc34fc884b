"""``passive-arm sensors`` end to end (native FMUs, shortened), and the paper report's
lines on its claims under realistic sensing."""

import json

import pytest

from passive_arm.cli import main
from passive_arm.reporting.report import CLAIMS, RunEntry, judge_claims, write_report
from passive_arm.studies.paper import PAPER_RUNS, SENSING_FOLDER, load, realistic_sensing
from passive_arm.studies.sensing import DIRECT, REALISTIC, run_sensed
from passive_arm.studies.sensors import figure_settings, study_settings

pytestmark = pytest.mark.slow

STOP_TIME_S = 0.6
NATIVE = "implementation=native"


@pytest.fixture(scope="module")
def study(fmu_dir, native_fmu_paths, tmp_path_factory):
    out = tmp_path_factory.mktemp("sensors")
    assert main(["sensors", "--out", str(out), "--fmus", str(fmu_dir), "--stop-time",
                 str(STOP_TIME_S), "--set", NATIVE, "--quiet"]) == 0
    return out


def test_every_controller_runs_with_every_sensor_setting(study):
    text = (study / "report.md").read_text()
    settings = study_settings()
    assert len(settings) == 23
    for spec in PAPER_RUNS:
        for setting in settings:
            name = load(spec.scenario).name
            folder = study / "runs" / f"{name}-{setting.key}"
            run = json.loads((folder / "run.json").read_text())
            assert run["status"] == "ok", (folder, run.get("error"))
            assert (folder / "metrics.json").is_file()
            assert (folder / "results.csv").is_file() == (setting in figure_settings(settings))
            assert f"| {setting.label} | ok |" in text
        assert (study / f"{spec.role}_sensors.png").is_file()
    for section in ("## Metrics", "## The paper's claims under each sensing",
                    "## What changes (computed)", "## Figures"):
        assert section in text
    assert "(bit-identical)" in text  # the IdealSensor FMU against the direct connection
    assert "RMS speed error" in text and "trades speed ripple for lag" in text


def test_the_claims_table_is_the_rules_on_the_written_metrics(study):
    text = (study / "report.md").read_text()

    def metrics(role, key):
        name = load(next(s for s in PAPER_RUNS if s.role == role).scenario).name
        return json.loads((study / "runs" / f"{name}-{key}" / "metrics.json").read_text())

    realistic_key = "enc4096-filtered-noise-delay1"
    for role in ("afsc", "afsc_tuned"):
        label = next(s.label for s in PAPER_RUNS if s.role == role)
        verdicts = judge_claims(metrics(role, realistic_key), metrics("csmc", realistic_key),
                                {"k_robust": 0.0})
        cells = " | ".join("yes" if v["verdict"] == "REPRODUCED" else "no" for v in verdicts)
        section = text.split(f"### {label}")[2]  # the metrics table's, then the claims'
        assert f"| 4096 counts, filtered 10 Hz, noise 0.0001 rad, delay 1 | {cells} |" \
            in section
    lines = [line for line in text.splitlines() if line.startswith("- *")]
    assert len(lines) == len(CLAIMS) and all("`encoder_realistic`" in line for line in lines)


def test_the_paper_report_says_per_claim_whether_realistic_sensing_changes_it(
        fmu_dir, native_fmu_paths, tmp_path):
    entries = []
    for spec in PAPER_RUNS:
        scenario = load(spec.scenario, [NATIVE, *DIRECT.all_overrides], STOP_TIME_S)
        run = run_sensed(scenario, tmp_path / scenario.name, fmu_dir)
        entries.append(RunEntry(spec.label, spec.role, run.metrics, scenario.to_dict()))
    lines = realistic_sensing(entries, tmp_path, fmu_dir, [NATIVE], stop_time=STOP_TIME_S)
    claim_lines = [line for line in lines if line.startswith("- *")]
    assert len(claim_lines) == len(CLAIMS)
    csmc = next(e for e in entries if e.role == "csmc")
    sensed = {role: json.loads((tmp_path / SENSING_FOLDER / load(s.scenario).name
                                / "metrics.json").read_text())
              for s in PAPER_RUNS for role in [s.role] if role != "boundary_layer"}
    for i, (claim, line) in enumerate(zip(CLAIMS, claim_lines)):
        assert line.startswith(f"- *{claim.paper}*")
        assert "4096 counts/rev, 10 Hz filtered speed" in line
        assert f"--set sensor={REALISTIC.sensor}" in line
        changed = any(judge_claims(e, csmc)[i]["verdict"]
                      != judge_claims(sensed[e.role], sensed["csmc"],
                                      e.controller_parameters)[i]["verdict"]
                      for e in entries if e.role in ("afsc", "afsc_tuned"))
        assert ("verdict CHANGES" in line) == changed, line
    report = write_report(tmp_path / "report", entries, sensing=lines)
    text = report.read_text()
    assert "### Under realistic sensing" in text
    assert all(line in text for line in claim_lines)


@pytest.mark.parametrize("peaks, wanted", [
    ((0.02, 0.009, 0.0048, 0.0055), "stops falling with resolution (16384 -> 2^20 counts: "
                                    "max |e| after the payload change 0.0048 -> 0.0055 rad)"),
    ((0.02, 0.009, 0.0048, 0.0001), "still falls with resolution (16384 -> 2^20 counts: "
                                    "0.0048 -> 1.000e-04 rad), no floor reached"),
])
def test_the_filters_error_floor_is_decided_from_the_finest_resolutions(peaks, wanted):
    from passive_arm.reporting.sensor_report import SensorRun, _lag_line
    from passive_arm.studies.sensors import layout

    plan = layout()
    clean = plan.grid["filtered"][0]
    scenario = load("paper_csmc").to_dict()
    runs = [SensorRun("CSMC", "csmc", setting, scenario, "", "ok", "",
                      {"windows": {"whole": {}, "after_12s": {"max_abs_error": peak}}}, 0.0)
            for setting, peak in zip([s for s in study_settings() if s.key in clean], peaks)]
    line = _lag_line({(r.role, r.setting.key): r for r in runs}, plan,
                     {r.setting.key for r in runs})
    assert wanted in line, line
    assert "|e| of about 0.007958 rad" in line  # 0.5 rad/s2 x 1/(2 pi 10 Hz) / 1 1/s
