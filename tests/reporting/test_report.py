"""The claim rules decide from the metrics: fabricated metrics give the verdicts they must."""

import json
import math

import pytest

from passive_arm.reporting import report
from passive_arm.reporting.report import NOT_REPRODUCED, REPRODUCED, RunEntry


def fabricated(rms_error, after_rms, tv_u, hf, max_u, rms_u, settling, after_settling,
               after_max, status="ok"):
    window = {"rms_error": rms_error, "max_abs_error": 1.0, "iae": 1.0,
              "settling_time": settling, "tv_u": tv_u, "max_abs_u": max_u,
              "rms_u": rms_u, "hf_share_u": hf}
    after = dict(window, rms_error=after_rms, settling_time=after_settling,
                 max_abs_error=after_max)
    return {"status": status, "end_time": 24.0, "controlled_joint": 3,
            "definitions": {"settling_band_rad": 0.02, "hf_cutoff_hz": 10.0},
            "windows": {"whole": window, "before_12s": window, "after_12s": after},
            "q1_drift": 3.0, "drift": {"q1": 3.0}}


# What the paper describes: a smooth, small AFSC torque, tight tracking, fast settling.
GOOD_AFSC = fabricated(0.05, 1e-3, 20.0, 0.001, 2.0, 1.0, 2.0, 0.5, 0.03)
CHATTERING_CSMC = fabricated(0.10, 5e-3, 1e5, 0.9, 8.0, 3.0, 5.0, None, 0.2)
# The opposite: AFSC worse on every count.
BAD_AFSC = fabricated(0.20, 0.07, 9e4, 0.5, 9.0, 4.0, None, None, 0.5)
CLEAN_CSMC = fabricated(0.10, 1e-4, 50.0, 0.001, 7.0, 3.0, 4.0, 0.0, 2e-4)


def verdicts(afsc, csmc, k_robust=0.0):
    return {v["key"]: v["verdict"]
            for v in report.judge_claims(afsc, csmc, {"k_robust": k_robust})}


def test_every_claim_reproduced_when_the_metrics_say_so():
    assert set(verdicts(GOOD_AFSC, CHATTERING_CSMC).values()) == {REPRODUCED}
    assert len(report.CLAIMS) == 6


def test_every_claim_not_reproduced_on_the_opposite_metrics():
    assert set(verdicts(BAD_AFSC, CLEAN_CSMC, k_robust=0.5).values()) == {NOT_REPRODUCED}


@pytest.mark.parametrize("change, claims", [
    ({"hf_share_u": 0.2}, {"chattering"}),
    ({"tv_u": 2e4}, {"chattering"}),  # smooth but 20 % of CSMC's variation
    ({"max_abs_u": 8.5}, {"lower_torque"}),
    ({"rms_error": 0.11}, {"better_tracking"}),
    ({"settling_time": 5.5}, {"faster_settling"}),
    # Never settling also fails "satisfactory with k = 0".
    ({"settling_time": None}, {"faster_settling", "k_zero"}),
])
def test_one_number_flips_its_claims(change, claims):
    afsc = fabricated(0.05, 1e-3, 20.0, 0.001, 2.0, 1.0, 2.0, 0.5, 0.03)
    afsc["windows"]["whole"].update(change)
    got = verdicts(afsc, CHATTERING_CSMC)
    assert {k for k, v in got.items() if v == NOT_REPRODUCED} == claims


def test_payload_and_k_zero_rules():
    afsc = fabricated(0.05, 1e-3, 20.0, 0.001, 2.0, 1.0, 2.0, None, 0.03)
    assert verdicts(afsc, CHATTERING_CSMC)["robust_payload"] == NOT_REPRODUCED
    afsc = fabricated(0.05, 1e-3, 20.0, 0.001, 2.0, 1.0, 2.0, 0.5, 0.15)
    assert verdicts(afsc, CHATTERING_CSMC)["robust_payload"] == NOT_REPRODUCED
    assert verdicts(GOOD_AFSC, CHATTERING_CSMC, k_robust=0.1)["k_zero"] == NOT_REPRODUCED


def test_a_failed_afsc_run_reproduces_nothing():
    failed = fabricated(0.05, 1e-3, 20.0, 0.001, 2.0, 1.0, 2.0, 0.5, 0.03, status="failed")
    judged = report.judge_claims(failed, CHATTERING_CSMC, {"k_robust": 0.0})
    assert {v["verdict"] for v in judged} == {NOT_REPRODUCED}
    assert "failed" in judged[0]["numbers"]


def test_numbers_in_the_verdicts_are_the_metrics():
    judged = {v["key"]: v for v in report.judge_claims(GOOD_AFSC, CHATTERING_CSMC, {})}
    assert "tv_u = 20 vs CSMC 1.000e+05" in judged["chattering"]["numbers"]
    assert "= 2 s vs CSMC 5 s" in judged["faster_settling"]["numbers"]
    judged = {v["key"]: v for v in report.judge_claims(BAD_AFSC, CLEAN_CSMC, {})}
    assert "= never vs CSMC 4 s" in judged["faster_settling"]["numbers"]


def _entry(label, role, metrics, law, k=0.0):
    scenario = {"experiment": {"name": label, "description": f"{label} run",
                               "stop_time": 24.0, "step": 1e-3, "scheme": "gauss-seidel",
                               "order": ["controller", "plant"], "record_interval": 1e-3},
                "components": {"plant": {"parameters": {"m3": 0.65}},
                               "controller": {"parameters": {"law": law, "k_robust": k}}},
                "events": [{"time": 12.0, "set": {"plant.payload_mass": 1.85}}]}
    return RunEntry(label, role, metrics, scenario, folder=label, figures=[f"{label}/t.png"])


def test_report_file_carries_computed_verdicts(tmp_path):
    entries = [_entry("CSMC", "csmc", CHATTERING_CSMC, 0),
               _entry("AFSC", "afsc", GOOD_AFSC, 2),
               _entry("AFSC-bad", "afsc_tuned", BAD_AFSC, 2, k=0.5)]
    path = report.write_report(tmp_path, entries, ["figures/overlay.png"],
                               scenario_description="the base scenario")
    text = path.read_text()
    assert text.count(f"**{REPRODUCED}**") == 6
    assert text.count(f"**{NOT_REPRODUCED}**") == 6
    assert "the base scenario" in text
    assert "![overlay](figures/overlay.png)" in text and "(CSMC/t.png)" in text
    # One metrics row per run, with its tv_u.
    rows = [line for line in text.splitlines() if line.startswith("| AFSC |")]
    assert len(rows) == 1 and "| 20 |" in rows[0]
    assert "k_robust" in text  # differs between runs: in the parameter table
    assert not list(tmp_path.glob(".*partial"))
    claims = json.loads((tmp_path / "claims.json").read_text())
    assert [c["verdict"] for c in claims["AFSC"]] == [REPRODUCED] * 6
    assert [c["verdict"] for c in claims["AFSC-bad"]] == [NOT_REPRODUCED] * 6


def test_fmt():
    assert report.fmt(None) == "never"
    assert report.fmt(math.nan) == "n/a"
    assert report.fmt(1.23456e-5) == "1.235e-05"
    assert report.fmt(0.0) == "0"
