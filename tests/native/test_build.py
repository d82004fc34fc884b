"""Building the native FMUs: without a C compiler the build says so in one line and the
Python FMUs still work; a native run then stops with that line; a rebuilt source is
noticed and a compile error is named."""

import pytest

from passive_arm.cli import main
from passive_arm.fmus.native_build import NativeBuildError, build_all_native, compile_binary


def test_without_a_compiler_build_says_so_and_builds_the_python_fmus(tmp_path, monkeypatch,
                                                                      capsys):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    assert main(["build", "--out", str(tmp_path / "fmus")]) == 0
    captured = capsys.readouterr()
    note = captured.err.strip()
    assert len(note.splitlines()) == 1
    assert "native FMUs skipped, no C compiler found (set CC or install cc)" in note
    assert "PassiveArm (Python, FMI 2.0)" in captured.out and "(native, FMI" not in captured.out
    assert (tmp_path / "fmus" / "PassiveArm.fmu").is_file()
    assert not (tmp_path / "fmus" / "native-fmi2").exists()
    monkeypatch.chdir(tmp_path)
    code = main(["run", "paper_afsc", "--set", "implementation=native", "--fmu-dir",
                 str(tmp_path / "fmus")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert "native FMUs need a C compiler: none found" in err


def test_a_stale_native_fmu_is_rebuilt_and_a_current_one_kept(tmp_path, native_fmu_paths):
    rebuilt = []
    build_all_native(tmp_path, "2.0", names=["IdealActuator"], rebuilt=rebuilt)
    build_all_native(tmp_path, "2.0", names=["IdealActuator"], rebuilt=rebuilt)
    assert rebuilt == ["IdealActuator"]
    build_all_native(tmp_path, "2.0", names=["IdealActuator"], rebuilt=rebuilt,
                     extra_cflags=("-O1",))
    assert rebuilt == ["IdealActuator", "IdealActuator"]


def test_a_compile_error_is_named(tmp_path):
    (tmp_path / "broken.c").write_text("int broken( {\n")
    with pytest.raises(NativeBuildError, match="(?s)compiling broken.so failed:.*broken.c:1"):
        compile_binary(tmp_path, ["broken.c"], tmp_path / "out" / "broken.so")


def test_the_platform_folders_are_the_ones_fmpy_looks_for():
    import fmpy

    from passive_arm.fmus.native_build import platform_folder

    assert platform_folder("2.0") == fmpy.platform
    assert platform_folder("3.0") == fmpy.platform_tuple
