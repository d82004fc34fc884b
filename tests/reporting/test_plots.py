"""Figures and the animation from synthetic runs: the right files, valid images."""

import numpy as np
import pytest
from PIL import Image

from passive_arm.reporting import animation, plots

SCENARIO = {"experiment": {"name": "synthetic"},
            "components": {"plant": {"parameters": {"l1": 1.0, "l2": 1.0, "l3": 1.0,
                                                    "m3": 0.5},
                                     "start": {"payload_mass": 0.0}},
                           "controller": {"parameters": {"mode": 3}}},
            "events": [{"time": 0.5, "set": {"plant.payload_mass": 2.0}}]}


def synthetic_run(adaptive=True, status="ok", n=1001):
    t = np.linspace(0.0, 1.0, n)
    sig = {"plant.q1": 0.3 * t, "plant.q2": 0.0 * t, "plant.q3": np.sin(t),
           "controller.q_ref": np.sin(t) - np.exp(-5 * t), "controller.e": np.exp(-5 * t),
           "controller.S": np.exp(-5 * t), "controller.tau1_cmd": np.sign(np.sin(300 * t)),
           "controller.brake2_cmd": np.ones(n), "controller.brake3_cmd": np.zeros(n)}
    for i in range(1, 6):
        sig[f"controller.theta_{i}"] = (i * t) if adaptive else 0.0 * t
    return {"time": t, "signals": sig, "status": status, "scenario": SCENARIO}


def _valid_png(path):
    with Image.open(path) as im:
        assert im.format == "PNG" and im.size[0] > 300 and im.size[1] > 200


def test_write_figures_paper_forms(tmp_path):
    paths = plots.write_figures(synthetic_run(), tmp_path, label="AFSC")
    assert [p.name for p in paths] == ["tracking.png", "torque.png", "sliding_surface.png",
                                       "tracking_error.png", "theta.png",
                                       "internal_joints.png"]
    for p in paths:
        _valid_png(p)
    assert not list(tmp_path.glob(".*partial"))


def test_no_theta_figure_for_a_non_adaptive_law_and_missing_signals_skipped(tmp_path):
    run = synthetic_run(adaptive=False)
    del run["signals"]["controller.S"]
    names = [p.name for p in plots.write_figures(run, tmp_path)]
    assert "theta.png" not in names and "sliding_surface.png" not in names
    assert "tracking.png" in names


def test_overlays_one_file_per_quantity(tmp_path):
    runs = {"CSMC": synthetic_run(adaptive=False), "AFSC": synthetic_run(),
            "broken": synthetic_run(status="failed", n=400)}
    paths = plots.write_overlays(runs, tmp_path)
    assert {p.name for p in paths} == {
        "overlay_tracking.png", "overlay_tracking_error.png", "overlay_abs_error_log.png",
        "overlay_torque.png", "overlay_torque_zoom.png", "overlay_sliding_surface.png",
        "overlay_joint1.png"}
    for p in paths:
        _valid_png(p)


def test_animation_frames_brakes_and_payload(tmp_path):
    run = synthetic_run()
    path = animation.write_animation(run, tmp_path / "arm.gif", label="AFSC", fps=10)
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 11  # 1 s at 10 frames/s, both ends
    assert not list(tmp_path.glob(".*partial*"))
    mass = animation.tip_mass(SCENARIO, np.array([0.0, 0.49, 0.5, 1.0]))
    assert mass.tolist() == [0.5, 0.5, 2.5, 2.5]
    points = animation.joint_points([0.0], [np.pi / 2], [0.0], 1.0, 1.0, 1.0)
    assert points[0] == pytest.approx(np.array([[0, 0], [1, 0], [1, 1], [1, 2]]))


def test_animation_needs_the_joint_angles(tmp_path):
    run = synthetic_run()
    del run["signals"]["plant.q2"]
    with pytest.raises(ValueError, match="plant.q2"):
        animation.write_animation(run, tmp_path / "arm.gif")


def test_point_to_point_figures_show_every_joint_and_the_brakes(tmp_path):
    run = synthetic_run(adaptive=False)
    run["scenario"] = {**SCENARIO, "components": {
        **SCENARIO["components"], "controller": {"parameters": {"mode": 0, "target_q1": 0.5}}}}
    run["signals"]["controller.brake3_cmd"] = (run["time"] > 0.5).astype(float)
    names = [p.name for p in plots.write_figures(run, tmp_path)]
    assert "tracking.png" in names and "brakes.png" in names
    assert "internal_joints.png" not in names
