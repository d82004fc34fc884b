"""Who may import what, read from the sources' syntax trees (nothing is imported).

- The distribution installs one import package, ``passive_arm``.
- ``plant``, ``controller`` and ``fmus`` travel inside the FMUs: they import each other only
  relatively, never by an absolute name.
- pythonfmu only in ``fmus``; fmpy, libcosimpy and dask only in the orchestration jobs.
- No module imports the command line; no two modules import each other, directly or
  through others (function-level imports count too).
"""

import ast
import tomllib
from pathlib import Path

import pytest

import passive_arm
import passive_arm.plant

REPOSITORY = Path(__file__).parents[1]
FOLDERS = {"passive_arm": REPOSITORY / "orchestration",
           "passive_arm.plant": REPOSITORY / "plant",
           "passive_arm.controller": REPOSITORY / "controller",
           "passive_arm.fmus": REPOSITORY / "fmus"}
TRAVELLING = ("passive_arm.plant", "passive_arm.controller", "passive_arm.fmus")
ORCHESTRATION_ONLY = ("fmpy", "libcosimpy", "dask", "distributed")


def _modules() -> dict[str, Path]:
    modules = {}
    for package, folder in FOLDERS.items():
        for path in sorted(folder.rglob("*.py")):
            parts = path.relative_to(folder).with_suffix("").parts
            if parts[0] in ("plant", "controller", "fmus") and package == "passive_arm":
                continue  # (not inside orchestration/)
            name = ".".join((package, *parts)).removesuffix(".__init__")
            modules[name] = path
    return modules


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, int]]:
    """(absolute module imported, level of the import statement) of every import."""
    is_package = path.name == "__init__.py"
    here = name if is_package else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found += [(alias.name, 0) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = here
            for _ in range(node.level - 1):
                base = base.rpartition(".")[0]
            target = (f"{base}.{node.module}" if node.module else base) if node.level \
                else node.module
            found.append((target, node.level))
            # `from pkg import module` imports the module too.
            found += [(f"{target}.{alias.name}", node.level) for alias in node.names
                      if f"{target}.{alias.name}" in MODULES]
    return found


def _owner(name: str) -> str:
    return next((p for p in TRAVELLING if name == p or name.startswith(p + ".")),
                "passive_arm")


def test_the_distribution_installs_one_import_package():
    config = tomllib.loads((REPOSITORY / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert {name.split(".")[0] for name in config["packages"]} == {"passive_arm"}
    listed = set(config["packages"])
    packages = {name for name, path in MODULES.items() if path.name == "__init__.py"}
    assert packages <= listed, f"not in pyproject's package list: {packages - listed}"
    # The other entries are the data and C source folders (no Python), installed with it.
    for name in listed - packages:
        package = max((p for p in FOLDERS if name.startswith(p + ".")), key=len)
        folder = FOLDERS[package].joinpath(*name[len(package) + 1:].split("."))
        assert folder.is_dir() and not list(folder.glob("*.py")), name
    # Installed (editable or not), the one top-level name is passive_arm.
    assert passive_arm.plant.__name__ == "passive_arm.plant"


@pytest.mark.parametrize("name", [n for n in MODULES if _owner(n) != "passive_arm"])
def test_code_inside_the_fmus_imports_itself_relatively(name):
    for target, level in _imports(name, MODULES[name]):
        top = target.split(".")[0]
        assert not (level == 0 and top in ("passive_arm", "plant", "controller", "fmus",
                                           "orchestration")), \
            f"{name} imports {target} absolutely; code inside an FMU imports relatively"
        assert not target.startswith("passive_arm.") or _owner(target) != "passive_arm", \
            f"{name} imports {target}: the FMU's code cannot reach the orchestration"


@pytest.mark.parametrize("name", list(MODULES))
def test_each_layer_imports_only_what_it_may(name):
    for target, _level in _imports(name, MODULES[name]):
        top = target.split(".")[0]
        if top == "pythonfmu":
            assert name.startswith("passive_arm.fmus"), f"{name} imports pythonfmu"
        if top in ORCHESTRATION_ONLY:
            assert _owner(name) == "passive_arm", f"{name} imports {top}"
        if target == "passive_arm.cli" or target.startswith("passive_arm.cli."):
            assert name == "passive_arm.__main__", f"{name} imports the command line"


def test_no_import_cycles():
    graph = {name: {t for t, _ in _imports(name, path) if t in MODULES and t != name}
             for name, path in MODULES.items()}
    # A package's __init__ is imported with its modules; only module edges count.
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for child in sorted(graph[node]):
            if state.get(child) == "open":
                cycle = stack[stack.index(child):] + [child]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if child not in state:
                visit(child)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node)
