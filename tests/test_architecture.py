"""The package layout: layers import only the layers below them, and modules stay small."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

import skfem_crbf

ROOT = Path(skfem_crbf.__file__).parent
#: the order of dependence (skfem_crbf/__init__.py and every layer's __init__ say the same)
LAYERS = ["kinematics", "elements", "forces", "model", "solvers", "output", "scenes", "solid",
          "studies", "cli"]
TOP = {"__init__", "cli"}  # the public API and the command may import any layer


def _modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        yield path, rel.parts


def _imported_layers(path: Path, parts: tuple[str, ...]):
    """(line, layer) of every package-internal import in a module, function-level ones too."""
    package = list(parts[:-1]) if parts[-1] != "__init__" else list(parts[:-1])
    for node in ast.walk(ast.parse(path.read_text())):
        targets = []
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)] if node.level > 1 else package
                mod = [*base, *(node.module.split(".") if node.module else [])]
                if not node.module:  # "from . import x": x is a module of that package
                    targets = [[*mod, a.name] for a in node.names]
                else:
                    targets = [mod]
            elif node.module and node.module.split(".")[0] == "skfem_crbf":
                targets = [node.module.split(".")[1:]]
        elif isinstance(node, ast.Import):
            targets = [a.name.split(".")[1:] for a in node.names if a.name.split(".")[0] == "skfem_crbf"]
        for t in targets:
            if t:
                yield node.lineno, t[0]


def test_layers_import_only_layers_below():
    bad = []
    for path, parts in _modules():
        own = parts[0]
        if len(parts) == 1 and own in TOP:
            continue
        assert own in LAYERS, f"{path}: module outside the layer folders"
        for line, layer in _imported_layers(path, parts):
            if layer == "data":
                continue
            if layer not in LAYERS or LAYERS.index(layer) > LAYERS.index(own):
                bad.append(f"{path.relative_to(ROOT)}:{line} ({own}) imports {layer}")
    assert not bad, "imports against the layer order:\n" + "\n".join(bad)


def test_root_holds_only_the_api_and_the_command():
    files = {p.name for p in ROOT.glob("*.py")}
    assert files == {"__init__.py", "cli.py"}


@pytest.mark.parametrize("path", [p for p, _ in _modules()], ids=lambda p: str(p.relative_to(ROOT)))
def test_modules_are_short(path):
    n = len(path.read_text().splitlines())
    assert n <= 400, f"{path.name} has {n} lines"


def test_every_layer_says_what_it_does_and_what_it_imports():
    for layer in LAYERS[:-1]:
        doc = ast.get_docstring(ast.parse((ROOT / layer / "__init__.py").read_text()))
        assert doc and "imports" in doc.lower(), f"{layer}/__init__.py lacks its two-line description"
