"""The generator wing's import graph has no circle, counting imports inside functions."""

import ast
from pathlib import Path

import dafgen.codegen

CODEGEN = Path(dafgen.codegen.__file__).parent


def _imports(path):
    """The dafgen.codegen modules one file imports (anywhere in it, functions included)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            if node.module == "dafgen.codegen":
                found |= {f"dafgen.codegen.{a.name}" for a in node.names}
            elif node.module.startswith("dafgen.codegen."):
                found.add(node.module)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("dafgen.codegen.")}
    return found


def _graph():
    names = {f"dafgen.codegen.{p.stem}": p for p in CODEGEN.glob("*.py") if p.stem != "__init__"}
    return {name: _imports(path) & set(names) - {name} for name, path in names.items()}


def test_no_import_circle_in_codegen():
    graph = _graph()
    state = {}

    def visit(node, trail):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            assert state.get(nxt) != "open", "import circle: " + " -> ".join(trail + [nxt])
            if nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])


def test_shape_error_is_one_class_everywhere():
    from dafgen.codegen import errors, limits, safe_expr

    assert safe_expr.ShapeError is errors.ShapeError
    assert safe_expr.describe is errors.describe
    assert "dafgen.codegen.safe_expr" not in _imports(Path(limits.__file__))
