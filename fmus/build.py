"""Build every passive-arm FMU from source.

Each model is a module ``fmus/models/<name>.py`` holding its FMU class (named as the model
identifier), with ``<name>.md`` (shipped as the FMU's documentation) and ``<name>_ref.csv``
(its default experiment's result, compared against by the tests) beside it.

An FMU carries its own copy of everything it runs: the ``plant`` and ``controller`` cores,
the framework and its model module, under a package name unique to that FMU's sources
(:func:`package_name`, e.g. ``passive_arm_fmu_PassiveArm_1f0c...``), plus pythonfmu (as
pythonfmu's own builder embeds it) and a ``requirements.txt`` of its runtime packages. The
copied code imports itself relatively, so two FMUs (of one build or of two), or one of ours
beside anyone else's pythonfmu FMU, never share or shadow each other's modules in a host.

A build is skipped when the FMU exists and the hash of every source that goes into it is
unchanged. The up-to-date check reads and hashes files only: it imports no model (the model
identifier is read from the module's syntax tree).
"""

from __future__ import annotations

import ast
import hashlib
import importlib
import json
import shutil
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree.ElementTree import tostring

from .. import controller, plant

FMUS_DIR = Path(__file__).parent
MODELS_DIR = FMUS_DIR / "models"
STAMP_FILE = "build-stamps.json"
PACKAGE_PREFIX = "passive_arm_fmu"
# Framework files every FMU carries, relative to fmus/.
FRAMEWORK_FILES = ("__init__.py", "framework.py", "models/__init__.py")
# Base classes of the framework a model class derives from (the model identifier is the
# name of the one class of its module deriving from one of them).
SLAVE_BASES = ("CoreSlave", "ActuatorSlave", "SensorSlave")


@dataclass(frozen=True)
class SourceTree:
    """The folders an FMU's code is copied from: the cores and the FMU framework.

    The default is the installed package; a test can build from a modified copy.
    """

    plant: Path
    controller: Path
    fmus: Path

    @classmethod
    def installed(cls) -> "SourceTree":
        return cls(Path(plant.__path__[0]), Path(controller.__path__[0]), FMUS_DIR)


@dataclass(frozen=True)
class ModelSource:
    """Where one model's sources are: its module and, beside it, its readme and reference."""

    module: Path

    @property
    def name(self) -> str:
        return self.module.stem

    @property
    def readme(self) -> Path:
        return self.module.with_suffix(".md")

    @property
    def reference(self) -> Path:
        return self.module.with_name(f"{self.name}_ref.csv")

    @property
    def model_identifier(self) -> str:
        return model_identifier(self.module)


def model_identifier(module: Path) -> str:
    """The name of the module's one class deriving from a framework slave class, read from
    its syntax tree (nothing is imported)."""
    tree = ast.parse(Path(module).read_text(), filename=str(module))
    names = [node.name for node in tree.body if isinstance(node, ast.ClassDef)
             and any((getattr(base, "id", None) or getattr(base, "attr", None))
                     in SLAVE_BASES for base in node.bases)]
    if len(names) != 1:
        raise ValueError(f"{module}: expected one class deriving from {SLAVE_BASES}, "
                         f"found {names or 'none'}")
    return names[0]


def discover_models(models_dir: Path = MODELS_DIR) -> list[ModelSource]:
    """All models under ``models_dir``, sorted by module name."""
    return [ModelSource(p) for p in sorted(Path(models_dir).glob("*.py"))
            if p.name != "__init__.py"]


def _core_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*.py") if "__pycache__" not in p.parts)


def _copied_files(model: ModelSource, tree: SourceTree) -> list[tuple[Path, str]]:
    """(source file, path inside the FMU's package) of every file of the model's copy."""
    files = [(tree.fmus / name, f"fmus/{name}") for name in FRAMEWORK_FILES]
    files.append((model.module, f"fmus/models/{model.name}.py"))
    for folder, prefix in ((tree.plant, "plant"), (tree.controller, "controller")):
        files.extend((p, f"{prefix}/{p.relative_to(folder).as_posix()}")
                     for p in _core_files(folder))
    return files


def source_hash(model: ModelSource, tree: SourceTree | None = None) -> str:
    """SHA-256 over every file that goes into the model's FMU, this build procedure and the
    pythonfmu version."""
    tree = tree or SourceTree.installed()
    digest = hashlib.sha256(metadata.version("pythonfmu").encode())
    digest.update(Path(__file__).read_bytes())
    for path, arcname in _copied_files(model, tree):
        digest.update(arcname.encode())
        digest.update(path.read_bytes())
    if model.readme.is_file():
        digest.update(model.readme.read_bytes())
    return digest.hexdigest()


def package_name(identifier: str, digest: str) -> str:
    """The import name of an FMU's copy of the code: unique to the model and its sources."""
    return f"{PACKAGE_PREFIX}_{identifier}_{digest[:16]}"


def entry_module(package: str) -> str:
    """The module an FMU's ``slavemodule.txt`` names (beside its package)."""
    return f"{package}_slave"


def _stage(model: ModelSource, tree: SourceTree, resources: Path, package: str) -> None:
    root = resources / package
    for source, arcname in _copied_files(model, tree):
        target = root / arcname
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source, target)
    (root / "__init__.py").write_text(
        f'"""passive-arm code of the {model.model_identifier} FMU: a relocatable copy of '
        'passive_arm.plant, passive_arm.controller and the FMU framework."""\n')
    # pythonfmu's wrapper reads resources/<slavemodule>.py, imports it as a top-level module
    # and takes the model class from it: a module naming the class in the copy.
    (resources / f"{entry_module(package)}.py").write_text(
        f'"""The module pythonfmu loads for the {model.model_identifier} FMU; its code is the '
        f'package {package}."""\n\n'
        f"from {package}.fmus.framework import hold_entry_namespace\n"
        f"from {package}.fmus.models.{model.name} import {model.model_identifier}  # noqa: F401\n"
        "\nhold_entry_namespace(globals())\n")
    embedded = resources / "pythonfmu"
    embedded.mkdir()
    for source in _installed_pythonfmu().glob("*.py"):
        shutil.copy2(source, embedded / source.name)


def _describe(resources: Path, package: str, identifier: str) -> tuple[bytes, str]:
    """modelDescription.xml and requirements.txt of the staged model, from its own class
    (imported from the staging folder, then forgotten again)."""
    # Imported before the staging folder joins sys.path, so the copy there is never loaded.
    import pythonfmu  # noqa: F401

    entry = entry_module(package)
    sys.path.insert(0, str(resources))
    try:
        model_class = getattr(importlib.import_module(entry), identifier)
        instance = model_class(instance_name="dummyInstance", resources=str(resources))
        xml = instance.to_xml()
        requirements = "\n".join(model_class.runtime_requirements) + "\n"
    finally:
        sys.path.remove(str(resources))
        for name in [n for n in sys.modules
                     if n in (package, entry) or n.startswith(package + ".")]:
            del sys.modules[name]
    return parseString(tostring(xml, "UTF-8")).toprettyxml(encoding="UTF-8"), requirements


def _installed_pythonfmu() -> Path:
    """The installed pythonfmu package folder.

    From the distribution, not the imported module: once a Python FMU has run in this
    process, ``pythonfmu`` is the copy in that FMU's resources folder, which holds no
    binaries (a build after a run wrote FMUs without any)."""
    return Path(metadata.distribution("pythonfmu").locate_file("pythonfmu"))


def _wrapper_binaries() -> list[tuple[Path, str]]:
    """pythonfmu's prebuilt FMI wrapper libraries: (file, platform folder)."""
    root = _installed_pythonfmu() / "resources" / "binaries"
    return [(p, p.parent.relative_to(root).as_posix()) for p in sorted(root.rglob("*"))
            if p.suffix in (".so", ".dll", ".dylib")]


def build_fmu(model: ModelSource, out_dir: Path, tree: SourceTree | None = None) -> Path:
    """Build one model's FMU into ``out_dir`` (always), returning its path."""
    tree = tree or SourceTree.installed()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    identifier = model.model_identifier
    package = package_name(identifier, source_hash(model, tree))
    with tempfile.TemporaryDirectory(prefix="passive_arm_build_") as staging:
        resources = Path(staging) / "resources"
        _stage(model, tree, resources, package)
        description, requirements = _describe(resources, package, identifier)
        (resources / "requirements.txt").write_text(requirements)
        (resources / "slavemodule.txt").write_text(entry_module(package))
        target = out_dir / f"{identifier}.fmu"
        # Written to a temporary name and renamed, so an interrupted build leaves no
        # half-written FMU behind.
        partial = out_dir / f".{identifier}.fmu.partial"
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("modelDescription.xml", description)
            for path in sorted(resources.rglob("*")):
                if path.is_file() and "__pycache__" not in path.parts:
                    archive.write(path, f"resources/{path.relative_to(resources).as_posix()}")
            for library, platform in _wrapper_binaries():
                archive.write(library, f"binaries/{platform}/{identifier}{library.suffix}")
            if model.readme.is_file():
                archive.write(model.readme, "documentation/README.md")
        partial.replace(target)
    return target


def build_all(out_dir: Path, force: bool = False, names: list[str] | None = None,
              tree: SourceTree | None = None, rebuilt: list | None = None) -> dict[str, Path]:
    """Build every model (or those named) whose sources changed since the last build; the
    identifiers rebuilt are appended to ``rebuilt``.

    Returns
    -------
    dict
        Model identifier -> FMU path, for every model asked for.
    """
    tree = tree or SourceTree.installed()
    return build_stale(Path(out_dir), discover_models(tree.fmus / "models"), names,
                       lambda model: source_hash(model, tree),
                       lambda model, out: build_fmu(model, out, tree), force, rebuilt)


def build_stale(out_dir: Path, models, names, digest_of, build_one, force: bool = False,
                rebuilt: list | None = None) -> dict[str, Path]:
    """Build into ``out_dir`` each of ``models`` (or those ``names``) whose digest differs
    from the one stamped at its last build, or whose FMU is missing; model identifier ->
    FMU path. ``digest_of(model)`` hashes its sources, ``build_one(model, out_dir)`` builds
    it; the stamps file is rewritten after each build, so an interrupted build keeps the
    others' stamps."""
    out_dir.mkdir(parents=True, exist_ok=True)
    stamp_path = out_dir / STAMP_FILE
    stamps = json.loads(stamp_path.read_text()) if stamp_path.is_file() else {}
    models = {m.model_identifier: m for m in models}
    if names is not None:
        unknown = sorted(set(names) - set(models))
        if unknown:
            raise ValueError(f"unknown FMU model(s) {unknown}; known: {sorted(models)}")
        models = {n: models[n] for n in names}
    paths = {}
    for name, model in models.items():
        target = out_dir / f"{name}.fmu"
        digest = digest_of(model)
        if force or stamps.get(name) != digest or not target.is_file():
            build_one(model, out_dir)
            stamps[name] = digest
            partial = stamp_path.with_suffix(".partial")
            partial.write_text(json.dumps(stamps, indent=1, sort_keys=True))
            partial.replace(stamp_path)
            if rebuilt is not None:
                rebuilt.append(name)
        paths[name] = target
    return paths
