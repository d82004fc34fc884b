"""Build every passive-arm FMU from source.

Each model lives in ``fmus/models/<name>/`` as ``fmu_<name>.py`` (the slave class, named as
the model identifier), ``README.md`` (shipped as the FMU's documentation) and
``reference.csv`` (its default experiment's result, compared against by the tests).

An FMU carries its own copy of everything it runs: the model script, this framework, the
``plant`` and ``controller`` cores, and a ``requirements.txt`` of its runtime packages, so it
needs nothing of this repository at run time. A build is skipped when the FMU exists and
the hash of every source that goes into it is unchanged.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import controller
import plant
import pythonfmu
from pythonfmu.builder import FmuBuilder, get_model_class

import fmus

MODELS_DIR = Path(__file__).parent / "models"
FRAMEWORK_FILES = (Path(fmus.__file__), Path(__file__).parent / "framework.py")
CORE_PACKAGES = (Path(plant.__file__).parent, Path(controller.__file__).parent)
STAMP_FILE = "build-stamps.json"


@dataclass(frozen=True)
class ModelSource:
    """Where one model's sources are."""

    folder: Path

    @property
    def script(self) -> Path:
        return self.folder / f"fmu_{self.folder.name}.py"

    @property
    def readme(self) -> Path:
        return self.folder / "README.md"

    @property
    def reference(self) -> Path:
        return self.folder / "reference.csv"

    @property
    def model_identifier(self) -> str:
        return _model_class(self.script).__name__


def discover_models(models_dir: Path = MODELS_DIR) -> list[ModelSource]:
    """All models under ``models_dir``, sorted by folder name."""
    return [ModelSource(f) for f in sorted(models_dir.iterdir())
            if (f / f"fmu_{f.name}.py").is_file()]


def _model_class(script: Path):
    import sys

    if str(script.parent) not in sys.path:
        sys.path.insert(0, str(script.parent))
    return get_model_class(script)


def _source_files(model: ModelSource) -> list[Path]:
    files = [model.script, *FRAMEWORK_FILES]
    if model.readme.is_file():
        files.append(model.readme)
    for package in CORE_PACKAGES:
        files.extend(sorted(p for p in package.rglob("*")
                            if p.is_file() and "__pycache__" not in p.parts))
    return files


def source_hash(model: ModelSource) -> str:
    """SHA-256 over every file that goes into the model's FMU and the pythonfmu version."""
    digest = hashlib.sha256(pythonfmu.__version__.encode())
    for path in _source_files(model):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _ignore_caches(_folder, names):
    return [n for n in names if n == "__pycache__" or n.endswith(".pyc")]


def build_fmu(model: ModelSource, out_dir: Path) -> Path:
    """Build one model's FMU into ``out_dir`` (always), returning its path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    model_class = _model_class(model.script)
    with tempfile.TemporaryDirectory(prefix="passive_arm_build_") as staging:
        staging = Path(staging)
        framework = staging / "fmus"
        framework.mkdir()
        for path in FRAMEWORK_FILES:
            shutil.copy2(path, framework / path.name)
        project_files = [framework]
        for package in CORE_PACKAGES:
            shutil.copytree(package, staging / package.name, ignore=_ignore_caches)
            project_files.append(staging / package.name)
        requirements = staging / "requirements.txt"
        requirements.write_text("\n".join(model_class.runtime_requirements) + "\n")
        project_files.append(requirements)
        documentation = None
        if model.readme.is_file():
            documentation = staging / "documentation"
            documentation.mkdir()
            shutil.copy2(model.readme, documentation / "README.md")
        # Built to a temporary name and renamed, so an interrupted build leaves no
        # half-written FMU behind.
        target = out_dir / f"{model_class.__name__}.fmu"
        partial = out_dir / f".{model_class.__name__}.fmu.partial"
        built = FmuBuilder.build_FMU(model.script, dest=staging / "out",
                                     project_files=project_files,
                                     documentation_folder=documentation,
                                     canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        shutil.copy2(built, partial)
        partial.replace(target)
    return target


def build_all(out_dir: Path, force: bool = False, names: list[str] | None = None
              ) -> dict[str, Path]:
    """Build every model (or those named) whose sources changed since the last build.

    Returns
    -------
    dict
        Model identifier -> FMU path, for every model asked for.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stamp_path = out_dir / STAMP_FILE
    stamps = json.loads(stamp_path.read_text()) if stamp_path.is_file() else {}
    models = {m.model_identifier: m for m in discover_models()}
    if names is not None:
        unknown = sorted(set(names) - set(models))
        if unknown:
            raise ValueError(f"unknown FMU model(s) {unknown}; known: {sorted(models)}")
        models = {n: models[n] for n in names}
    paths = {}
    for name, model in models.items():
        target = out_dir / f"{name}.fmu"
        digest = source_hash(model)
        if force or stamps.get(name) != digest or not target.is_file():
            build_fmu(model, out_dir)
            stamps[name] = digest
            partial = stamp_path.with_suffix(".partial")
            partial.write_text(json.dumps(stamps, indent=1, sort_keys=True))
            partial.replace(stamp_path)
        paths[name] = target
    return paths


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("passive-arm-out/fmus"))
    parser.add_argument("--force", action="store_true")
    args = parser.parse_args(argv)
    for name, path in build_all(args.out, force=args.force).items():
        print(f"{name}: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
