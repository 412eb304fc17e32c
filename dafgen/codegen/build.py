"""Shape → everything a generated module needs: validation, Φ, branches, code.

This is the pipeline of one shape, in data-flow order: read and validate the shape
(:mod:`~dafgen.codegen.validate`), derive the closed form (:mod:`~dafgen.codegen.derive`)
or, when there is none, prepare a fallback (:mod:`~dafgen.codegen.end_expansion` for shapes
analytic at both ends, :mod:`~dafgen.codegen.fallback` otherwise), choose series disks about
the removable points (:mod:`~dafgen.codegen.series`), and emit the code
(:mod:`~dafgen.codegen.printer`, :mod:`~dafgen.codegen.render`).
"""

import textwrap
import time
from dataclasses import dataclass

import mpmath
import numpy as np
import sympy

from dafgen.codegen import (
    bessel,
    end_expansion,
    fallback,
    outer,
    partial,
    pieces_fallback,
    selfcheck,
    special,
    special_pieces,
)
from dafgen.codegen.derive import NotElementary, closed_form
from dafgen.codegen.moments import ShapeQuadrature
from dafgen.codegen.partial_gate import partial_gate
from dafgen.codegen.printer import horner, number, print_expr, wrapped
from dafgen.codegen.render import header, render
from dafgen.codegen.safe_expr import ShapeError
from dafgen.codegen.series import choose_radius, truncated
from dafgen.codegen.stamp import stamp_line
from dafgen.codegen.symbols import xi
from dafgen.codegen.validate import validate

TEMPLATE = "shape_module.py.j2"
R0_CANDIDATES = np.geomspace(1.0, 20.0, 17)
BAR = 8.0


@dataclass
class Built:
    name: str
    code: str
    method: str
    seconds: float


def _symmetric(expr):
    with mpmath.workdps(30):
        for k in range(1, 24):
            p = sympy.Rational(k, 47)
            if abs(sympy.N(expr.subs(xi, p) - expr.subs(xi, 1 - p), 30)) > 1e-25:
                return False
    return True


def _expression_lines(text, width=96):
    """``r(xi) = <text>`` for the module docstring, broken at spaces (sympy prints spaces
    only between operands) into lines of at most ``width`` characters after the 4-space
    indent; continuation lines are indented 8 more. A token longer than a line (a long
    constant) is broken inside."""
    first = "r(xi) = "
    pad = " " * 8
    lines = textwrap.wrap(text, width=width - len(first), break_long_words=True,
                          break_on_hyphens=False)
    if len(lines) > 1:
        rest = textwrap.wrap(" ".join(lines[1:]), width=width - len(pad),
                             break_long_words=True, break_on_hyphens=False)
        lines = lines[:1] + rest
    return [first + lines[0]] + [pad + line for line in lines[1:]]


def _first_sign(pieces):
    """(sign of r just after its first non-zero point, that point) at 50 digits: the
    direction of Phi(gamma, s) as Re(gamma) -> +inf (the module's odd-input rule)."""
    with mpmath.workdps(50):
        for p in pieces:
            f = sympy.lambdify(xi, p.expr, "mpmath")
            lo = mpmath.mpf(sympy.N(p.lo, 60))
            hi = mpmath.mpf(sympy.N(p.hi, 60))
            samples = [f(lo + (hi - lo) * mpmath.mpf(k) / 64) for k in range(1, 65)]
            if all(abs(v) < mpmath.mpf(10) ** -40 for v in samples):
                continue            # r = 0 on this piece
            h = mpmath.mpf(10) ** -25 * (hi - lo)
            v = mpmath.re(f(lo + h))
            if v == 0:
                raise ShapeError("r vanishes to 25 digits just after a breakpoint where it "
                                 "is not identically zero: its sign there is undefined")
            return (1.0 if v > 0 else -1.0), float(lo)
    raise ShapeError("r is identically zero")


def _series_code(branch, fn):
    lines = horner("t", "x", branch.coeffs)
    return {"fn": fn, "center": number(branch.center), "zero": branch.center == 0,
            "even": branch.even, "lines": lines, "mirror": None}


def _pieces_code(pieces):
    out = []
    for i, p in enumerate(pieces):
        d = sympy.diff(p.expr, xi)
        out.append({
            "shape_uses_x": p.expr.has(xi),
            "slope_uses_x": d.has(xi),
            "lo": number(float(sympy.N(p.lo, 30))),
            "hi": number(float(sympy.N(p.hi, 30))),
            "last": i == len(pieces) - 1,
            "shape": wrapped(print_expr(p.expr, "x_m"), 8, "out[m] = "),
            "slope": wrapped(print_expr(d, "x_m"), 12, "out[m] = "),
        })
    return out


def _disks(quadrature, removable, outer_error, symmetric, log):
    """Series branches about the non-zero removable points, then about 0."""
    centers = [complex(sympy.N(z, 30)) for z in removable]
    nonzero = [c for c in centers if c != 0]
    disks = []
    for c in nonzero:
        others = [abs(c - o) for o in nonzero if o != c] + [abs(c)]
        cand = np.geomspace(0.25, min(0.95 * min(others), 12.0), 16)   # overlap is harmless
        branch, score, _ = choose_radius(quadrature, c, cand, outer_error, symmetric)
        disks.append(branch)
        log(f"series about {number(c)}: radius {branch.radius:.3g}, "
            f"{len(branch.coeffs)} terms, estimated error {score:.2g} x max(1, kappa) eps")
    exclude = [(b.center, b.radius) for b in disks]
    zero, score, _ = choose_radius(quadrature, 0, R0_CANDIDATES, outer_error, symmetric,
                                   exclude=exclude)
    log(f"series about 0: radius {zero.radius:.3g}, {len(zero.coeffs)} terms"
        f"{' in h^2' if zero.even else ''}, estimated error {score:.2g} x max(1, kappa) eps")
    return zero, disks


def _render(source, rel_source, valid, zero, disks, outer_code, closed_text, method,
            removable, outer_meta, scalar_path, pp):
    # Two truncations of the series about 0: fewer terms on the inner half of the disk.
    # The series about 0 is truncated per sub-disk: fewer terms where |γ| is smaller.
    radii = [r for r in (zero.radius / 8, zero.radius / 2) if r >= 0.25] + [zero.radius]
    levels, series = [], []
    for k, radius in enumerate(radii):
        fn = f"_series_0_{k}"
        branch = truncated(zero, radius) if radius < zero.radius else zero
        series.append(_series_code(branch, fn))
        levels.append({"fn": fn, "r2": number(radius**2), "first": k == 0})
    disk_ctx = []
    emitted = {}   # centre -> function name, to reuse a disk for its complex conjugate
    for i, b in enumerate(disks, start=1):
        fn = f"_series_{i}"
        twin = emitted.get(b.center.conjugate())
        if twin is not None and twin[1] == b.radius:
            # Φ(conj γ) = conj Φ(γ) for a real shape: the conjugate disk reuses its twin.
            series.append({"fn": fn, "center": number(b.center), "mirror": twin[0]})
        else:
            series.append(_series_code(b, fn))
            emitted[b.center] = (fn, b.radius)
        disk_ctx.append({"fn": fn, "center": number(b.center), "rho2": number(b.radius**2)})
    branches = [
        {"kind": '"series"', "center": number(b.center), "radius": number(b.radius),
         "terms": str(len(b.coeffs)), "variable": '"h**2"' if b.even else '"h"'}
        for b in [zero, *disks]
    ] + [outer_meta]
    sign0, nz0 = _first_sign(valid.pieces)
    ring_lo = min((abs(b.center) - b.radius for b in disks), default=0.0)
    ring_hi = max((abs(b.center) + b.radius for b in disks), default=0.0)
    code = render(
        TEMPLATE,
        header=header(rel_source, TEMPLATE, stamp_line(source.text, rel_source)),
        name=source.name,
        description=source.description,
        expression=str(valid.expr),
        expression_lines=_expression_lines(str(valid.expr)),
        sign0=number(sign0),
        nz0=number(nz0),
        closed_form=closed_text,
        method=method,
        removable=removable,
        branches=branches,
        series=series,
        outer_code=outer_code,
        r0sq=number(zero.radius**2),
        levels=levels,
        scalar_path=scalar_path,
        disks=disk_ctx,
        ring_lo=number(max(ring_lo, 0.0) ** 2),
        ring_hi=number(ring_hi**2),
        pieces=_pieces_code(valid.pieces),
        end_level=number(float(sympy.N(valid.end_level, 30))),
        pp=pp,
    )
    return code


def build(source, rel_source, log=print, gates=True, note=None):
    """Build the generated module text for one :class:`~dafgen.codegen.shape_file.ShapeSource`.

    ``gates=False`` skips the self-checks of the finished module (Φ against the closed form,
    ``phi_partial`` against quadrature, ``shape``/``slope`` against the expression). They
    only ever refuse, never change the text, so ``dafgen generate --check`` (which writes
    nothing) compares bytes without them; everything that is written passes them.

    Parameters
    ----------
    source : dafgen.codegen.shape_file.ShapeSource
        The shape file, read.
    rel_source : str
        How the header names it (``shapes/cosine.py``); part of the stamp.
    log : callable
        Where the stage lines go.
    gates : bool
        Run the self-checks (False only for a check that writes nothing).
    note : callable, optional
        Where validation's notes go (a normalization, ...); default ``log``.

    Returns
    -------
    Built
        The module text, its method line and the seconds spent.

    Raises
    ------
    ShapeError
        A rule is broken, or a gate refuses the module.
    """
    start = time.perf_counter()
    valid = validate(source.expr, str(source.path))
    for line in valid.notes:      # what validation changed (a normalization, ...)
        (note or log)(f"{source.name}: {line}")
    symmetric = _symmetric(valid.expr)
    quadrature = ShapeQuadrature(valid.pieces)
    say = lambda m: log(f"{source.name}: {m}")  # noqa: E731
    # Polynomial pieces always have an elementary closed form (the route below with
    # analytic ends), so their partial-DAF panels are made first: a shape whose Taylor
    # panels do not converge, (4*xi*(1 - xi))**60 say, is refused in seconds instead of
    # after its closed form (46 s for that one).
    early = None
    if all(p.expr.is_polynomial(xi) for p in valid.pieces):
        early = _partial(valid, source, say, algebraic=False)
    try:
        cf = closed_form(valid.pieces)
    except NotElementary as exc:
        cf = None
        say(f"no elementary closed form ({exc}); using the fallback route")
    if cf is None:
        if special.applies(valid):      # a Gaussian piece: the scaled-erfc closed form
            route = special
        elif special_pieces.applies(valid):   # Gaussian and polynomial pieces: the same
            route = special_pieces
        elif bessel.applies(valid):     # a circular arc: the scaled Bessel I1 closed form
            route = bessel
        elif pieces_fallback.applies(valid):   # several pieces, some non-elementary
            route = pieces_fallback
        else:
            route = end_expansion if end_expansion.applies(valid) else fallback
        fb = route.prepare(valid, quadrature, symmetric, say, where=str(source.path))
        narrow = route.panel_width(valid) if route in (special, special_pieces) else None
        # algebraic end series for phi_partial where r has algebraic ends (sqrt at the arc's)
        algebraic = route in (fallback, bessel, pieces_fallback)
        pp = _partial(valid, source, say, algebraic=algebraic, h_max=narrow)
        # closed-form phi_partial where it holds (narrow Gaussian pieces)
        pp.context["refine"] = route is special and special.wants_refine(valid)
        code = _render(source, rel_source, valid, fb.zero, [], fb.code, None, fb.method, [],
                       fb.meta, scalar_path=False, pp=pp.context)
        if gates:
            _check_partial(code, pp, source, say, valid, width=narrow and narrow / 4)
        return Built(name=source.name, code=code, method=fb.method,
                     seconds=time.perf_counter() - start)
    cn = outer.numeric(cf)
    method = "closed form (sympy, term by term), series about the removable points"
    removable = [number(complex(sympy.N(z, 30))) for z in cf.removable]
    reference = selfcheck.ClosedReference(cf)
    zero, disks = _disks(quadrature, cf.removable, cn.error, symmetric, say)

    # A disk that lies inside the disk about 0 is never reached: drop it.
    disks = [b for b in disks if abs(b.center) + b.radius > zero.radius]
    meta = {"kind": '"closed form"', "variable": '"u = 1/gamma"',
            "region": '"outside every series disk"'}
    pp = early if early is not None else _partial(valid, source, say, algebraic=False)
    code = _render(source, rel_source, valid, zero, disks, outer.code(cn), str(cf.expr),
                   method, removable, meta, scalar_path=True, pp=pp.context)
    if not gates:
        return Built(name=source.name, code=code, method=method,
                     seconds=time.perf_counter() - start)
    radii = [(b.center, b.radius) for b in [zero, *disks]]
    err = selfcheck.worst(selfcheck.load(code), selfcheck.quick_points(
        [complex(sympy.N(z)) for z in cf.removable], radii), reference)
    say(f"self-check against the closed form at raised precision: worst error {err:.2g} x "
        "max(1, kappa) eps")
    if not err <= BAR:
        raise ShapeError(f"{source.path}: generated phi misses the accuracy bar ({err:.3g} > "
                         f"{BAR} x max(1, kappa) eps); not generating it")
    _check_partial(code, pp, source, say, valid)
    return Built(name=source.name, code=code, method=method,
                 seconds=time.perf_counter() - start)


@dataclass
class _Partial:
    data: object
    context: dict


def _partial(valid, source, say, algebraic, h_max=None):
    data = partial.prepare(valid, where=str(source.path), algebraic=algebraic, h_max=h_max)
    terms = [len(p.coeffs) for p in data.panels]
    say(f"partial DAF: {len(data.panels)} Taylor panels, {min(terms)}-{max(terms)} terms"
        f"{', algebraic end series' if algebraic else ''}")
    return _Partial(data=data, context=partial.context(data))


def _check_partial(code, pp, source, say, valid, width=None):
    module = selfcheck.load(code)
    try:
        e_r, e_d = selfcheck.shape_and_slope(module, valid, where=str(source.path))
    except ValueError as exc:
        raise ShapeError(str(exc)) from None
    say(f"self-check of shape() and slope() against the source expression: worst "
        f"{e_r:.1e}, {e_d:.1e} (relative)")
    err = partial_gate(module, pp.data, width=width)
    say(f"self-check of phi_partial against 30+ digit quadrature: worst error {err:.2g} x "
        "max(1, kappa) eps")
    if not err <= BAR:
        raise ShapeError(f"{source.path}: generated phi_partial misses the accuracy bar "
                         f"({err:.3g} > {BAR} x max(1, kappa) eps); not generating it")
