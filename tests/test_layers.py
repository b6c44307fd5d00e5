"""The package's layers: every module imports only from its own subpackage and the layers below it,
so the folders read as the one-way data flow the README draws."""
import ast
import os

import mjflap

LAYERS = ["errors", "resources", "input_files", "records", "geometry", "aero", "output", "engine", "lab", "thorax",
          "paper", "schemas", "cli"]
"""Bottom to top. ``mjflap/__init__.py`` and ``__main__.py`` sit above them all."""
PACKAGE = os.path.dirname(mjflap.__file__)


def _imports(path):
    """The mjflap layers a module imports (absolute imports; relative ones stay in their package)."""
    out = set()
    for node in ast.walk(ast.parse(open(path, encoding="utf-8").read())):
        names = []
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module == "mjflap":
            names = [f"mjflap.{a.name}" for a in node.names]          # from mjflap import records
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            parts = name.split(".")
            if parts[0] == "mjflap" and len(parts) > 1:
                out.add(parts[1])
    return out


def test_every_import_points_down_the_layers():
    wrong = []
    for folder, _, files in os.walk(PACKAGE):
        for f in files:
            if not f.endswith(".py"):
                continue
            path = os.path.join(folder, f)
            rel = os.path.relpath(path, PACKAGE).split(os.sep)
            layer = rel[0] if len(rel) > 1 else rel[0][:-3]
            if layer in ("__init__", "__main__"):
                continue
            assert layer in LAYERS, f"{'/'.join(rel)} is in no declared layer"
            for target in _imports(path):
                if target != layer and LAYERS.index(target) > LAYERS.index(layer):
                    wrong.append(f"{'/'.join(rel)} ({layer}) imports {target}")
    assert not wrong, "imports that point up the layers:\n" + "\n".join(sorted(wrong))
