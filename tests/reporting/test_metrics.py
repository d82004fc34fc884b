"""Metrics on synthetic signals whose answers are computed by hand."""

import json
import math

import numpy as np
import pytest

from passive_arm.reporting import metrics as m


def test_rms_iae_total_variation_by_hand():
    assert m.rms([3.0, 4.0]) == pytest.approx(math.sqrt(12.5))
    # |e| = 1 on [0, 2] plus a triangle of height 2 on [2, 3]: 2 + 1.
    assert m.iae([0.0, 1.0, 2.0, 3.0], [1.0, -1.0, 2.0, 0.0]) == pytest.approx(
        1.0 + 1.5 + 1.0)
    assert m.total_variation([0.0, 1.0, -1.0, 2.0]) == pytest.approx(6.0)
    assert m.total_variation([5.0]) == 0.0


def test_settling_time_band_and_edge_cases():
    t = np.arange(6.0)
    e = [1.0, 0.5, 0.01, 0.03, 0.01, 0.0]
    # Last sample outside 0.02 is t = 3, so it stays inside from t = 4 on.
    assert m.settling_time(t, e, band=0.02, min_dwell=1.0) == pytest.approx(4.0)
    assert m.settling_time(t, e, band=0.05) == pytest.approx(2.0)
    # Inside only from t = 4 to the end at 5: too short for a 1.5 s dwell.
    assert m.settling_time(t, e, band=0.02, min_dwell=1.5) is None
    assert m.settling_time(t, e, band=0.02, min_dwell=1.5, end=5.5) == pytest.approx(4.0)
    assert m.settling_time(t, [0.0] * 6, band=0.02) == 0.0
    assert m.settling_time(t, [0.0] * 5 + [0.1], band=0.02) is None
    assert m.settling_time(t, [0.0] * 5 + [math.nan], band=0.02) is None
    # Measured from the window's own start.
    assert m.settling_time(t + 10.0, e, band=0.02) == pytest.approx(4.0)
    with pytest.raises(ValueError, match="band"):
        m.settling_time(t, e, band=0.0)
    with pytest.raises(ValueError, match="min_dwell"):
        m.settling_time(t, e, min_dwell=-1.0)


@pytest.mark.parametrize("a_low, a_high, share", [
    (1.0, 0.0, 0.0), (0.0, 1.0, 1.0), (1.0, 1.0, 0.5), (1.0, 2.0, 0.8)])
def test_high_frequency_share_of_two_cosines(a_low, a_high, share):
    t = np.arange(2000) * 1e-3  # 2 s: whole periods of 1 Hz and 50 Hz
    u = 3.0 + a_low * np.cos(2 * np.pi * t) + a_high * np.cos(2 * np.pi * 50 * t)
    assert m.high_frequency_share(t, u, cutoff_hz=10.0) == pytest.approx(share, abs=1e-3)


def test_high_frequency_share_ignores_a_ramp_and_flags_no_power():
    t = np.arange(1000) * 1e-3
    u = 5.0 * t + np.cos(2 * np.pi * 100 * t)
    assert m.high_frequency_share(t, u) == pytest.approx(1.0, abs=1e-3)
    assert math.isnan(m.high_frequency_share(t, 2.0 + 0.0 * t))


def _synthetic_run():
    t = np.round(np.arange(0.0, 4.0 + 5e-4, 1e-3), 9)
    # Error 1 rad until 1 s, then 0; 0.5 rad again from 2.5 s to 3 s; torque a 0/1 square
    # wave flipping every sample after the event at 2 s.
    e = np.where(t < 1.0, 1.0, 0.0) + np.where((t >= 2.5) & (t < 3.0), 0.5, 0.0)
    u = np.where(t >= 2.0, (np.arange(t.size) % 2).astype(float), 0.0)
    q1 = 0.1 + 0.5 * np.sin(t)
    return {"time": t, "signals": {"controller.e": e, "controller.tau1_cmd": u,
                                   "plant.q1": q1}, "status": "ok"}


SCENARIO = {"components": {"controller": {"parameters": {"mode": 3}}},
            "events": [{"time": 2.0, "set": {"plant.payload_mass": 2.5}}]}


def test_compute_metrics_windows_by_hand():
    run = _synthetic_run()
    out = m.compute_metrics(run, SCENARIO)
    assert out["controlled_joint"] == 3
    assert list(out["windows"]) == ["whole", "before_2s", "after_2s"]
    whole, before, after = (out["windows"][k] for k in ("whole", "before_2s", "after_2s"))
    assert (before["start"], before["end"], after["start"], after["end"]) == (
        0.0, 2.0, 2.0, 4.0)
    assert before["max_abs_error"] == 1.0 and after["max_abs_error"] == 0.5
    assert before["settling_time"] == pytest.approx(1.0)
    assert after["settling_time"] == pytest.approx(1.0)  # back inside at 3 s
    assert whole["settling_time"] == pytest.approx(3.0)
    # 1000 samples of e = 1 out of 2000 before the event.
    assert before["rms_error"] == pytest.approx(math.sqrt(0.5))
    assert whole["iae"] == pytest.approx(1.0 + 0.25, abs=2e-3)
    # 2001 samples from 2 s alternating 0/1: 2000 unit jumps, plus the 0 -> 0 join.
    assert after["tv_u"] == pytest.approx(2000.0)
    assert before["tv_u"] == 0.0 and before["max_abs_u"] == 0.0
    assert after["hf_share_u"] > 0.99
    assert out["q1_drift"] == pytest.approx(0.5, abs=1e-6)  # sin reaches 1 at pi/2 < 4 s


def test_compute_metrics_without_events_and_error_from_reference():
    run = _synthetic_run()
    run["signals"] = {"controller.tau1_cmd": run["signals"]["controller.tau1_cmd"],
                      "plant.q2": run["time"] * 0 + 1.0,
                      "controller.q_ref": run["time"] * 0 + 0.75}
    scenario = {"components": {"controller": {"parameters": {"mode": 2}}}}
    out = m.compute_metrics(run, scenario)
    assert list(out["windows"]) == ["whole"]
    assert out["windows"]["whole"]["rms_error"] == pytest.approx(0.25)
    assert out["q1_drift"] is None and out["drift"] == {"q2": 0.0}
    with pytest.raises(ValueError, match="plant.q3"):
        m.compute_metrics(run, SCENARIO)


def test_windows_for_several_events():
    assert m.windows(0.0, 10.0, [8.0, 3.0, 20.0]) == [
        ("0s-3s", 0.0, 3.0), ("3s-8s", 3.0, 8.0), ("8s-10s", 8.0, 10.0)]


def test_write_metrics_json_with_nan_as_null(tmp_path):
    path = m.write_metrics({"a": math.nan, "b": [1.0, math.inf], "c": {"d": 2}}, tmp_path)
    assert json.loads(path.read_text()) == {"a": None, "b": [1.0, None], "c": {"d": 2}}
    assert not list(tmp_path.glob(".*partial"))


def test_a_run_without_samples_has_undefined_metrics():
    empty = {"time": [], "signals": {"controller.e": [], "controller.tau1_cmd": [],
                                     "plant.q1": []}, "status": "failed"}
    out = m.compute_metrics(empty, SCENARIO)
    whole = out["windows"]["whole"]
    assert out["status"] == "failed" and list(out["windows"]) == ["whole"]
    assert math.isnan(whole["rms_error"]) and whole["settling_time"] is None
    assert out["q1_drift"] is None
