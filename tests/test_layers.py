"""The package's layering, read from the source: imports only run downward, no cycles, no
private names across files, no function-level imports of the package but the CLI's."""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "hydroservo"

#: The layers, from the ground up: a module may import only from its own layer and the
#: layers before it. Each layer: its folders and top-level modules, and what it holds.
#: docs/layers.md's map and the README's Layout table are generated from this
#: (``python -m tests.test_layers --write``) and checked against it below.
LAYERS = (
    (("errors", "version", "thesis", "lazy", "caches", "distinct", "validated_fields",
      "interpreter"),
     "the ground: exceptions, the version, the thesis's reported numbers, lazy third-party "
     "imports, the user cache folder, distinct keys in order of appearance, validated "
     "dataclass fields (one check, one wording), the interpreter's exit"),
    (("units", "files", "progress"),
     "pint at the input boundary, file writers and output paths, the one progress bar"),
    (("computer",),
     "the 1974 computer, bit-exact: the PDP-9's 18-bit words, FEEL and FEEL2, the A/D and "
     "D/A, what a count means, the safety layer"),
    (("params", "arm"), "`ParameterSet`: the servo's constants and its `RigInterface`, "
     "validated; `ArmDescription`: the POPEYE arm as data"),
    (("model",),
     "the linear servo as python-control named blocks: servovalve, actuator, sensor, control "
     "laws, loops, their matrices cached on disk"),
    (("sim",),
     "the one engine: hybrid modes and guards, the compiled kernel, one case, many cases, the "
     "`solve_ivp` oracle, scenario builders"),
    (("analysis",), "numbers from models and traces: numpy in, numpy out"),
    (("design",), "gains by stated rules; the gross-motion strategies and their evaluation"),
    (("catalog",), "the built-in parameter sets and TOML loading (above design: `worn` needs "
                   "a rule)"),
    (("plots",), "every figure, drawn from a result's metrics and traces (matplotlib at the "
                 "first drawing)"),
    (("experiments",),
     "declarative: each experiment one declaration (settings, run, table layout, figures, "
     "captions, rows of the thesis comparison)"),
    (("sweep", "report", "comparison", "tables", "apiref", "warmup", "experiment_catalogue",
      "live_catalogue", "terminal", "result_printouts", "parameter_printouts", "cli_options"),
     "sweeps in process or on dask, the HTML report, the thesis comparison gathered, results "
     "as tables, the API reference, what `hydroservo warmup` compiles ahead, the experiment "
     "catalogue (the file and the live one), what the terminal shows, the CLI's options"),
    (("cli", "__main__"), "the typer shell: the commands only (and `python -m hydroservo`)"),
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
    for k, (names, _) in enumerate(LAYERS):
        if top in names:
            return k
    raise AssertionError(f"{module} is in no layer: add it to LAYERS, then "
                         "python -m tests.test_layers --write")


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
            # "from . import sibling" in a top-level module imports the sibling, not what
            # the package's __init__ offers; a package's own __init__ runs first either way
            whole = [] if subs and len(subs) == len(names) and target == "hydroservo" else [target]
            for t in [*whole, *subs]:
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


# --------------------------------------------------------------------------- the written map

MARK = "<!-- generated from tests/test_layers.py's LAYERS: python -m tests.test_layers --write -->"
END = "<!-- end of the generated map -->"
DOCS, README = SRC.parents[1] / "docs" / "layers.md", SRC.parents[1] / "README.md"


def first_sentence(path: Path) -> str:
    """The first sentence of a module's docstring, on one line."""
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    text = " ".join(doc.split("\n\n")[0].split())
    for end in (". ", ": "):
        if end in text:
            text = text[:text.index(end) + 1]
            break
    return text.rstrip(":").replace("|", "\\|")


def modules_of(names) -> list[str]:
    """The modules of a layer's folders and top-level modules, in order."""
    return [m for m in MODULES if m.split(".")[1:2] and m.split(".")[1] in names]


def docs_map() -> str:
    """docs/layers.md's map: every module of every layer with what its docstring says."""
    rows = ["| layer | module | what it is |", "|---|---|---|"]
    for names, _ in LAYERS:
        for i, m in enumerate(modules_of(names)):
            rel = MODULES[m].relative_to(SRC)
            layer = ", ".join(names) if i == 0 else ""
            rows.append(f"| {layer} | `{rel}` | {first_sentence(MODULES[m])} |")
    order = textwrap.wrap(" -> ".join(", ".join(names) for names, _ in LAYERS), 88,
                          subsequent_indent="    ", break_on_hyphens=False)
    return "\n".join([MARK, "", "```", *order, "```", "", *rows, "", END])


def readme_map() -> str:
    """The README's Layout table: one row a layer."""
    rows = ["| layer | what it holds |", "|---|---|"]
    for names, holds in LAYERS:
        shown = ", ".join(f"`{n}/`" if (SRC / n).is_dir() else f"`{n}`" for n in names)
        rows.append(f"| {shown} | {holds} |")
    return "\n".join([MARK, "", *rows, "", END])


def with_map(text: str, generated: str) -> str:
    """``text`` with its generated block replaced by ``generated``."""
    if MARK not in text or END not in text:
        raise AssertionError(f"no generated map in the file (between {MARK!r} and {END!r})")
    return text[:text.index(MARK)] + generated + text[text.index(END) + len(END):]


@pytest.mark.parametrize("path, generated", [(DOCS, docs_map), (README, readme_map)],
                         ids=["docs/layers.md", "README.md"])
def test_the_written_map_is_the_one_the_code_gives(path, generated):
    text = path.read_text(encoding="utf-8")
    assert with_map(text, generated()) == text, (
        f"{path.name}'s map is behind the code: python -m tests.test_layers --write")


def test_every_module_has_a_docstring_and_an_all():
    bare = [str(p.relative_to(SRC)) for m, p in MODULES.items()
            if not ast.get_docstring(ast.parse(p.read_text()))]
    assert not bare, f"modules without a docstring: {bare}"
    no_all = [str(p.relative_to(SRC)) for m, p in MODULES.items() if p.name != "__main__.py"
              and not any(isinstance(t, ast.Name) and t.id == "__all__"
                          for n in ast.parse(p.read_text()).body
                          for t in (n.targets if isinstance(n, ast.Assign) else
                                    [n.target] if isinstance(n, ast.AnnAssign) else []))]
    assert not no_all, f"modules without __all__: {no_all}"


if __name__ == "__main__":
    import sys

    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python -m tests.test_layers --write")
    for path, generated in ((DOCS, docs_map), (README, readme_map)):
        path.write_text(with_map(path.read_text(encoding="utf-8"), generated()),
                        encoding="utf-8")
        print(f"wrote the map of {path.name}")
