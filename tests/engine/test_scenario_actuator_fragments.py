"""The actuator is chosen by fragment name, by FMU model identifier, or by a user's file."""

import pytest

from passive_arm.engine.scenario import ACTUATOR_DIR, ScenarioError, load_scenario


def test_model_identifier_selects_the_shipped_fragment():
    by_name = load_scenario("paper_afsc", ["actuator=dc_motor"]).to_dict()
    by_model = load_scenario("paper_afsc", ["actuator=DCMotor"]).to_dict()
    assert by_model["components"] == by_name["components"]
    assert by_model["components"]["controller"]["parameters"]["output_mode"] == 1


def test_a_users_fragment_file_next_to_the_scenario(tmp_path):
    motor = (ACTUATOR_DIR / "dc_motor.toml").read_text().replace(
        "voltage_max = 48.0", "voltage_max = 24.0")
    (tmp_path / "my_24v_motor.toml").write_text(motor)
    (tmp_path / "mine.toml").write_text('extends = "paper_afsc"\n'
                                        'actuator = "my_24v_motor.toml"\n')
    scenario = load_scenario(tmp_path / "mine.toml").to_dict()
    assert scenario["components"]["actuator"]["parameters"]["voltage_max"] == 24.0
    assert "actuator.current -> controller.current" in scenario["connections"]


def test_unknown_actuator_is_named():
    with pytest.raises(ScenarioError, match="unknown actuator 'Stepper'"):
        load_scenario("paper_afsc", ["actuator=Stepper"])
    with pytest.raises(ScenarioError, match="'nowhere.toml' not found"):
        load_scenario("paper_afsc", ["actuator=nowhere.toml"])
