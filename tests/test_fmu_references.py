"""Every FMU reproduces the reference result of its default experiment."""

import pytest

from fmus.build import build_fmu, discover_models
from orchestration.references import compare, simulate_default

MODELS = discover_models()


@pytest.mark.parametrize("model", MODELS, ids=[m.folder.name for m in MODELS])
def test_default_experiment_matches_reference(model, tmp_path):
    assert model.readme.is_file(), f"{model.folder} has no README.md"
    assert model.reference.is_file(), f"{model.folder} has no reference.csv"
    result = simulate_default(build_fmu(model, tmp_path))
    assert compare(result, model.reference) == []
