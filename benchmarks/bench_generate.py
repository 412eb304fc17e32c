"""Generator pipeline benchmark (issue 19): the first command and one-shape regeneration.

Run from the repository root:  python benchmarks/bench_generate.py [--quick] [--full]

Every number is CPU seconds of this process (``time.process_time``; the machine is shared,
so wall-clock times are printed beside them but are not the measure) and every ratio is
between two runs in this same process:

* **gate**: the phi_partial gate's raised-precision reference on the stress pairs of
  ``shapes/poly2.py``, :class:`dafgen.codegen.partial.Reference` (before) against
  :class:`dafgen.codegen.partial_gate.FastReference` (after); the values must agree
  exactly (as doubles);
* **one new shape**: ``generate`` of a folder of one user shape into an empty package,
  every gate on, with the gates as they were (``partial.self_check`` with
  ``partial.Reference``; the shape gate by sympy substitution) and as they are;
* **nothing changed**: ``generate`` and ``generate --check`` of a copy of the library
  (shapes/ and generated/ copied to a temporary folder), which derive nothing;
* **refusal**: ``(4*xi*(1 - xi))**60``, refused (Taylor panels) before its closed form.

``--full`` also times ``generate --check --force`` of the library copy (every shape derived
in memory, the old ``--check``: minutes). ``--quick`` times one new shape instead of three.
"""

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

USER_SHAPES = {
    "lopsided": "xi*(1 - xi)*(1 + xi)",
    "skewed_sine": "exp(xi)*sin(pi*xi)",
    "kinked": "Piecewise((2*xi, xi < 1/2), (2 - 2*xi, True))*(1 + xi/4)",
}
SHAPE = ('"""{doc}"""\n\nfrom sympy import Piecewise, exp, pi, sin\n\n'
         "from dafgen import xi\n\nr = {expr}\n")


def timed(fn, *args, **kwargs):
    """(result, CPU seconds, wall seconds) of one call."""
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.process_time() - c0, time.perf_counter() - w0


def bench_gate():
    from dafgen.codegen import partial
    from dafgen.codegen.partial_gate import FastReference
    from dafgen.codegen.shape_file import read_shape
    from dafgen.codegen.validate import validate

    src = read_shape(ROOT / "shapes" / "poly2.py")
    valid = validate(src.expr, str(src.path))
    data = partial.prepare(valid, where=str(src.path))
    pairs = partial.check_points(data.breakpoints)
    singular = (data.head is not None, not data.tail.analytic)
    old = partial.Reference(data.pieces_source, singular)
    new = FastReference(data.pieces_source, singular)
    a, c_old, w_old = timed(lambda: [old(g, s) for g, s in pairs])
    b, c_new, w_new = timed(lambda: [new(g, s) for g, s in pairs])
    same = all(x[0] == y[0] for x, y in zip(a, b))
    print(f"gate reference, poly2, {len(pairs)} pairs: before {c_old:.2f} s CPU "
          f"({w_old:.1f} s wall), after {c_new:.2f} s CPU ({w_new:.1f} s wall); ratio "
          f"{c_old / c_new:.2f}x; values identical: {same}")


def _one_shape(tmp, name, expr, tag):
    from dafgen.codegen.generate import generate

    shapes = tmp / f"shapes_{tag}_{name}"
    shapes.mkdir()
    (shapes / f"{name}.py").write_text(SHAPE.format(doc=f"Shape {name}.", expr=expr))
    rc, cpu, wall = timed(generate, shapes, tmp / f"pkg_{tag}_{name}", log=lambda m: None)
    assert rc == 0, (name, rc)
    return cpu, wall


def _by_subs(expr):
    """The shape gate's evaluator as it was: sympy substitution at 50 digits."""
    import mpmath
    import sympy

    from dafgen.codegen.symbols import xi

    def by_subs(x):
        with mpmath.workdps(50):
            return mpmath.mpf(sympy.N(expr.subs(xi, x), 50))
    return by_subs


def bench_new_shapes(tmp, names):
    """Before: the phi_partial gate through partial.self_check (partial.Reference) and the
    shape gate by sympy substitution, as they were; after: as they are."""
    from dafgen.codegen import build, partial, selfcheck

    fast, evaluator = build.partial_gate, selfcheck._exact_evaluator
    rows = []
    for name in names:
        build.partial_gate = lambda module, data, width=None: partial.self_check(
            module, data, width=width)
        selfcheck._exact_evaluator = _by_subs
        try:
            before = _one_shape(tmp, name, USER_SHAPES[name], "before")
        finally:
            build.partial_gate, selfcheck._exact_evaluator = fast, evaluator
        after = _one_shape(tmp, name, USER_SHAPES[name], "after")
        rows.append((name, before, after))
        print(f"one new shape {name}: before {before[0]:.2f} s CPU ({before[1]:.1f} s wall), "
              f"after {after[0]:.2f} s CPU ({after[1]:.1f} s wall); ratio "
              f"{before[0] / after[0]:.2f}x")
    tb = sum(r[1][0] for r in rows)
    ta = sum(r[2][0] for r in rows)
    print(f"{len(rows)} new shapes: before {tb:.1f} s CPU, after {ta:.1f} s CPU "
          f"({ta / len(rows):.1f} s per shape); ratio {tb / ta:.2f}x")


def bench_unchanged(tmp, full):
    from dafgen.codegen.generate import generate

    lib = tmp / "lib"
    shutil.copytree(ROOT / "shapes", lib / "shapes")
    shutil.copytree(ROOT / "generated", lib / "generated",
                    ignore=shutil.ignore_patterns("__pycache__", ".dafgen-cache"))
    rc, cpu, wall = timed(generate, lib / "shapes", lib / "generated", log=lambda m: None)
    print(f"generate, nothing changed (library copy): rc {rc}, {cpu:.2f} s CPU "
          f"({wall:.1f} s wall)")
    rc, cpu, wall = timed(generate, lib / "shapes", lib / "generated", check=True,
                          log=lambda m: None)
    print(f"generate --check (stamps and digests): rc {rc}, {cpu:.2f} s CPU ({wall:.1f} s wall)")
    if full:
        rc2, cpu2, wall2 = timed(generate, lib / "shapes", lib / "generated", check=True,
                                 force=True, log=lambda m: None)
        print(f"generate --check --force (every shape derived): rc {rc2}, {cpu2:.1f} s CPU "
              f"({wall2:.1f} s wall); ratio to --check {cpu2 / cpu:.0f}x")


def bench_refusal(tmp):
    from dafgen.codegen.generate import generate

    shapes = tmp / "shapes_p60"
    shapes.mkdir()
    (shapes / "p60.py").write_text(SHAPE.format(doc="p60.", expr="(4*xi*(1 - xi))**60"))
    errors = []
    rc, cpu, wall = timed(generate, shapes, tmp / "pkg_p60", log=lambda m: None,
                          error=errors.append)
    print(f"(4*xi*(1 - xi))**60: rc {rc} in {cpu:.2f} s CPU ({wall:.1f} s wall): {errors[0]}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one new shape instead of three")
    ap.add_argument("--full", action="store_true", help="also time --check --force")
    args = ap.parse_args()
    with open("/proc/loadavg") as f:
        print("load average at start:", f.read().split()[:3])
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        bench_unchanged(tmp, args.full)
        bench_refusal(tmp)
        bench_gate()
        bench_new_shapes(tmp, list(USER_SHAPES)[:1 if args.quick else 3])
    with open("/proc/loadavg") as f:
        print("load average at end:", f.read().split()[:3])


if __name__ == "__main__":
    main()
