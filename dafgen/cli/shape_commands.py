"""``dafgen generate``, ``dafgen shapes`` and ``dafgen new``: the code-generation wing on the
command line (:mod:`dafgen.codegen`, imported only when one of them runs).
"""

import importlib
import sys
from pathlib import Path

__all__ = ["register"]


def _stderr(message):
    print(message, file=sys.stderr)


def _generate(args):
    from dafgen.codegen.generate import generate

    return generate(args.shapes, args.out, check=args.check, use_cache=not args.no_cache,
                    error=_stderr, time_limit=args.time_limit,
                    force=args.force or args.no_cache, verbose=args.verbose)


def _import_package(out):
    out = Path(out).resolve()
    sys.path.insert(0, str(out.parent))
    importlib.invalidate_caches()
    return out.name


def _shapes(args):
    package = _import_package(args.out)
    from dafgen.library import daf, known_shapes

    try:
        names = known_shapes(package)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for name in names:
        mod = daf(name, package)
        print(f"{name}: {mod.DESCRIPTION}")
        print(f"    r(xi)      = {mod.EXPRESSION}")
        print(f"    Phi(gamma) = {mod.CLOSED_FORM or '(no elementary closed form)'}")
        print(f"    method     : {mod.METHOD}")
        end = float(getattr(mod, "END_LEVEL", 0.0))
        if end != 0.0:
            print(f"    end level  : r(1) = {end:g} (a step or grade change: the road ends "
                  "depth*r(1) lower than it starts)")
        disks = [b for b in mod.BRANCHES if b["kind"] == "series"]
        print("    branches   : " + "; ".join(
            f"series |gamma - {_center(b['center'])}| < {b['radius']:.3g}" for b in disks)
            + f"; {[b for b in mod.BRANCHES if b['kind'] != 'series'][0]['kind']} elsewhere")
    return 0


def _center(c):
    c = complex(c)
    if c.imag == 0:
        return f"{c.real:.6g}"
    if c.real == 0:
        return f"{c.imag:.6g}i"
    return f"({c.real:.6g}{c.imag:+.6g}i)"


def _new(args):
    from dafgen.codegen.generate import _atomic_write
    from dafgen.codegen.safe_expr import ShapeError, parse_expression
    from dafgen.codegen.shape_file import NAME_RULE, read_shape_text
    from dafgen.codegen.validate import validate

    where = f"dafgen new {args.name}"
    if not NAME_RULE.match(args.name):
        _stderr(f"error: {where}: shape name must be lower case letters, digits and "
                "underscores, starting with a letter, at most 28 characters")
        return 2
    path = Path(args.shapes) / f"{args.name}.py"
    if path.exists() and not args.force:
        _stderr(f"error: {path} exists (use --force to overwrite)")
        return 2
    description = args.description or f"User shape {args.name}."
    if "\n" in description or "\r" in description or '"""' in description \
            or "\\" in description or description.endswith('"'):
        _stderr(f'error: {where}: --description must be one line without backslashes, '
                'triple quotes or a closing quote')
        return 2
    try:
        expr = parse_expression(args.expr, source=where)
        valid = validate(expr, where)
        try:
            text = _shape_text(description, expr)
        except SyntaxError:
            raise ShapeError(f"{where}: internal error: sympy prints this expression as "
                             f"{expr}, which is not valid Python; nothing was written") from None
        # The file must read back as the same expression (nothing is executed).
        again = read_shape_text(text, path).expr
        if again != expr:
            raise ShapeError(f"{where}: internal error: the file would read back as {again}, "
                             f"not {expr}; nothing was written")
    except ShapeError as exc:
        _stderr(f"error: {exc}")
        return 2
    for note in valid.notes:
        print(f"{args.name}: {note}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        _atomic_write(path, text)
    except OSError as exc:
        _stderr(f"error: {path}: cannot write the shape file ({exc.strerror or exc})")
        return 2
    print(f"wrote {path}; run `dafgen generate` to add it to the library")
    return 0


def _shape_text(description, expr):
    """A shape file in the README's form: docstring, sympy imports, ``r = ...``."""
    import textwrap

    code = str(expr)
    line = f"r = {code}"
    if len(line) > 100:
        body = textwrap.wrap(code, width=92, break_long_words=False, break_on_hyphens=False)
        line = "r = (\n" + "\n".join("    " + b for b in body) + "\n)"
    imports = _sympy_imports(code)
    return (f'"""{description}"""\n\n' + (imports + "\n" if imports else "")
            + f"from dafgen import xi\n\nr = {line[4:]}\n")


def _sympy_imports(code):
    """``from sympy import ...`` for every sympy function or constant the code names."""
    import ast

    import sympy

    from dafgen.codegen.safe_expr import FUNCTIONS

    names = {node.id for node in ast.walk(ast.parse(code, mode="eval"))
             if isinstance(node, ast.Name)}
    wanted = sorted(n for n in names if (n in FUNCTIONS or n in ("pi", "E"))
                    and hasattr(sympy, n) and n not in ("abs", "min", "max"))
    return f"from sympy import {', '.join(wanted)}\n" if wanted else ""


def register(sub):
    """Add ``generate``, ``shapes`` and ``new`` to ``dafgen``'s subparsers."""
    g = sub.add_parser("generate", help="derive shapes/ into the generated/ DAF library")
    g.add_argument("--shapes", default="shapes", help="folder of shape files (default shapes)")
    g.add_argument("--out", default="generated", help="output package folder (default generated)")
    g.add_argument("--check", action="store_true",
                   help="exit 1 and list the files if the output is stale; write nothing")
    g.add_argument("--force", action="store_true",
                   help="derive every shape and rerun every gate, even where the module is "
                        "current; with --check: derive everything in memory and compare the "
                        "bytes (minutes)")
    g.add_argument("--no-cache", action="store_true",
                   help="re-derive every shape without the cache (implies --force)")
    g.add_argument("-v", "--verbose", action="store_true",
                   help="print every stage of every derivation")
    g.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                   help="wall-clock limit on the derivation of one shape (default "
                        "600 s; 0 = no limit)")
    g.set_defaults(func=_generate)
    s = sub.add_parser("shapes", help="list shapes with their formula and Phi")
    s.add_argument("--out", default="generated", help="generated package folder")
    s.set_defaults(func=_shapes)
    n = sub.add_parser(
        "new", help="write a shape file from an expression string",
        description="Write shapes/NAME.py from an expression in xi (parsed without eval and "
                    "checked against every shape rule before anything is written). An "
                    "expression starting with '-' is fine: dafgen new neg '-xi*(xi-1)*4'.")
    n.add_argument("name", help="shape name: lower case letters, digits and underscores, "
                                "starting with a letter, at most 28 (the file is NAME.py)")
    n.add_argument("expr", help="expression in xi on 0 <= xi <= 1 with r(0) = 0 (and r(1) = "
                                "0 for a pothole; r(1) != 0 is a step or ramp), e.g. "
                                "'sin(pi*xi)**2'; use ** for powers")
    n.add_argument("--description", metavar="TEXT",
                   help="one-line description, the file's docstring (default: "
                        "'User shape NAME.')")
    n.add_argument("--shapes", default="shapes", metavar="DIR",
                   help="folder to write the shape file in (default shapes)")
    n.add_argument("--force", action="store_true",
                   help="overwrite NAME.py if it exists")
    n.set_defaults(func=_new)
