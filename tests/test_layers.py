"""The package's layering, read from the source: imports only run downward, no cycles, no
private names across files, no function-level imports of the package but the CLI's."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "hydroservo"

#: The layers, from the ground up: a module may import only from its own layer and the
#: layers before it (docs/layers.md; the README's Layout table).
LAYERS = (
    ("errors", "version", "thesis", "lazy", "caches", "distinct", "interpreter"),
    ("units", "files", "progress"),
    ("computer",),
    ("params",),
    ("model",),
    ("sim",),
    ("analysis",),
    ("design",),
    ("catalog",),
    ("experiments",),
    ("plots",),
    ("sweep", "report", "comparison", "tables", "apiref", "experiment_catalogue",
     "live_catalogue", "terminal", "result_printouts", "parameter_printouts", "cli_options"),
    ("cli",),
)
#: Where the package imports itself at call time on purpose: the command line imports each
#: command's code when the command runs, so that `hydroservo --help` starts at once.
LAZY_IMPORTERS = ("hydroservo.cli",)


def module_name(path: Path) -> str:
    parts = ["hydroservo", *path.relative_to(SRC).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def layer_of(module: str) -> int:
    """The layer index of a module (the package's own __init__ is the catalogue, on top)."""
    if module == "hydroservo":
        return len(LAYERS)
    top = module.split(".")[1]
    for k, names in enumerate(LAYERS):
        if top in names:
            return k
    raise AssertionError(f"{module} is in no layer: add it to LAYERS (and the README)")


def resolve(module: str, node: ast.ImportFrom) -> str:
    """The absolute module an ``ImportFrom`` names."""
    if node.level == 0:
        return node.module or ""
    package = module if MODULES[module].name == "__init__.py" else module.rsplit(".", 1)[0]
    parts = package.split(".")
    base = parts[:len(parts) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports(module: str):
    """(line, imported module, names, at module level) for each import of the package."""
    tree = ast.parse(MODULES[module].read_text())
    top_level = {id(n) for n in tree.body}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = resolve(module, node)
            if not target.startswith("hydroservo"):
                continue
            names = [a.name for a in node.names]
            subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in MODULES]
            for t in [target, *subs]:
                yield node.lineno, t, names, id(node) in top_level
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("hydroservo"):
                    yield node.lineno, a.name, [], id(node) in top_level


def test_every_module_is_in_a_layer():
    for module in MODULES:
        layer_of(module)


def test_imports_run_only_downward():
    upward = []
    for module in MODULES:
        for line, target, _, _ in imports(module):
            if target in MODULES and layer_of(target) > layer_of(module):
                upward.append(f"{MODULES[module].relative_to(SRC)}:{line} {module} -> {target}")
    assert not upward, "imports up the layer order:\n" + "\n".join(upward)


def test_no_import_cycles_counting_function_level_imports():
    graph = {m: set() for m in MODULES}
    for module in MODULES:
        for _, target, _, _ in imports(module):
            if target in MODULES and target != module:
                graph[module].add(target)
                # importing a.b.c runs a.b's __init__ first
                parent = target.rsplit(".", 1)[0]
                while parent not in ("hydroservo", module) and parent in MODULES and \
                        not module.startswith(parent + "."):
                    graph[module].add(parent)
                    parent = parent.rsplit(".", 1)[0]
    cycles, state = [], {}

    def visit(m, path):
        state[m] = "open"
        for n in sorted(graph[m]):
            if state.get(n) == "open":
                cycles.append(" -> ".join(path[path.index(n):] + [n]))
            elif n not in state:
                visit(n, path + [n])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_no_private_name_is_used_across_files():
    found = []
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text())
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and resolve(module, node).startswith("hydroservo"):
                for a in node.names:
                    if a.name.startswith("_") and not a.name.startswith("__"):
                        found.append(f"{path.relative_to(SRC)}:{node.lineno} imports {a.name}")
                    if f"{resolve(module, node)}.{a.name}" in MODULES:
                        aliases[a.asname or a.name] = a.name
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("hydroservo"):
                        aliases[a.asname or a.name.split(".")[0]] = a.name
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                    and node.value.id in aliases and node.attr.startswith("_") \
                    and not node.attr.startswith("__"):
                found.append(f"{path.relative_to(SRC)}:{node.lineno} uses "
                             f"{node.value.id}.{node.attr}")
    assert not found, "private names used across files:\n" + "\n".join(found)


def test_only_the_cli_imports_the_package_inside_functions():
    late = [f"{MODULES[m].relative_to(SRC)}:{line} imports {target}"
            for m in MODULES if m not in LAZY_IMPORTERS
            for line, target, _, top in imports(m) if not top]
    assert not late, "function-level imports of the package:\n" + "\n".join(late)


@pytest.mark.parametrize("folder", ["experiments"])
def test_no_matplotlib_in_the_experiments(folder):
    users = [str(p.relative_to(SRC)) for p in (SRC / folder).rglob("*.py")
             if "matplotlib" in p.read_text()]
    assert not users, f"matplotlib in {folder}/: {users}"
