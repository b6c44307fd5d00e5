"""The package's layers: every module imports only from its own subpackage and the layers below it,
so the folders read as the one-way data flow the README draws."""
import ast
import os

import mjflap

LAYERS = ["errors", "resources", "input_files", "records", "geometry", "aero", "output", "engine", "lab", "thorax",
          "vehicle",
          "paper", "schemas", "present", "cli"]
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


def test_the_wheel_lists_every_subpackage():
    """pyproject.toml names the packages the wheel ships: a new subpackage left out would import from a
    checkout and fail from an installed wheel."""
    import tomllib
    root = os.path.dirname(PACKAGE)
    with open(os.path.join(root, "pyproject.toml"), "rb") as fh:
        listed = set(tomllib.load(fh)["tool"]["setuptools"]["packages"])
    found = {os.path.relpath(folder, root).replace(os.sep, ".") for folder, _, files in os.walk(PACKAGE)
             if "__init__.py" in files}
    assert found <= listed, f"subpackages missing from pyproject.toml: {sorted(found - listed)}"


def _module_imports() -> dict:
    """{module: the mjflap modules it imports} (every import, also those inside functions; "from
    mjflap.aero import lattice" is the module mjflap.aero.lattice, "from mjflap.aero import X" mjflap.aero)."""
    import ast
    files = {}
    for folder, _, names in os.walk(PACKAGE):
        for f in names:
            if f.endswith(".py"):
                rel = os.path.relpath(os.path.join(folder, f), os.path.dirname(PACKAGE))[:-3].split(os.sep)
                files[".".join(rel[:-1] if rel[-1] == "__init__" else rel)] = os.path.join(folder, f)
    graph = {}
    for name, path in files.items():
        package = name if path.endswith("__init__.py") else name.rpartition(".")[0]
        deps = set()
        tree = ast.parse(open(path, encoding="utf-8").read())
        for node in ast.walk(tree):       # imports for type checkers alone never run: not counted
            if isinstance(node, ast.If) and ast.unparse(node.test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING"):
                node.body = []
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                base = package.split(".")[:len(package.split(".")) - node.level + 1] if node.level else []
                mod = ".".join(base + ([node.module] if node.module else []))
                deps |= {f"{mod}.{a.name}" if f"{mod}.{a.name}" in files else mod for a in node.names}
            elif isinstance(node, ast.Import):
                deps |= {a.name for a in node.names}
        graph[name] = {d for d in deps if d in files and d != name}
    return graph


def test_no_module_imports_itself_in_a_circle():
    """The import graph of mjflap's modules has no cycle (every import that runs counted, also those
    inside functions: a lazy import hides a circle, it does not remove it)."""
    graph = _module_imports()
    state, cycles = {}, []

    def visit(m, trail):
        state[m] = "open"
        for t in sorted(graph[m]):
            if state.get(t) == "open":
                cycles.append(trail[trail.index(t):] + [t])
            elif t not in state:
                visit(t, trail + [t])
        state[m] = "done"
    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)
    assert len(graph) > 60 and graph["mjflap.paper.replay"]         # the walk found the package


def test_every_test_the_reliability_matrix_cites_exists():
    """docs/reliability.md cites its tests as `file.py::test` (or `::test`, in the file cited before it in
    the same cell): each must be a test function of that file."""
    import re
    root = os.path.dirname(PACKAGE)
    text = open(os.path.join(root, "docs", "reliability.md"), encoding="utf-8").read()
    missing, cited = [], 0
    for row in (line for line in text.splitlines() if line.startswith("| ")):
        current = None
        for file, name in re.findall(r"`(?:([A-Za-z_0-9]+\.py))?::([A-Za-z_0-9]+)", row):
            current = file or current
            cited += 1
            source = open(os.path.join(root, "tests", current), encoding="utf-8").read() if current else ""
            if not re.search(rf"^def {name}\(", source, re.M):
                missing.append(f"{current}::{name}")
    assert cited > 50 and not missing, f"cited but not found: {missing}"
