"""The native tests again, against FMUs compiled with AddressSanitizer and
UndefinedBehaviorSanitizer: a fresh pytest process (its native FMUs built with the
sanitizers through the session fixture, the sanitizer runtime preloaded) runs tests/native
and a seeded FMI call-sequence fuzzer on every native FMU; any memory error or undefined
behaviour aborts that process."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

SANITIZE = "-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
NATIVE_TESTS = Path(__file__).parent
DRIVER = NATIVE_TESTS.parent / "support" / "host_driver.py"
FUZZ_SEEDS = 3

pytestmark = [pytest.mark.slow, pytest.mark.skipif(
    not sys.platform.startswith("linux") or shutil.which("gcc") is None,
    reason="needs Linux and gcc with the sanitizer runtimes")]


def _runtime() -> str:
    """The ASan runtime, and libstdc++ before anything loads C++ code that throws (ASan's
    __cxa_throw interceptor needs the real one at start-up: scipy's C++ parts abort
    without it)."""
    paths = [subprocess.run(["gcc", f"-print-file-name={name}"], capture_output=True,
                            text=True).stdout.strip() for name in ("libasan.so",
                                                                   "libstdc++.so")]
    if not all(Path(p).is_file() for p in paths):
        pytest.skip("gcc has no libasan")
    return " ".join(paths)


def _environment(**extra) -> dict:
    # Python's own allocations are not ours to judge (leaks at exit), the FMUs' are: every
    # ASan error report still aborts, and UBSan's do too (-fno-sanitize-recover).
    return {**os.environ, "LD_PRELOAD": _runtime(), "PYTHONMALLOC": "malloc",
            "ASAN_OPTIONS": "detect_leaks=0:abort_on_error=1",
            "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1", **extra}


def test_a_sanitized_build_catches_a_heap_overflow(tmp_path):
    """The harness can fail: an out-of-bounds write in a library built the same way aborts
    the process with ASan's report."""
    source = tmp_path / "overflow.c"
    source.write_text("#include <stdlib.h>\nint overflow(int n) { int *a = malloc(4 * n); "
                      "a[n] = 1; int v = a[0]; free(a); return v; }\n")
    library = tmp_path / "liboverflow.so"
    subprocess.run(["gcc", "-shared", "-fPIC", *SANITIZE.split(), "-o", str(library),
                    str(source)], check=True)
    run = subprocess.run([sys.executable, "-c", f"import ctypes; ctypes.CDLL({str(library)!r})"
                          ".overflow(4)"], capture_output=True, text=True,
                         env=_environment(), timeout=120)
    assert run.returncode != 0
    assert "heap-buffer-overflow" in run.stderr


# The whole 24 s studies (test_studies_equal.py) run the code paths the model tests run,
# for minutes under the sanitizers; a binary rebuilt by CMake has no sanitizer flags.
NOT_SANITIZED = ("test_sanitizers.py", "test_studies_equal.py")
NOT_SANITIZED_TESTS = (
    "test_hosts.py::test_a_binary_rebuilt_from_sources_gives_the_same_results",)


@pytest.mark.timeout(1200)
def test_the_native_tests_pass_under_the_sanitizers(tmp_path):
    # (--deselect takes node ids relative to the rootdir: the run starts there.)
    root = NATIVE_TESTS.parents[1]
    here = NATIVE_TESTS.relative_to(root).as_posix()
    options = [*(f"--ignore={NATIVE_TESTS / name}" for name in NOT_SANITIZED),
               *(f"--deselect={here}/{node}" for node in NOT_SANITIZED_TESTS)]
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
         "--basetemp", str(tmp_path / "session"), here, *options], cwd=root,
        capture_output=True, text=True, timeout=1100,
        env=_environment(PASSIVE_ARM_NATIVE_CFLAGS=SANITIZE))
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert " passed" in run.stdout and "AddressSanitizer" not in run.stderr
    assert f"{2 * len(NOT_SANITIZED_TESTS)} deselected" in run.stdout  # (one per FMI version)


def test_random_fmi_call_sequences_are_clean_under_the_sanitizers(tmp_path):
    from passive_arm.fmus.native_build import build_all_native

    paths = build_all_native(tmp_path / "fmus", "2.0", extra_cflags=SANITIZE.split())
    for name, path in sorted(paths.items()):
        for seed in range(FUZZ_SEEDS):
            run = subprocess.run([sys.executable, str(DRIVER), "fuzz", str(path), str(seed),
                                  "400"], capture_output=True, text=True, timeout=300,
                                 env=_environment())
            assert run.returncode == 0, f"{name} seed {seed}: {run.stderr[-3000:]}"
