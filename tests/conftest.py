"""Shared fixtures: one build of every FMU for the whole session, and the test helpers of
``tests/support`` importable as ``support.*``."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from passive_arm.fmus.build import build_all  # noqa: E402


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """A folder with every FMU of this repository, built once per session."""
    folder = tmp_path_factory.mktemp("fmus")
    build_all(folder)
    return folder


@pytest.fixture(scope="session")
def fmu_paths(fmu_dir) -> dict[str, Path]:
    """Model identifier -> FMU file of the session's build."""
    return build_all(fmu_dir)
