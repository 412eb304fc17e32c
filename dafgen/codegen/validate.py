"""The rules a shape r̃(ξ) must obey, and its peak-to-peak normalization.

Every rule failure raises :class:`~dafgen.codegen.safe_expr.ShapeError` with a one-line message
that names the source and the rule. The rules: only the symbol ``xi``; real and finite
on [0, 1]; continuous (no jumps at breakpoints, no poles inside pieces);
r(0) = 0; not constant. r(1) may be non-zero: a step, ramp or settlement that ends at
another level (r̃ = r(1) after the feature, recorded as ``end_level`` and written to the
module's END_LEVEL). A shape whose range (max − min on [0, 1]) is not 1 is divided by its
range, as the paper's depth is the peak-to-peak depth.
"""

from dataclasses import dataclass, field

import mpmath
import sympy

from dafgen.codegen import limits
from dafgen.codegen.pieces import Piece, split
from dafgen.codegen.safe_expr import ShapeError, describe
from dafgen.codegen.symbols import xi

_DPS = 30
_TOL = mpmath.mpf(10) ** (-20)
_SAMPLES = 24


@dataclass
class ValidShape:
    """A validated, normalized shape: ``expr`` has range exactly (or to 1e-25) 1."""

    expr: sympy.Expr
    pieces: list
    scale: sympy.Expr = sympy.Integer(1)
    notes: list = field(default_factory=list)
    end_level: sympy.Expr = sympy.Integer(0)   # r(1) after normalization (0: a pothole)


def _value(expr, point):
    with mpmath.workdps(_DPS):
        return sympy.N(expr.subs(xi, point), _DPS)


def _check_piece(piece, where):
    f = piece.expr
    lo, hi = piece.lo, piece.hi
    for k in range(_SAMPLES + 1):
        point = lo + (hi - lo) * sympy.Rational(k, _SAMPLES)
        val = complex(_value(f, point))
        if val != val or abs(val) == float("inf"):
            raise ShapeError(f"{where}: r is not finite at xi = {point} ({f})")
        if abs(val.imag) > 1e-20 * max(1.0, abs(val.real)):
            raise ShapeError(f"{where}: r is not real on [0, 1]: r({point}) = "
                             f"{sympy.N(val, 6)}")
    try:
        domain = sympy.calculus.util.continuous_domain(f, xi, sympy.Interval(lo, hi))
    except (NotImplementedError, TypeError, ValueError):
        domain = None
    if domain is not None and domain != sympy.Interval(lo, hi):
        gap = sympy.Interval(lo, hi) - domain
        raise ShapeError(f"{where}: r is not continuous on [0, 1]: {f} is undefined or "
                         f"singular on {gap}")


def _extrema_candidates(piece):
    points = [piece.lo, piece.hi]
    deriv = sympy.diff(piece.expr, xi)
    if deriv.is_polynomial(xi):
        roots = sympy.Poly(deriv, xi).real_roots() if deriv.has(xi) else []
        points += [r for r in roots if piece.lo < r < piece.hi]
        return points, True
    # Transcendental piece: locate sign changes of r' on a grid, refine at 30 digits.
    fd = sympy.lambdify(xi, deriv, "mpmath")
    # Interior grid only: r' may be infinite at the ends (e.g. a circular arc).
    grid = [piece.lo + (piece.hi - piece.lo) * sympy.Rational(k, 400) for k in range(1, 400)]
    with mpmath.workdps(_DPS):
        vals = [mpmath.re(fd(mpmath.mpf(sympy.N(g, _DPS)))) for g in grid]
        for a, b, va, vb in zip(grid, grid[1:], vals, vals[1:]):
            if va == 0:
                points.append(a)
            elif va * vb < 0:
                root = mpmath.findroot(lambda t: mpmath.re(fd(t)),
                                       (mpmath.mpf(sympy.N(a, _DPS)), mpmath.mpf(sympy.N(b, _DPS))),
                                       solver="anderson")
                points.append(sympy.Float(root, _DPS))
    return points, False


def _range(pieces):
    values, exact = [], True
    for piece in pieces:
        points, piece_exact = _extrema_candidates(piece)
        exact &= piece_exact
        values += [piece.expr.subs(xi, p) for p in points]
    numeric = [_value(v, 0) for v in values]
    hi = values[max(range(len(values)), key=lambda i: numeric[i])]
    lo = values[min(range(len(values)), key=lambda i: numeric[i])]
    if exact:
        scale = sympy.nsimplify(sympy.simplify(hi - lo))
        if not scale.has(sympy.RootOf):   # a root of a quintic or higher stays numeric
            return scale, True
    # A 30-digit rational keeps every later step in exact arithmetic.
    return sympy.Rational(str(sympy.N(hi - lo, _DPS))), False


def validate(expr, where):
    """Check every rule; return the normalized :class:`ValidShape`.

    Runs under a time limit (:data:`dafgen.codegen.limits.VALIDATE_SECONDS`); an
    expression too costly to check is refused with a ShapeError naming the stage."""
    with limits.time_limit(limits.VALIDATE_SECONDS, "validate", where=where):
        try:
            return _validate(expr, where)
        except ShapeError:
            raise
        except Exception as exc:   # a sympy/mpmath failure is a refusal, not a traceback
            raise ShapeError(f"{where}: could not check the shape rules ({describe(exc)})") \
                from exc


def _validate(expr, where):
    if not isinstance(expr, sympy.Expr):
        raise ShapeError(f"{where}: r must be an expression in xi, got {type(expr).__name__}")
    extra = expr.free_symbols - {xi}
    if extra:
        names = ", ".join(sorted(str(s) for s in extra))
        raise ShapeError(f"{where}: r may use only the symbol xi, but it uses {names}")
    if expr.has(sympy.Integral):
        raise ShapeError(f"{where}: r must not contain an unevaluated Integral")
    pieces = split(expr, where)
    for piece in pieces:
        _check_piece(piece, where)
    for left, right in zip(pieces, pieces[1:]):
        jump = _value(left.expr, right.lo) - _value(right.expr, right.lo)
        if abs(jump) > _TOL:
            raise ShapeError(f"{where}: r is not continuous on [0, 1]: it jumps by "
                             f"{sympy.N(jump, 6)} at xi = {right.lo}")
    val = _value(pieces[0].expr, 0)
    if abs(val) > _TOL:
        raise ShapeError(f"{where}: r(0) must be 0 (a feature starts at road level; it may "
                         f"end at another), but r(0) = {sympy.N(val, 6)}")
    end = sympy.simplify(pieces[-1].expr.subs(xi, 1))
    if end.has(sympy.Float):   # (an exact value is kept exact: see derive._real_poly)
        end = sympy.nsimplify(end)
    if abs(_value(end, 0)) <= _TOL:
        end = sympy.Integer(0)
    elif not end.is_number or not end.is_real:
        raise ShapeError(f"{where}: r(1) must be a real number, got {end}")
    scale, exact = _range(pieces)
    if abs(_value(scale, 0)) <= _TOL:
        raise ShapeError(f"{where}: r is constant (zero) on [0, 1]; a pothole needs a "
                         "non-constant shape")
    notes = []
    if abs(_value(scale, 0) - 1) > _TOL:
        kind = "exactly" if exact else "numerically (30 digits)"
        notes.append(f"range of r on [0, 1] is {sympy.N(scale, 12)}, not 1: normalized "
                     f"{kind} to peak-to-peak 1")
        expr = expr / scale
        pieces = [Piece(p.lo, p.hi, sympy.expand(p.expr / scale)) for p in pieces]
        end = end / scale
    else:
        scale = sympy.Integer(1)
    if end != 0:
        notes.append(f"r(1) = {sympy.N(end, 12)}: the feature ends at another level (a step, "
                     "ramp or settlement); END_LEVEL records it")
    return ValidShape(expr=expr, pieces=pieces, scale=scale, notes=notes, end_level=end)
