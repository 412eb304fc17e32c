"""``dafgen generate``, ``dafgen shapes`` and ``dafgen new``: the code-generation wing on the
command line (:mod:`dafgen.codegen`, imported only when one of them runs).
"""

import sys
from pathlib import Path

__all__ = ["register"]


def _stderr(message):
    print(message, file=sys.stderr)


def _generate(args):
    from dafgen.codegen.generate import generate

    shapes = Path(args.shapes)
    if not shapes.is_dir():
        hint = ("the library installed with dafgen needs no generation; for your own shapes "
                "write one with `dafgen new NAME EXPR --shapes DIR`, then run `dafgen generate "
                "--shapes DIR --out PACKAGE`")
        _stderr(f"error: {shapes}: shapes directory does not exist; {hint}")
        return 2
    return generate(args.shapes, args.out, check=args.check, use_cache=not args.no_cache,
                    error=_stderr, time_limit=args.time_limit,
                    force=args.force or args.no_cache, verbose=args.verbose)


def _shapes(args):
    if args.rules:
        print(shape_rules())
        return 0
    from dafgen.library import daf, known_shapes

    package = "generated" if args.out is None else str(Path(args.out).resolve())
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


def shape_rules():
    """The rules of a shape file, as ``dafgen shapes --rules`` and ``dafgen new --help``
    print them.

    Returns
    -------
    str
        The rules, wrapped to 88 columns (the whitelist is read from the generator).
    """
    import textwrap

    from dafgen.codegen.safe_expr import CONSTANTS, FUNCTIONS

    functions = ", ".join(sorted(FUNCTIONS))
    constants = ", ".join(c for c in CONSTANTS if c not in ("True", "False"))
    paragraphs = [
        "A shape file is NAME.py in a shapes folder. NAME: lower case letters, digits and "
        "underscores, starting with a letter, at most 28 characters; files starting with _ "
        "are skipped. The file is parsed, never executed, and holds, in this order:",
        "1. a module docstring; its first line is the shape's description;",
        "2. imports, only these: 'from dafgen import xi', and 'from sympy import NAME, ...' "
        "of the functions and constants below (no aliases, no other module);",
        "3. optional helper assignments 'u = <expression>' (not to xi or to names starting "
        "with _), and exactly one 'r = <expression in xi>'. Nothing else: no def, lambda, "
        "loops, attribute access (sympy.sin), subscripts or keyword arguments.",
        "Expressions: numbers, xi, the helper names, + - * / ** (use ** for powers), and "
        f"calls of: {functions}; constants: {constants}. Comparisons (< <= > >=) and "
        "and/or/True/False only in Piecewise conditions: Piecewise((2*xi, xi < 1/2), "
        "(2 - 2*xi, True)).",
        "The shape r(xi) on 0 <= xi <= 1: real, finite and continuous; r(0) = 0; not "
        "constant. r(1) = 0 is a pothole or bump; r(1) != 0 is a step, ramp or settlement "
        "(the road ends at depth*r(1) below its start; END_LEVEL). A shape whose range "
        "(max - min) is not 1 is divided by its range, with a note (the depth is the "
        "peak-to-peak depth). Sizes are bounded: 2000 syntax nodes, 100 levels of "
        "nesting, 60 digits per number, exponents up to 100.",
        "Then: 'dafgen generate --shapes DIR --out PACKAGE' derives and checks it (seconds "
        "to a minute per shape; unchanged shapes are not derived again), and "
        "'--package PACKAGE' (CLI) or dafgen.daf(NAME, package='./PACKAGE') uses it.",
    ]
    return "\n".join(textwrap.fill(p, width=88, subsequent_indent="   " if p[:2] in
                                   ("1.", "2.", "3.") else "") for p in paragraphs)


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
    print(f"wrote {path}; next: {_next_command(args.shapes, args.name)}")
    return 0


def _next_command(shapes, name):
    """The command that builds the shape just written (and how to use it after)."""
    folder = Path(shapes)
    try:
        from dafgen.library import library_path

        is_library = folder.resolve() == (library_path().parent / "shapes").resolve()
    except ValueError:
        is_library = False
    if is_library:
        return "`dafgen generate` (adds it to the library; only the new shape is derived)"
    stem = folder.resolve().name
    out = f"{stem}_generated" if stem.isidentifier() else "my_generated"
    if folder.parent != Path("."):
        out = str(folder.parent / out)
    return (f"`dafgen generate --shapes {shapes} --out {out}`, then use it with "
            f"`--package {out}` or dafgen.daf({name!r}, package='./{out}')")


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


GENERATE_DESCRIPTION = """\
Derive every shape file of --shapes into the numpy package --out: closed form (or a
fallback), series disks and the partial DAF, each module checked against raised-precision
references (the gates) before anything is written; the package is switched in whole.

Each module's header carries a stamp (a hash of its shape file and of the generator). A
module whose stamp and manifest digest are current is kept as it is: with nothing changed,
`dafgen generate` derives nothing and writes nothing (seconds); a new or changed shape is
derived alone. --force derives every shape and reruns every gate. --check compares stamps
and digests (seconds; exit 1 and the list of stale or hand-edited files); --check --force
derives everything in memory and compares the bytes (minutes). Exit status: 0 done or up to
date, 1 stale (--check), 2 bad input (one error line; nothing written)."""

SHAPES_DESCRIPTION = """\
List the shapes of a generated package, with their formula r(xi), closed form Phi(gamma),
method and branches: the library installed with dafgen by default (whatever the working
folder holds), or the package in folder --out. --rules prints the rules of a shape file."""


def register(sub):
    """Add ``generate``, ``shapes`` and ``new`` to ``dafgen``'s subparsers.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``dafgen`` command's subparsers.
    """
    import argparse

    g = sub.add_parser("generate", help="derive shape files into a generated DAF package",
                       description=GENERATE_DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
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
    s = sub.add_parser("shapes", help="list shapes with their formula and Phi; --rules: the "
                                      "shape-file rules",
                       description=SHAPES_DESCRIPTION)
    s.add_argument("--out", default=None, metavar="DIR",
                   help="a generated package folder (default: the installed library)")
    s.add_argument("--rules", action="store_true",
                   help="print the rules of a shape file and exit")
    s.set_defaults(func=_shapes)
    n = sub.add_parser(
        "new", help="write a shape file from an expression string",
        description="Write DIR/NAME.py (--shapes DIR, default shapes) from an expression in "
                    "xi, parsed without eval and checked against every shape rule before "
                    "anything is written. An expression starting with '-' is fine: dafgen "
                    "new neg '-xi*(xi-1)*4'. It prints the command that builds it next.",
        epilog="Shape-file rules:\n\n" + shape_rules(),
        formatter_class=argparse.RawDescriptionHelpFormatter)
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
