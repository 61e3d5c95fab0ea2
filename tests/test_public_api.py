"""The public API: every exported name resolves, and demos and benchmarks import only exported names."""

import ast
import importlib
from pathlib import Path

import pytest

import leafshell

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["leafshell", "leafshell.meshing", "leafshell.shell", "leafshell.solve", "leafshell.analysis",
            "leafshell.io", "leafshell.plot", "leafshell.leaf", "leafshell.leaf.studies", "leafshell.leaf.geometry",
            "leafshell.runtime", "leafshell.verify"]
# modules whose names are public without an __all__ of their own package
PUBLIC_MODULES = {"leafshell.errors": {"UserError", "ComputationFailed", "EXIT_STABLE", "EXIT_UNSTABLE",
                                       "EXIT_USAGE", "EXIT_FAILED"}}


def exported(module: str) -> set:
    if module in PUBLIC_MODULES:
        return PUBLIC_MODULES[module]
    return set(importlib.import_module(module).__all__)


@pytest.mark.parametrize("package", PACKAGES)
def test_every_exported_name_resolves(package):
    mod = importlib.import_module(package)
    assert len(mod.__all__) == len(set(mod.__all__)), "a name is listed twice"
    for name in mod.__all__:
        assert getattr(mod, name) is not None, f"{package}.{name}"


def test_top_level_lists_the_core():
    for name in ("ShellProblem", "Material", "Clamped", "rectangle", "mesh_from_gmsh", "Continuation", "Hessian",
                 "LeafConfig", "run_leaf", "read_path", "MODEL_NAMES"):
        assert name in leafshell.__all__
    assert leafshell.run_leaf is importlib.import_module("leafshell.leaf.run").run_leaf
    with pytest.raises(AttributeError):
        leafshell.no_such_name


def _leafshell_imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "leafshell":
            yield node.lineno, node.module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("leafshell.") and a.name not in PACKAGES:
                    yield node.lineno, a.name, []


@pytest.mark.parametrize("folder", ["demos", "benchmarks"])
def test_demos_and_benchmarks_import_only_exported_names(folder):
    bad = []
    for path in sorted((ROOT / folder).glob("*.py")):
        for line, module, names in _leafshell_imports(path):
            if module not in PACKAGES and module not in PUBLIC_MODULES:
                bad.append(f"{path.name}:{line} imports from the inner module {module}")
                continue
            missing = [n for n in names if n not in exported(module)]
            if missing:
                bad.append(f"{path.name}:{line} imports {missing} that {module}.__all__ does not list")
    assert not bad, "\n".join(bad)
