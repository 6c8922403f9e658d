"""The house rules of the code, checked on the source (no imports run): the engine never imports the
dashboard or a plotting library; no two modules import each other, directly or round a longer circle; no
module reaches for another module's private (_underscore) names; no module grows past about 500 lines
without its docstring saying why it is long.

Imports are read with `ast` from every .py file, those inside functions included: a circle closed by a
function-level import still ties two rooms together (the runner and the study were tied that way).
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from conftest import REPO

PACKAGES = ("engine", "dashboard")
MAX_LINES = 500  # a module past this says why in its docstring ("... is long because ...")
PLOTTING = ("panel", "holoviews", "bokeh", "dashboard")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def project_modules() -> dict[str, Path]:
    """Every module of the project's packages: dotted name -> file."""
    return {module_name(p): p for pkg in PACKAGES for p in sorted((REPO / pkg).rglob("*.py"))}


MODULES = project_modules()


def imports(path: Path):
    """(line, imported module, names taken from it) for every import statement in `path`; relative imports
    are resolved against the module's package."""
    tree = ast.parse(path.read_text(), filename=str(path))
    here = module_name(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name, []
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(up + ([base] if base else []))
            yield node.lineno, base, [a.name for a in node.names]


def dependencies(path: Path) -> set[str]:
    """The project modules `path` imports: `from a.b import c` is a.b.c when that is a module, else a.b."""
    out = set()
    for _, base, names in imports(path):
        targets = [f"{base}.{n}" for n in names if f"{base}.{n}" in MODULES] or [base]
        out.update(t for t in targets if t in MODULES)
    out.discard(module_name(path))
    return out


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_circles():
    """No module imports another that imports it back, directly or through others."""
    graph = {name: dependencies(path) for name, path in MODULES.items()}
    assert cycles(graph) == []


def test_the_circle_finder_finds_circles():
    """The check above can fail: a made-up graph with a three-module circle is reported."""
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_engine_never_imports_the_dashboard_or_plotting():
    bad = [(name, line, mod) for name, path in MODULES.items() if name.startswith("engine")
           for line, mod, _ in imports(path) if mod.split(".")[0] in PLOTTING]
    assert bad == []


def private_uses(path: Path) -> list[tuple[int, str]]:
    """`from project.module import _name` and `module._name` where `module` is a project module bound by an
    import in `path` (dunder names are not private)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    bound, found = {}, []
    for line, base, names in imports(path):
        if base in MODULES:
            for n in names:
                if n.startswith("_") and not n.startswith("__") and f"{base}.{n}" not in MODULES:
                    found.append((line, f"{base}.{n}"))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            for a in node.names:
                if f"{node.module}.{a.name}" in MODULES:
                    bound[a.asname or a.name] = f"{node.module}.{a.name}"
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name in MODULES and a.asname:
                    bound[a.asname] = a.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in bound
                and node.attr.startswith("_") and not node.attr.startswith("__")):
            found.append((node.lineno, f"{bound[node.value.id]}.{node.attr}"))
    return found


SOURCES = sorted(p for d in ("engine", "dashboard", "tests", "benchmarks") for p in (REPO / d).rglob("*.py"))


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(REPO)))
def test_no_module_takes_another_modules_private_names(path):
    """A name that starts with '_' is its module's own business: another module (tests and benchmarks
    included) uses only public names, so a module can change its insides without breaking its neighbours."""
    assert private_uses(path) == []


@pytest.mark.parametrize("name", sorted(MODULES), ids=str)
def test_modules_are_short_or_say_why(name):
    path = MODULES[name]
    lines = len(path.read_text().splitlines())
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    assert lines <= MAX_LINES or "long because" in doc, f"{path.relative_to(REPO)}: {lines} lines"
