"""Every FMU reproduces the reference result of its default experiment."""

import pytest

from passive_arm.fmus.build import discover_models
from passive_arm.devtools.references import compare, simulate_default

MODELS = discover_models()


@pytest.mark.parametrize("model", MODELS, ids=[m.name for m in MODELS])
def test_default_experiment_matches_reference(model, fmu_paths):
    assert model.readme.is_file(), f"{model.module} has no readme {model.readme.name}"
    assert model.reference.is_file(), f"{model.module} has no reference {model.reference.name}"
    result = simulate_default(fmu_paths[model.model_identifier])
    assert compare(result, model.reference) == []
