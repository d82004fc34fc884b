"""Every FMU model's readme lists its variables as its declarations give them."""

import pytest

from passive_arm.devtools.model_docs import generated
from passive_arm.fmus.build import discover_models

MODELS = discover_models()


@pytest.mark.parametrize("model", MODELS, ids=[m.name for m in MODELS])
def test_readme_variables_table_is_generated_from_the_declarations(model):
    assert model.readme.read_text() == generated(model), (
        f"{model.readme}: run `python -m passive_arm.devtools.model_docs --update`")
