"""`passive-arm paper` end to end through the real FMUs, shortened to 3 s (events scaled)."""

import json
import re

import pytest
from PIL import Image

from passive_arm import cli
from passive_arm.reporting import report
from passive_arm.studies import paper
from passive_arm.reporting.report import NOT_REPRODUCED, REPRODUCED

pytestmark = pytest.mark.slow

STOP_TIME_S = 3.0


@pytest.fixture(scope="module")
def paper_out(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    assert cli.main(["paper", "--out", str(out), "--fmu-dir", str(fmu_dir),
                     "--stop-time", str(STOP_TIME_S), "--quiet"]) == 0
    return out


def _metrics(out, name):
    return json.loads((out / name / "metrics.json").read_text())


def test_shortened_scenario_keeps_the_event_at_the_same_fraction():
    scenario = paper.load("paper_afsc", stop_time=STOP_TIME_S)
    assert scenario.stop_time == STOP_TIME_S
    assert [e.time for e in scenario.events] == pytest.approx([STOP_TIME_S / 2])
    with pytest.raises(ValueError, match="stop_time"):
        paper.load("paper_afsc", stop_time=-1.0)


def test_a_shortened_description_states_the_times_that_ran():
    full = paper.load("paper", stop_time=None).description
    text = " ".join(paper.load("paper", stop_time=4.0).description.split())
    assert text.startswith("Shortened by --stop-time to 4 s")
    # Every mention of the full run's 24 s and of the event's 12 s gives this run's.
    assert text.count("24 s [here 4 s]") == " ".join(full.split()).count("24 s") >= 2
    assert text.count("12 s [here 2 s]") == " ".join(full.split()).count("12 s") >= 2
    assert re.search(r"(24|12) s(?! \[here)", text) is None
    # A description naming no time of the run is left as it is.
    assert paper.load("paper_csmc", stop_time=4.0).description == \
        paper.load("paper_csmc").description


def test_every_run_writes_its_folder(paper_out):
    for name in ("paper-csmc", "paper-boundary-layer", "paper-afsc", "paper-afsc-tuned",
                 "vertical", "point-to-point", "brake-slip"):
        folder = paper_out / name
        for file in ("results.csv", "run.json", "metrics.json", "tracking.png",
                     "torque.png"):
            assert (folder / file).is_file(), f"{name}/{file} missing"
        run = json.loads((folder / "run.json").read_text())
        assert run["status"] in ("ok", "failed")
    assert (paper_out / "figures" / "overlay_torque.png").is_file()


def test_csmc_chatters_and_afsc_does_not(paper_out):
    csmc = _metrics(paper_out, "paper-csmc")["windows"]["whole"]
    for name in ("paper-afsc", "paper-afsc-tuned"):
        afsc = _metrics(paper_out, name)["windows"]["whole"]
        assert csmc["tv_u"] > 50.0 * afsc["tv_u"], name
        assert csmc["hf_share_u"] > 0.5 > 0.05 > afsc["hf_share_u"], name


def test_report_verdicts_are_those_of_the_rules_on_the_written_metrics(paper_out):
    text = (paper_out / "report.md").read_text()
    csmc = _metrics(paper_out, "paper-csmc")
    params = json.loads((paper_out / "paper-afsc" / "run.json").read_text())
    afsc_params = params["scenario"]["components"]["controller"]["parameters"]
    for claim in report.judge_claims(_metrics(paper_out, "paper-afsc"), csmc, afsc_params):
        assert claim["verdict"] in (REPRODUCED, NOT_REPRODUCED)
        assert f"**{claim['verdict']}**: {claim['numbers']}" in text.replace("\\|", "|")
    claim_rows = [line for line in text.splitlines()
                  if line.startswith("| ") and "**" in line]
    assert len(claim_rows) == len(report.CLAIMS)
    assert all(line.count("REPRODUCED**") == 2 for line in claim_rows)  # two AFSC sets
    assert "shortened to 3 s" in text
    assert "## Beyond the paper" in text and "joint 1: target" in text


def test_vertical_plane_joint1_falls_further_than_horizontal(paper_out):
    vertical = _metrics(paper_out, "vertical")
    horizontal = _metrics(paper_out, "paper-csmc")
    assert vertical["q1_drift"] > 2.0 * horizontal["q1_drift"]


def test_animation_of_one_run(fmu_dir, tmp_path):
    spec = paper.PaperRun("AFSC", "afsc", "paper_afsc")
    entry, _ = paper.run_one(spec, tmp_path, fmu_dir, animate=True, stop_time=1.0)
    gif = tmp_path / "paper-afsc" / "arm.gif"
    assert "paper-afsc/arm.gif" in entry.figures
    with Image.open(gif) as im:
        assert im.n_frames == 16  # 1 s at 15 frames per simulated second, both ends
