"""Turn Python-syntax source into sympy expressions without ``eval``.

Shape files and expression strings (CLI, config files) go through the same whitelist:
numbers, the symbol ``xi``, arithmetic, comparisons and boolean operators (for
``Piecewise`` conditions), and calls to the functions in ``FUNCTIONS``. Attributes,
subscripts, lambdas, comprehensions, dunders and every other name are refused with a
:class:`ShapeError` that names the source and the line. Nothing from the source runs.

Sizes are bounded before sympy does any work on them (:mod:`dafgen.codegen.limits`):
syntax nodes and nesting depth per expression, decimal digits of every number (literal or
computed from literals: ``9**9**9`` is refused, not computed), finite float literals, and
the size of numeric exponents (``(xi*(1-xi))**(10**6)`` is refused).
"""

import ast
import difflib
import operator

import sympy

from dafgen.codegen import limits
from dafgen.codegen.errors import ShapeError, describe  # noqa: F401  (re-exported)
from dafgen.codegen.symbols import xi

FUNCTIONS = {
    name: getattr(sympy, name)
    for name in (
        "sin cos tan sinh cosh tanh asin acos atan exp log sqrt cbrt Abs Min Max "
        "Piecewise Rational Integer"
    ).split()
}
FUNCTIONS["abs"] = sympy.Abs
FUNCTIONS["min"] = sympy.Min
FUNCTIONS["max"] = sympy.Max

CONSTANTS = {"pi": sympy.pi, "E": sympy.E, "True": sympy.true, "False": sympy.false}

_BINOPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_BINOP_NAMES = {ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.LShift: "<<",
                ast.RShift: ">>", ast.BitOr: "|", ast.BitAnd: "&"}
_CMPOPS = {
    ast.Lt: sympy.Lt,
    ast.LtE: sympy.Le,
    ast.Gt: sympy.Gt,
    ast.GtE: sympy.Ge,
}
LAMBDA_RULE = ("lambdas are not allowed in a shape: write the expression in xi itself, e.g. "
               "r = 4*xi*(1 - xi), or name a part first: u = 1 - xi; r = 4*xi*u")
_ARITH_ERRORS = (TypeError, ValueError, ArithmeticError, RecursionError)


def _is_condition(value):
    """A tuple or a condition (Relational, And, True...), not an arithmetic expression."""
    return isinstance(value, tuple) or (isinstance(value, sympy.logic.boolalg.Boolean)
                                        and not isinstance(value, sympy.Expr))


def _nearest(name, candidates):
    """`` (did you mean 'sin'?)`` for a near miss, else an empty string."""
    close = difflib.get_close_matches(name, sorted(candidates), n=1, cutoff=0.6)
    if not close and name.lower() in {c.lower() for c in candidates}:
        close = [c for c in candidates if c.lower() == name.lower()]
    return f" (did you mean {close[0]!r}?)" if close else ""


def _too_many_digits(value):
    """True if a sympy Rational has more than MAX_DIGITS digits above or below the line."""
    bound = 10 ** limits.MAX_DIGITS
    return abs(int(value.p)) >= bound or abs(int(value.q)) >= bound


def _check_number(value, fail, what="a number"):
    if isinstance(value, sympy.Rational) and _too_many_digits(value):
        fail(f"{what} has more than {limits.MAX_DIGITS} digits (the bound on constants; "
             "nothing was computed with it)")
    return value


def _check_exponent(exponent, fail):
    if isinstance(exponent, sympy.Rational):
        p, q = abs(int(exponent.p)), int(exponent.q)
        if p > limits.MAX_EXPONENT or q > limits.MAX_EXPONENT:
            fail(f"exponent {exponent} is too large: numeric exponents are bounded by "
                 f"{limits.MAX_EXPONENT} in numerator and denominator")
    elif isinstance(exponent, sympy.Float):
        fail(f"exponent {exponent} is not an exact number")


def _where(source, node):
    line = getattr(node, "lineno", None)
    return f"{source}:{line}" if line else str(source)


def _pow(base, exponent, fail):
    _check_exponent(exponent, fail)
    if isinstance(base, sympy.Rational) and isinstance(exponent, sympy.Integer) and base != 0:
        # |p|**n has about n*digits(p) digits: refuse before computing it.
        digits = max(len(str(abs(int(base.p)))), len(str(int(base.q)))) - 1
        if digits * abs(int(exponent)) > limits.MAX_DIGITS:
            fail(f"{base}**{exponent} would have more than {limits.MAX_DIGITS} digits (the "
                 "bound on constants; nothing was computed)")
    return base ** exponent


def convert(node, source="<expression>", names=None):
    """Convert one AST expression node to a sympy object (whitelist only)."""
    names = {} if names is None else names

    def fail(rule):
        raise ShapeError(f"{_where(source, node)}: {rule}")

    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool):
            return sympy.true if node.value else sympy.false
        if isinstance(node.value, int):
            if abs(node.value) >= 10 ** limits.MAX_DIGITS:
                fail(f"integer literal has more than {limits.MAX_DIGITS} digits (the bound "
                     "on constants)")
            return sympy.Integer(node.value)
        if isinstance(node.value, float):
            if node.value != node.value or node.value in (float("inf"), float("-inf")):
                fail("a number literal is too large for a float (it overflows to infinity, "
                     "like 1e400); write the constant exactly, e.g. 10**40")
            # Decimal literals are exact rationals: 0.25 means 1/4, not a binary float.
            return _check_number(sympy.Rational(repr(node.value)), fail,
                                 f"the literal {node.value!r}")
        if isinstance(node.value, complex):
            fail(f"constant {node.value!r} is not real: a shape is a real function of xi")
        fail(f"constant {node.value!r} is not a number")
    if isinstance(node, ast.Name):
        if node.id.startswith("_"):
            fail(f"name {node.id!r} is not allowed (no dunders or private names)")
        if node.id == "xi":
            return xi
        if node.id in names:
            return names[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        if node.id in FUNCTIONS:
            fail(f"function {node.id!r} must be called, not used as a value")
        known = {"xi", *CONSTANTS, *FUNCTIONS, *names}
        fail(f"unknown name {node.id!r}{_nearest(node.id, known)}; a shape may use only the "
             f"symbol xi, pi, E and the functions {', '.join(sorted(FUNCTIONS))}")
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitXor):
        fail("'^' is not a power in Python: use ** for powers (e.g. sin(pi*xi)**2)")
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOP_NAMES:
        fail(f"operator {_BINOP_NAMES[type(node.op)]} is not allowed in a shape expression "
             "(use + - * / **)")
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        left = convert(node.left, source, names)
        right = convert(node.right, source, names)
        if _is_condition(left) or _is_condition(right):
            fail("arithmetic on a condition or a tuple is not allowed")
        try:
            if isinstance(node.op, ast.Pow):
                value = _pow(left, right, fail)
            else:
                value = _BINOPS[type(node.op)](left, right)
        except ShapeError:
            raise
        except Exception as exc:
            fail(f"cannot compute this {type(node.op).__name__}: {type(exc).__name__}")
        return _check_number(value, fail, "a constant computed here")
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = convert(node.operand, source, names)
        if _is_condition(value):
            fail("a sign in front of a condition or a tuple is not allowed")
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
        value = convert(node.operand, source, names)
        if isinstance(value, tuple) or not _is_condition(value):
            fail("'not' applies only to a condition")
        return sympy.Not(value)
    if isinstance(node, ast.Compare):
        parts = [convert(node.left, source, names)]
        parts += [convert(c, source, names) for c in node.comparators]
        rels = []
        for op, lhs, rhs in zip(node.ops, parts, parts[1:]):
            if type(op) not in _CMPOPS:
                fail(f"comparison {type(op).__name__} is not allowed (use <, <=, >, >=)")
            try:
                rels.append(_CMPOPS[type(op)](lhs, rhs))
            except _ARITH_ERRORS as exc:
                fail(f"this comparison is malformed: {exc}")
        return sympy.And(*rels) if len(rels) > 1 else rels[0]
    if isinstance(node, ast.BoolOp):
        args = [convert(v, source, names) for v in node.values]
        try:
            return sympy.And(*args) if isinstance(node.op, ast.And) else sympy.Or(*args)
        except _ARITH_ERRORS as exc:
            fail(f"'and'/'or' apply only to conditions ({type(exc).__name__})")
    if isinstance(node, ast.Tuple):
        return tuple(convert(e, source, names) for e in node.elts)
    if isinstance(node, ast.Lambda) or isinstance(node, ast.Call) \
            and isinstance(node.func, ast.Lambda):
        fail(LAMBDA_RULE)
    if isinstance(node, ast.Call):
        if isinstance(node.func, ast.Attribute):
            fail("attribute access is not allowed: only plain calls of whitelisted functions")
        if not isinstance(node.func, ast.Name):
            fail(f"only plain calls of whitelisted functions by name are allowed, not a call "
                 f"of {type(node.func).__name__} syntax")
        fname = node.func.id
        if fname.startswith("_"):
            fail(f"name {fname!r} is not allowed (no dunders or private names)")
        if fname not in FUNCTIONS:
            fail(f"function {fname!r} is not allowed{_nearest(fname, FUNCTIONS)}; allowed: "
                 f"{', '.join(sorted(FUNCTIONS))}")
        if node.keywords:
            fail(f"keyword arguments to {fname} are not allowed")
        args = [convert(a, source, names) for a in node.args]
        if FUNCTIONS[fname] is sympy.Piecewise:
            for arg in args:
                if not (isinstance(arg, tuple) and len(arg) == 2
                        and not _is_condition(arg[0]) and _is_condition(arg[1])):
                    fail("Piecewise takes (value, condition) pairs, e.g. "
                         "Piecewise((2*xi, xi < 1/2), (2 - 2*xi, True))")
            if not args:
                fail("Piecewise needs at least one (value, condition) pair")
        elif any(_is_condition(a) for a in args):
            fail(f"{fname}(...) takes expressions, not conditions or tuples")
        try:
            value = FUNCTIONS[fname](*args)
        except ShapeError:
            raise
        except Exception as exc:   # whatever sympy raises for malformed arguments
            first = (str(exc).splitlines() or [type(exc).__name__])[0][:200]
            fail(f"{fname}(...) is malformed: {first}")
        if isinstance(value, sympy.Rational):
            _check_number(value, fail, f"{fname}(...)")
        return value
    if isinstance(node, ast.Attribute):
        fail("attribute access is not allowed")
    if isinstance(node, ast.Subscript):
        fail("subscripts (x[...]) are not allowed in a shape expression")
    fail(f"{type(node).__name__} syntax is not allowed in a shape expression")


def check_size(tree, source):
    """Refuse a tree with more than MAX_NODES nodes or deeper than MAX_DEPTH (iteratively,
    so a huge tree cannot exhaust the recursion limit here)."""
    count, stack = 0, [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > limits.MAX_NODES:
            raise ShapeError(f"{source}: expression is too large (more than "
                             f"{limits.MAX_NODES} syntax nodes, the bound per shape)")
        if depth > limits.MAX_DEPTH:
            raise ShapeError(f"{_where(source, node)}: expression is nested too deeply (more "
                             f"than {limits.MAX_DEPTH} levels, the bound per shape)")
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))


def check_result(expr, source):
    """Bounds on a converted expression: numeric exponents that sympy combined (a*a*…)."""
    if not isinstance(expr, sympy.Basic):
        return expr
    for node in sympy.preorder_traversal(expr):
        if isinstance(node, sympy.Pow):
            def fail(rule):
                raise ShapeError(f"{source}: {rule}")
            _check_exponent(node.exp, fail)
    return expr


def parse_tree(text, source, mode):
    """``ast.parse`` with every way it can fail turned into a one-line ShapeError."""
    try:
        return ast.parse(text, filename=str(source), mode=mode)
    except SyntaxError as exc:
        where = f"{source}:{exc.lineno}" if exc.lineno and mode == "exec" else str(source)
        kind = "syntax error" if mode == "exec" else "not a valid expression"
        return _raise(f"{where}: {kind}: {exc.msg}")
    except (RecursionError, MemoryError):
        return _raise(f"{source}: expression is too large or nested too deeply for the "
                      f"parser (bounds: {limits.MAX_NODES} syntax nodes, depth "
                      f"{limits.MAX_DEPTH})")
    except ValueError as exc:      # e.g. null bytes (Python < 3.12)
        return _raise(f"{source}: not a valid expression: {exc}")


def _raise(message):
    raise ShapeError(message)


def refuse_dunders(tree, source):
    """Reject any dunder name or attribute anywhere in the tree, before converting."""
    for node in ast.walk(tree):
        name = getattr(node, "id", None) or getattr(node, "attr", None)
        if isinstance(name, str) and name.startswith("__"):
            raise ShapeError(f"{_where(source, node)}: dunder name {name!r} is not allowed; "
                             "nothing was run")


def parse_expression(text, source="<expression>"):
    """Parse an expression string (e.g. ``"sin(pi*xi)**2"``) into sympy, without eval."""
    if not isinstance(text, str):
        raise ShapeError(f"{source}: an expression must be a string, got {type(text).__name__}")
    if len(text) > 50 * limits.MAX_NODES:
        raise ShapeError(f"{source}: expression is too large ({len(text)} characters)")
    tree = parse_tree(text.strip(), source, "eval")
    refuse_dunders(tree, source)
    check_size(tree, source)
    with limits.time_limit(limits.PARSE_SECONDS, "parse", where=source):
        return check_result(convert_checked(tree.body, source), source)


def convert_checked(node, source="<expression>", names=None):
    """:func:`convert`, with any exception sympy raises on odd input (``AttributeError``
    deep in its evaluation, say) turned into a one-line ShapeError."""
    try:
        return convert(node, source, names)
    except ShapeError:
        raise
    except Exception as exc:
        raise ShapeError(f"{_where(source, node)}: cannot build this expression "
                         f"({describe(exc)})") from None
