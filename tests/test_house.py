"""The house's rules, measured from the code's own imports (issue 19).

Every ``import`` and ``from … import`` of a dafgen module is an arrow, wherever it stands
(inside functions too: a lazy import is still a dependency). The rules: no import circles,
no wing (vehicle, road, screening) and no engine importing the CLI, the runtime never
importing the generator, and modules that fit in a reader's head.
"""

import ast
from pathlib import Path

import pytest

import dafgen

ROOT = Path(dafgen.__file__).resolve().parent
MAX_LINES = 620          # "about 600 lines"; the generator's templates are not modules
WINGS = ("dafgen.vehicle", "dafgen.road", "dafgen.screening")


def _modules():
    mods = {}
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


def _resolve(name, mods):
    """The module an imported dotted name lands in (the longest known prefix)."""
    while name and name not in mods:
        name = name.rpartition(".")[0]
    return name or None


def import_graph():
    """{module: {imported dafgen modules}} over every import statement in the package."""
    mods = _modules()
    graph = {}
    for mod, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        out = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")
                    anchor = anchor[: len(anchor) - node.level + 1]
                    base = ".".join(anchor + ([base] if base else []))
                # ``from dafgen.vehicle import models`` imports the submodule models
                names = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base
                         for a in node.names]
            else:
                continue
            for n in names:
                if n == "dafgen" or n.startswith("dafgen."):
                    target = _resolve(n, mods)
                    if target and target != mod and target != "dafgen":
                        out.add(target)
        graph[mod] = out
    return graph


def _cycles(graph):
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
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
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_graph_sees_lazy_imports():
    # the checker itself: a known function-level import is an arrow
    graph = import_graph()
    assert "dafgen.road.road" in graph["dafgen.vehicle.vehicle"]
    assert "dafgen.vehicle.event" in graph["dafgen.road.road"]


def test_a_made_up_circle_is_found():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_circles():
    assert _cycles(import_graph()) == []


def test_no_wing_imports_the_cli():
    bad = {m: sorted(t for t in ts if t.startswith("dafgen.cli"))
           for m, ts in import_graph().items() if m.startswith(WINGS + ("dafgen.codegen",))}
    assert {m: t for m, t in bad.items() if t} == {}


def test_the_runtime_never_imports_the_generator():
    bad = {m: sorted(t for t in ts if t.startswith("dafgen.codegen"))
           for m, ts in import_graph().items() if m.startswith(WINGS)}
    assert {m: t for m, t in bad.items() if t} == {}


@pytest.mark.parametrize("mod", sorted(_modules()))
def test_modules_fit_in_a_readers_head(mod):
    n = len(_modules()[mod].read_text(encoding="utf-8").splitlines())
    assert n <= MAX_LINES, f"{mod}: {n} lines"
