"""``passive-arm actuators``: every controller with every actuator, and the report."""

import re

import pytest

from passive_arm.cli import main
from passive_arm.studies.actuators import VARIANTS

pytestmark = pytest.mark.slow


def test_actuators_command_writes_the_comparison_report(fmu_dir, tmp_path):
    assert main(["actuators", "--out", str(tmp_path), "--fmus", str(fmu_dir),
                 "--stop-time", "0.3", "--quiet"]) == 0
    text = (tmp_path / "report.md").read_text()
    for controller in ("CSMC", "AFSC"):
        for actuator in ("direct", "ideal", "torque_loop", "dc_motor"):
            assert re.search(rf"\| {controller} \| {actuator} \| (tracked|control lost) \|",
                             text), (controller, actuator)
            assert (tmp_path / f"paper-{controller.lower()}-{actuator}" / "results.csv").is_file()
    assert "phase margin (deg)" in text and "## Findings (computed)" in text
    for _controller, _scenario, key, _overrides, what in VARIANTS:
        assert what in text
        assert any(p.name.endswith(f"-dc_motor-{key}") for p in tmp_path.iterdir())
    for figure in ("csmc_actuators.png", "afsc_actuators_zoom.png"):
        assert (tmp_path / figure).is_file()
