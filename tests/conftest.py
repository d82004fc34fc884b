"""Shared fixtures: one build of every FMU for the whole session, temporary files kept in
the session's folder, and the test helpers of ``tests/support`` importable as
``support.*``."""

import multiprocessing.util
import os
import sys
import tempfile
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


@pytest.fixture(scope="session", autouse=True)
def temporary_files_in_the_session_folder(tmp_path_factory):
    """Every temporary file of the session (unzipped FMUs, Dask scratch space, FMU bundles,
    subprocesses' temporary files) goes under pytest's temporary folder, which pytest
    removes: a test run leaves nothing in the system's temporary folder."""
    # multiprocessing's own folder (removed by its exit handler, after pytest's cleanup) is
    # made first, where it can still find it at exit.
    multiprocessing.util.get_temp_dir()
    folder = tmp_path_factory.mktemp("tmp")
    saved = os.environ.get("TMPDIR"), tempfile.tempdir
    os.environ["TMPDIR"] = tempfile.tempdir = str(folder)
    yield folder
    if saved[0] is None:
        os.environ.pop("TMPDIR", None)
    else:
        os.environ["TMPDIR"] = saved[0]
    tempfile.tempdir = saved[1]


# Extra compiler flags of the session's native FMUs: tests/native/test_sanitizers.py runs the
# native tests again in a process whose FMUs are built with the sanitizers.
NATIVE_CFLAGS = tuple(os.environ.get("PASSIVE_ARM_NATIVE_CFLAGS", "").split())


@pytest.fixture(scope="session")
def native_fmu_paths(fmu_dir) -> dict[str, dict[str, Path]]:
    """FMI version -> model identifier -> native FMU of the session's build (skipped
    without a C compiler)."""
    from passive_arm.fmus.native_build import FMI_VERSIONS, build_all_native, compiler

    if compiler() is None:
        pytest.skip("no C compiler: the native FMUs cannot be built")
    return {version: build_all_native(fmu_dir, version, extra_cflags=NATIVE_CFLAGS)
            for version in FMI_VERSIONS}
