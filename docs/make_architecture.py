"""Draw the architecture picture of dafgen from its real import graph.

Usage (from the repository root)::

    python docs/make_architecture.py            # writes docs/_static/architecture.png
    python docs/make_architecture.py --check    # also exits 1 if there is an import circle

Every ``dafgen/**/*.py`` file is parsed with :mod:`ast` (nothing is imported or executed);
every ``import`` and ``from ... import`` counts, at module level or inside a function, as
the house rules count them. Modules are grouped by wing: the top level (``dafgen/*.py``),
``vehicle``, ``road``, ``screening``, ``codegen`` and ``cli``. The picture shows each wing
as a box listing its modules (with their line counts) and one arrow per pair of wings that
import each other, labelled with the number of module-to-module imports. The script also
prints the module graph's circles (strongly connected components), if any.

The PNG is written with fixed metadata, so the same tree gives the same bytes.
"""

import argparse
import ast
import sys
import textwrap
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "dafgen"
OUT = ROOT / "docs" / "_static" / "architecture.png"
WINGS = ["cli", "screening", "road", "vehicle", "top level", "codegen"]


def module_name(path):
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def wing_of(module):
    parts = module.split(".")
    if len(parts) >= 2 and parts[1] in ("vehicle", "road", "screening", "codegen", "cli"):
        return parts[1]
    return "top level"


def _resolve(node, current, is_package, known):
    """Absolute module names an import node refers to (within dafgen or not)."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    base = node.module or ""
    if node.level:
        pkg = current.split(".") if is_package else current.split(".")[:-1]
        pkg = pkg[: len(pkg) - (node.level - 1)]
        base = ".".join(pkg + ([base] if base else []))
    # "from dafgen.road import profile" imports the submodule dafgen.road.profile; a name
    # that is not a submodule comes from the module ``base`` itself
    return [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base
            for alias in node.names]


def import_graph():
    """(modules, edges): module -> line count, and the set of (importer, imported) pairs."""
    files = sorted(PACKAGE.rglob("*.py"))
    modules = {}
    for f in files:
        modules[module_name(f)] = len(f.read_text(encoding="utf-8").splitlines())
    edges = set()
    for f in files:
        name = module_name(f)
        tree = ast.parse(f.read_text(encoding="utf-8"), filename=str(f))
        for node in ast.walk(tree):
            if not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            for target in _resolve(node, name, f.name == "__init__.py", modules):
                if target in modules and target != name:
                    edges.add((name, target))
    return modules, edges


def circles(modules, edges):
    """Strongly connected components with more than one module (Tarjan)."""
    graph = defaultdict(list)
    for a, b in edges:
        graph[a].append(b)
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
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

    sys.setrecursionlimit(10000)
    for v in sorted(modules):
        if v not in index:
            visit(v)
    return out


def draw(modules, edges, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    by_wing = defaultdict(list)
    for m in sorted(modules):
        by_wing[wing_of(m)].append(m)
    wing_edges = defaultdict(int)
    for a, b in edges:
        wa, wb = wing_of(a), wing_of(b)
        if wa != wb:
            wing_edges[(wa, wb)] += 1

    colours = {"cli": "#fde0c5", "screening": "#e5d4f0", "road": "#d4ecd4",
               "vehicle": "#d4e4f4", "top level": "#eeeeee", "codegen": "#f6d5d5"}
    fig = plt.figure(figsize=(13.5, 10.5), dpi=110)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.axis("off")
    aspect = 10.5 / 13.5
    in_circle = {m for c in circles(modules, edges) for m in c}
    colw = 0.112
    sizes, texts = {}, {}
    for wing in WINGS:
        lines = []
        for m in by_wing.get(wing, []):
            short = m if wing == "top level" else (m.split(".", 2)[2] if m.count(".") > 1
                                                    else "__init__")
            lines.append(f"{short} ({modules[m]})" + (" *" if m in in_circle else ""))
        cols = 2 if len(lines) > 10 else 1
        per = -(-len(lines) // cols) if lines else 1
        texts[wing] = [lines[c * per:(c + 1) * per] for c in range(cols)]
        sizes[wing] = (colw * cols + 0.012, 0.05 + 0.0128 * per)

    # places: the runtime wings in a row across the middle, the command line above the gap
    # between road and vehicle with the generator at the top left, the shared top-level
    # modules at the bottom, straight below the command line
    row = ["screening", "road", "vehicle"]
    gap = max(0.02, (0.98 - sum(sizes[w][0] for w in row)) / (len(row) - 1))
    place, x = {}, 0.01
    for wing in row:
        place[wing] = (x + sizes[wing][0] / 2, 0.50)
        x += sizes[wing][0] + gap
    middle = (place["road"][0] + sizes["road"][0] / 2
              + place["vehicle"][0] - sizes["vehicle"][0] / 2) / 2
    place["cli"] = (middle, 0.84)
    place["codegen"] = (0.01 + sizes["codegen"][0] / 2, 0.84)
    place["top level"] = (middle, 0.16)
    for wing in WINGS:
        (x, y), (w, h) = place[wing], sizes[wing]
        ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h,
                                    boxstyle="round,pad=0.004", fc=colours[wing], ec="#555555",
                                    lw=1.2, zorder=2))
        title = "dafgen (top level)" if wing == "top level" else f"dafgen.{wing}"
        ax.text(x, y + h / 2 - 0.017, title, ha="center", va="center", fontsize=10.5,
                weight="bold", zorder=3)
        for c, chunk in enumerate(texts[wing]):
            ax.text(x - w / 2 + 0.008 + c * colw, y + h / 2 - 0.034, "\n".join(chunk),
                    ha="left", va="top", fontsize=7.2, family="monospace", linespacing=1.2,
                    zorder=3)

    def border(wing, towards):
        (x, y), (w, h) = place[wing], sizes[wing]
        tx, ty = place[towards]
        dx, dy = tx - x, ty - y
        sx = (w / 2 + 0.008) / abs(dx) if dx else float("inf")
        sy = (h / 2 + 0.008) / abs(dy) if dy else float("inf")
        s = min(sx, sy)
        return x + dx * s, y + dy * s

    def curve(p1, p2, rad, t):
        # the quadratic curve arc3 draws, in data coordinates (its control point is set in
        # display proportions)
        (x1, y1), (x2, y2) = p1, p2
        dx, dy = (x2 - x1), (y2 - y1) * aspect
        cx = (x1 + x2) / 2 + rad * dy
        cy = (y1 + y2) / 2 - rad * dx / aspect
        return ((1 - t) ** 2 * x1 + 2 * t * (1 - t) * cx + t * t * x2,
                (1 - t) ** 2 * y1 + 2 * t * (1 - t) * cy + t * t * y2)

    def crosses(p1, p2, rad, ends):
        for wing in WINGS:
            if wing in ends:
                continue
            (x, y), (w, h) = place[wing], sizes[wing]
            for k in range(1, 40):
                px, py = curve(p1, p2, rad, k / 40)
                if abs(px - x) < w / 2 + 0.01 and abs(py - y) < h / 2 + 0.01:
                    return True
        return False

    labels = []
    for (wa, wb), n in sorted(wing_edges.items()):
        p1, p2 = border(wa, wb), border(wb, wa)
        tries = [0.18] if (wb, wa) in wing_edges else [0.0]
        tries += [0.3, -0.3, 0.45, -0.45, 0.6, -0.6, 0.8, -0.8]
        rad = next((r for r in tries if not crosses(p1, p2, r, (wa, wb))), tries[0])
        ax.add_patch(FancyArrowPatch(p1, p2, arrowstyle="-|>", mutation_scale=14,
                                     connectionstyle=f"arc3,rad={rad}",
                                     lw=1.0 + 0.25 * n ** 0.5, color="#333333", zorder=1))
        for t in (0.5, 0.38, 0.62, 0.3, 0.7):   # keep the labels apart
            mx, my = curve(p1, p2, rad, t)
            if all(abs(mx - lx) > 0.025 or abs(my - ly) > 0.025 for lx, ly in labels):
                break
        labels.append((mx, my))
        ax.text(mx, my, str(n), fontsize=8.5, ha="center", va="center", zorder=4,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "#999999", "lw": 0.5})
    found = circles(modules, edges)
    if found:
        note = f"{len(found)} import circle(s): " + "; ".join(
            " → ".join(m.removeprefix("dafgen.") for m in c) for c in found)
    else:
        note = "no import circles"
    text = ("dafgen import graph, from ast over dafgen/**/*.py (imports inside functions "
            "included). An arrow A → B: modules of A import modules of B; its number counts "
            "the (importer, imported) module pairs. Each module with its line count; * marks "
            f"a module on an import circle. {len(modules)} modules, {len(edges)} imports; "
            f"{note}.")
    ax.text(0.01, 0.008, "\n".join(textwrap.wrap(text, 190)), fontsize=8.5, ha="left",
            va="bottom")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
    return found


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT, help="PNG to write")
    ap.add_argument("--check", action="store_true", help="exit 1 if there is an import circle")
    args = ap.parse_args(argv)
    modules, edges = import_graph()
    found = draw(modules, edges, args.out)
    print(f"{len(modules)} modules, {len(edges)} imports; wrote {args.out}")
    for c in found:
        print("import circle:", " -> ".join(c))
    return 1 if (args.check and found) else 0


if __name__ == "__main__":
    raise SystemExit(main())
